// The results page of a benchmark run (docs/design.md §8.8): DIR/index.html,
// drawn by the Python package (`python3 -m demogym.report DIR`,
// clients/python/demogym/report/benchmark.py).
#ifndef DEMOGYM_CLI_BENCHMARK_PAGE_H_
#define DEMOGYM_CLI_BENCHMARK_PAGE_H_

#include <ostream>
#include <string>

namespace demogym {
namespace cli {

// The shell command that makes DIR/index.html: the interpreter ($DEMOGYM_PYTHON,
// else /usr/bin/python3, else python3 on PATH) with PYTHONPATH set to this
// checkout's clients/python when the binary runs from a build tree (else the
// installed package is used) and DEMOGYM_SERVER set to the demogym-server
// beside this binary (the page's GIFs roll the policies out through it).
std::string BenchmarkPageCommand(const std::string& dir);

// Runs BenchmarkPageCommand(dir) (its output goes to stderr) and prints
// "page: DIR/index.html" to `out`. Without Python, or when the page maker
// fails (e.g. the package is not installed), it prints why and the command to
// run to `out` instead and returns false; it never throws, so the benchmark
// run it ends does not fail.
bool WriteBenchmarkPage(const std::string& dir, std::ostream& out);

}  // namespace cli
}  // namespace demogym

#endif  // DEMOGYM_CLI_BENCHMARK_PAGE_H_
