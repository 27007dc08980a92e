// A benchmark run (docs/design.md §8.8): the suite's cells (task, learner,
// budget, seed) and reference rows, run whole or as shard I of N, written to
// OUT, and summarised.
//
// OUT/benchmark.json   the suite document and the selection (tasks,
//                      learners, budget indices, seeds, epochs) and, for a
//                      shard, "shard": {"index", "count"}
// OUT/runs/<task>/<learner>/b<budget>/seed_<s>/run.json    (experiments/benchmark/cell.h)
// OUT/runs/.../timing.json                                 {"seconds"}, not compared
// OUT/runs/.../robustness.json  the cell's axes (cells at the task's
//                      robustness budget index; experiments/benchmark/cell.h)
// OUT/reference/<task>.json                                the reference rows
// OUT/reference/<task>.robustness.json                     the rows on every axis step
// OUT/summary.json     BenchmarkSummary's document (whole runs and merges only)
// OUT/summary.md       the Markdown summary: suite version, commit, command
// OUT/provenance.json  {"commit", "command"} of summary.md, for the page
// OUT/index.html       the results page (cli/benchmark_page.h, drawn by
//                      clients/python/demogym/report/benchmark.py)
//
// Shards: the work items are the reference rows of every selected task, then
// the cells in order task, learner, budget, seed; shard I of N runs items
// j with j mod N = I. A task's rows on the axes belong to its reference item,
// a cell's axes to the cell's item. summary.json is computed from the
// run.json, robustness.json and reference files alone, so a merge of the
// shards gives the same bytes as one unsharded run.
//
// Robustness: a run with `robustness` (not --quick, not --no-robustness)
// runs every axis of a task whose suite entry has "robustness" and whose
// robustness budget index is selected. The policy comes from run.json, so a
// kept cell (run.json exists) gets its robustness.json without training;
// an OUT made before the axes were added (or changed) is accepted when its
// benchmark.json differs only in the robustness fields, and a robustness
// file made with other axes is made again.
#ifndef DEMOGYM_EXPERIMENTS_BENCHMARK_BENCHMARK_H_
#define DEMOGYM_EXPERIMENTS_BENCHMARK_BENCHMARK_H_

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "clients/cpp/client.h"
#include "experiments/benchmark/cell.h"
#include "experiments/benchmark/suite.h"

namespace demogym {

struct BenchmarkSelection {
  std::vector<std::string> tasks;     // empty: all
  std::vector<std::string> learners;  // empty: all
  std::vector<int> budget_indices;    // empty: all (quick: the suite's quick one)
  int seeds = 0;                      // 0: the suite's (quick: its quick count)
  bool quick = false;
  int epochs = 0;          // > 0: every training's epochs (quick: the suite's quick epochs)
  bool robustness = true;  // the axes (ResolveSelection: off for quick)
};

// The selection with every default filled in, checked against the suite
// (InvalidArgument naming the unknown task, learner or budget index).
BenchmarkSelection ResolveSelection(const BenchmarkSuite& suite, BenchmarkSelection selection);
nlohmann::json SelectionToJson(const BenchmarkSelection& selection);
// benchmark.json's "selection" back (no defaults filled in, not checked).
BenchmarkSelection SelectionFromJson(const nlohmann::json& selection);

// True if the selection runs the task's robustness axes: robustness on, the
// task has axes and its robustness budget index is selected.
bool RunsRobustness(const BenchmarkSelection& selection, const BenchmarkTask& task);

// The cells of a resolved selection in order.
std::vector<BenchmarkCell> BenchmarkCells(const BenchmarkSuite& suite,
                                          const BenchmarkSelection& selection);

struct BenchmarkRunOptions {
  int shard_index = 0;
  int shard_count = 1;
  bool progress = true;
  std::string command_line;  // for summary.md
  // OUT holding another run (its benchmark.json differs): its results are
  // removed and the run starts anew, instead of InvalidArgument.
  bool replace_other_run = false;
};

// Runs the selection's items (all, or the shard's) into `out_dir`; writes
// summary.json and summary.md when the run is whole (shard_count 1).
// Returns the summary document (null for a shard).
nlohmann::json RunBenchmark(Client* client, const BenchmarkSuite& suite,
                            const BenchmarkSelection& selection, const BenchmarkRunOptions& options,
                            const std::string& out_dir);

// summary.json's document from a complete OUT (benchmark.json, every cell's
// run.json and every task's reference file): InvalidArgument naming a missing
// file. Per (task, learner, budget) and protocol, SummarizeCell of the
// per-seed successes (core/statistics.h) and the normalised score
// (learner - zero) / (teacher - zero) per seed; per (learner, budget index)
// the across-task IQM, mean, median and optimality gap of the primary
// protocol's success rates and normalised scores with stratified bootstrap
// CIs; the probability of improvement between every two learners per budget
// index; performance profiles; sample-efficiency curves.
nlohmann::json BenchmarkSummary(const std::string& out_dir);

// summary.md: the tables of the summary, the suite version, the commit
// and the command line.
std::string BenchmarkMarkdown(const nlohmann::json& summary, const std::string& commit,
                              const std::string& command_line);

// `git rev-parse HEAD` where it works, else the commit the build was
// configured at, else "unknown".
std::string CurrentCommit();

// Joins shard directories into `out_dir` (copies their runs and reference
// files; refuses parts of another suite or selection, overlapping or
// missing shards) and writes summary.json and summary.md there.
nlohmann::json MergeBenchmarkParts(const std::vector<std::string>& part_dirs,
                                   const std::string& out_dir, const std::string& command_line);

}  // namespace demogym

#endif  // DEMOGYM_EXPERIMENTS_BENCHMARK_BENCHMARK_H_
