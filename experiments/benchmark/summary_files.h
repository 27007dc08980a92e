// Helpers shared by the benchmark's run, summary and Markdown files
// (experiments/benchmark/benchmark.cc, robustness_summary.cc,
// benchmark_markdown.cc): where OUT's files live, reading them, and the
// number formats of summary.json and summary.md (docs/design.md §8.8).
#ifndef DEMOGYM_EXPERIMENTS_BENCHMARK_SUMMARY_FILES_H_
#define DEMOGYM_EXPERIMENTS_BENCHMARK_SUMMARY_FILES_H_

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "core/statistics.h"
#include "experiments/benchmark/benchmark.h"

namespace demogym {
namespace benchmark_files {

// OUT's JSON file `path`; InvalidArgument naming `what` when it is missing
// or not JSON.
nlohmann::json ReadJson(const std::filesystem::path& path, const std::string& what);

// OUT/runs/<cell>/run.json, OUT/reference/<task>.json, and the robustness
// files beside them.
std::filesystem::path RunPath(const std::filesystem::path& out, const BenchmarkCell& cell);
std::filesystem::path ReferencePath(const std::filesystem::path& out, const std::string& task);
std::filesystem::path RobustnessPath(const std::filesystem::path& out, const BenchmarkCell& cell);
std::filesystem::path ReferenceRobustnessPath(const std::filesystem::path& out,
                                              const std::string& task);

// Whether the cell runs its task's axes in this selection.
bool CellRunsRobustness(const BenchmarkSuite& suite, const BenchmarkSelection& sel,
                        const BenchmarkCell& cell);

// The manifest without the robustness fields: two runs equal in this are the
// same cells, so axes may be added to (or changed in) an existing OUT.
nlohmann::json WithoutRobustness(nlohmann::json manifest);

// WithoutRobustness without the learners' recipes as well: each learner's
// parameters (its name and kind stay), the tasks' learner overrides and the
// quick block's learner caps. Two
// runs equal in this score the same cells on the same tasks, budgets,
// protocols and seeds; a kept cell is checked against its recorded
// "parameters" (StaleCell).
nlohmann::json WithoutLearnerParameters(nlohmann::json manifest);

// Whether `manifest` is the run of `existing` with tasks added to its suite
// (and to the selection, which names the earlier tasks as before): equal in
// WithoutLearnerParameters once the added tasks are left out, the suite's
// version and description aside (labels: a new task is a new minor version).
// The earlier tasks' cells are then the same cells.
bool AddsTasks(const nlohmann::json& existing, const nlohmann::json& manifest);

// Whether the cell's run.json `run` was made with other parameters (or
// another kind) of its learner than `suite` now gives it (in a quick run:
// with its caps), so it must run again.
bool StaleCell(const BenchmarkSuite& suite, const BenchmarkCell& cell, const nlohmann::json& run,
               bool quick);

// benchmark.json's document.
nlohmann::json Manifest(const BenchmarkSuite& suite, const BenchmarkSelection& selection);

nlohmann::json IntervalJson(const Interval& i);
nlohmann::json EstimateJson(const Estimate& e);

// The suite's bootstrap for `runs` runs per task: the expanded percentile,
// or the plain one for a single run.
BootstrapOptions Bootstrap(const BenchmarkSuite& suite, int runs, int reps);

// An evaluation's success rate; (learner - zero) / (teacher - zero), NaN
// where teacher == zero; null for a NaN.
double Rate(const nlohmann::json& evaluation);
double Normalised(double rate, double zero, double teacher);
nlohmann::json NumberOrNull(double x);

// "0.97"; "–" for a NaN. "0.97 [0.90, 1.00]" of {"point", "ci"}; "–" for null.
std::string Fixed(double x, int digits);
std::string WithCi(const nlohmann::json& estimate, int digits = 2);

}  // namespace benchmark_files
}  // namespace demogym

#endif  // DEMOGYM_EXPERIMENTS_BENCHMARK_SUMMARY_FILES_H_
