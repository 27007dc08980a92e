// The built-in suites' files and their shipped baseline archives
// (experiments/benchmark/archive.h), embedded at build time (experiments/
// CMakeLists.txt generates builtin_suites.cc from builtin_suites.cc.in and
// each JSON file), and the commit the binary was configured at.
#ifndef DEMOGYM_EXPERIMENTS_BENCHMARK_BUILTIN_SUITES_H_
#define DEMOGYM_EXPERIMENTS_BENCHMARK_BUILTIN_SUITES_H_

#include <vector>

namespace demogym {

struct BuiltinSuiteText {
  const char* name;  // "imitation-v1"
  const char* file;  // its path in the repository
  const char* text;  // the file's bytes
};

const std::vector<BuiltinSuiteText>& BuiltinSuiteTexts();
// The baseline archives (experiments/benchmark/baselines/), by suite name.
const std::vector<BuiltinSuiteText>& BuiltinBaselineTexts();

// `git rev-parse HEAD` of the source tree when the build was configured, or
// "unknown".
const char* BuildCommit();

}  // namespace demogym

#endif  // DEMOGYM_EXPERIMENTS_BENCHMARK_BUILTIN_SUITES_H_
