// summary.md of a benchmark run (docs/design.md §8.8): BenchmarkMarkdown
// (declared in benchmark.h) and the wall time per cell, which is kept out of
// summary.json.
#ifndef DEMOGYM_EXPERIMENTS_BENCHMARK_BENCHMARK_MARKDOWN_H_
#define DEMOGYM_EXPERIMENTS_BENCHMARK_BENCHMARK_MARKDOWN_H_

#include <filesystem>
#include <string>

#include "experiments/benchmark/benchmark.h"

namespace demogym {

// The table of wall time per cell from OUT's timing.json files, per task and
// learner; "" when there are none.
std::string BenchmarkTimingMarkdown(const std::filesystem::path& out);

}  // namespace demogym

#endif  // DEMOGYM_EXPERIMENTS_BENCHMARK_BENCHMARK_MARKDOWN_H_
