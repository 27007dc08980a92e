// A benchmark run's results archive and the comparison against shipped
// baselines (docs/design.md §8.8): the outcomes of a run, not its policies,
// in one compact JSON file, enough for BenchmarkSummary to recompute the
// same summary; the suite's baseline run shipped as such a file
// (experiments/benchmark/baselines/, embedded into the binary); a user's run
// summarised beside it without rerunning anything.
//
// The archive (format "demogym-benchmark-archive", version 1), one entry a
// line, keys sorted, so the same run always gives the same bytes:
//   {"format": "demogym-benchmark-archive", "version": 1,
//    "suite": {the suite document}, "selection": {benchmark.json's},
//    "reference": [{"task", "protocols": {P: {"teacher" | "zero" | "random":
//                    {"outcomes": "1101…", "steps": [...]}}},
//                   "robustness": {"protocol", "rows": {WHO: {"axes": AXES}}}}, ...],
//    "cells": [{"task", "learner", "budget_index", "budget", "seed_index",
//               "seed", "epochs", "labels_used",
//               "protocols": {P: {"outcomes", "steps"}},
//               "robustness": {"protocol", "axes": AXES}}, ...]}
//   AXES: [{"name", "option", "values", "steps": [{"value", "outcomes",
//           "steps"}]}]
// "outcomes" has one character per episode of the protocol, in its episode
// order ('1' success, '0' not), "steps" each episode's step count; the
// episodes' start states and seeds are the protocol's. "robustness" is there
// only where the run has robustness files. "epochs" is the cell's training
// epochs override (0: the suite's), so a cell can be rerun exactly.
#ifndef DEMOGYM_EXPERIMENTS_BENCHMARK_ARCHIVE_H_
#define DEMOGYM_EXPERIMENTS_BENCHMARK_ARCHIVE_H_

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace demogym {

constexpr char kBenchmarkArchiveFormat[] = "demogym-benchmark-archive";
constexpr int kBenchmarkArchiveVersion = 1;

// The archive's bytes of a complete, whole (or merged) benchmark run in
// `run_dir`: InvalidArgument for a shard, a missing file, or a run.json
// whose counts disagree with its episodes.
std::string PackBenchmarkArchive(const std::string& run_dir);

// One cell's archive entry from its run.json document (and its
// robustness.json document, or null).
nlohmann::json ArchiveCell(const nlohmann::json& run, const nlohmann::json& robustness);

// Parses archive text; InvalidArgument naming `source` for another format
// or version.
nlohmann::json ParseBenchmarkArchive(const std::string& text, const std::string& source);

// Writes the archive as a benchmark run directory (benchmark.json, the
// cells' run.json and robustness.json, the reference files) that
// BenchmarkSummary reads to the same summary as the original run.
void UnpackBenchmarkArchive(const nlohmann::json& archive, const std::string& out_dir);

// The shipped baselines' names ("imitation-v1") and one of them parsed;
// InvalidArgument listing the names for an unknown one.
std::vector<std::string> BuiltinBaselineNames();
nlohmann::json BuiltinBaseline(const std::string& name);

// `demogym benchmark compare`: the run in `run_dir` (a whole or merged
// benchmark run; its learners may be any names, e.g. a Python learner's)
// beside the baseline archive's learners, on the run's tasks and budget
// indices and the first min(run, baseline) seeds, written to `out_dir`
// (benchmark.json, runs/, reference/ from the baseline, summary.json,
// summary.md with the probability of improvement of every run learner over
// every baseline learner). A run learner named like a baseline learner is
// renamed NAME-user. InvalidArgument when run_dir is not a benchmark run, the
// suites' names or versions differ, or the baseline lacks a task, budget or
// seed (named). Returns the summary.
nlohmann::json CompareWithBaseline(const std::string& run_dir, const nlohmann::json& archive,
                                   const std::string& out_dir, const std::string& command_line);

}  // namespace demogym

#endif  // DEMOGYM_EXPERIMENTS_BENCHMARK_ARCHIVE_H_
