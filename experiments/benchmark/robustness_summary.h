// The robustness part of a benchmark summary (docs/design.md §8.8): per task
// and learner the robustness score (RealAIGym's: the mean over the axes of
// the mean success rate over the axis's steps) with a bootstrap 95 % interval
// over seeds, the per-axis curves and the reference rows' scores; across
// tasks the mean score. Read from the cells' robustness.json files.
#ifndef DEMOGYM_EXPERIMENTS_BENCHMARK_ROBUSTNESS_SUMMARY_H_
#define DEMOGYM_EXPERIMENTS_BENCHMARK_ROBUSTNESS_SUMMARY_H_

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/statistics.h"
#include "experiments/benchmark/benchmark.h"

namespace demogym {

// summary.json's "robustness"; null when no axes ran. InvalidArgument naming
// a missing robustness file or one made with other axes.
nlohmann::json RobustnessSummary(const std::filesystem::path& out, const BenchmarkSuite& suite,
                                 const BenchmarkSelection& sel, const BootstrapOptions& boot);

// summary.md's robustness tables: score per task and learner with the
// reference rows, and the success per axis step.
std::string RobustnessMarkdown(const nlohmann::json& robustness,
                               const std::vector<std::string>& learners);

}  // namespace demogym

#endif  // DEMOGYM_EXPERIMENTS_BENCHMARK_ROBUSTNESS_SUMMARY_H_
