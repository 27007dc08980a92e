// One benchmark cell (docs/design.md §8.8): a (task, learner, budget, seed)
// run against a server — the learner spends at most `budget` teacher labels
// (counted as the steps of the episodes the server's Demonstrate replies
// return), its policy is scored on the task's protocols server-side, and the
// run's document (run.json) records every collection, the labels used and
// every evaluation episode's start state, seed, outcome and steps. The
// document holds no wall times, so a cell run twice gives the same bytes.
//
// Splitting L labels into demonstrations of at most M steps: n = ceil(L / M)
// episodes of floor(L / n) steps each (from the task's init mode).
// Learners (their parameters: experiments/benchmark/suite.h):
//   bc           the task's demonstrations (collection seed s: episode k
//                seeded s + k), the task's LM recipe (experiments/imitation.h).
//   dart         Laskey et al. 2017: a BC probe on probe_fraction of the
//                budget; its mean squared error against the teacher's labels
//                on that data, sigma^2, sets the injected noise: the rest of
//                the budget is demonstrated with the actuator disturbance's
//                power raised by sigma^2 * hold (std sigma held as the task's
//                disturbance), episodes continuing the probe's indices; the
//                final net is fit to the teacher's labels of all the data.
//   dagger       experiments/dagger.h's loop: init_fraction of the budget as
//                the task's demonstrations, the rest in `rounds` equal rounds
//                of the pupil in the loop (random starts, episodes of at most
//                round_duration_s); the round kept by validation.
//   bc-ensemble  bc's data; `members` nets, each fit to a bootstrap resample
//                of the samples (draws BootstrapDraw(s + 7919 (k + 1), i)
//                mod n), weights seeded s + 100 (k + 1); the policy is their
//                average folded into one net (learners/mlp_ensemble.h).
#ifndef DEMOGYM_EXPERIMENTS_BENCHMARK_CELL_H_
#define DEMOGYM_EXPERIMENTS_BENCHMARK_CELL_H_

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "clients/cpp/client.h"
#include "experiments/benchmark/suite.h"

namespace demogym {

struct BenchmarkCell {
  std::string task;
  std::string learner;
  int budget_index = 0;
  int budget = 0;
  int seed_index = 0;
  uint64_t seed = 0;

  // "<task>/<learner>/b<budget>/seed_<seed>"
  std::string Path() const;
};

struct CellRunOptions {
  int epochs = 0;         // > 0: every training's epochs (a quick run)
  bool quick = false;     // a quick run: the suite's quick.learner_caps apply
  std::string work_dir;   // scratch (DAgger's rounds); removed afterwards
  bool progress = false;  // lines on stderr
};

struct CellResult {
  nlohmann::json run;  // run.json's document
  double seconds = 0;  // wall time (kept out of run.json)
};

// Runs one cell. InvalidArgument when the budget cannot hold one label per
// collection the learner needs; Internal if the server returned more labels
// than the budget.
CellResult RunBenchmarkCell(Client* client, const BenchmarkSuite& suite, const BenchmarkCell& cell,
                            const CellRunOptions& options);

// The reference rows of a task: the teacher, a zero-action policy and the
// uniform-random teacher (seeded by each episode's seed) on every protocol,
// with the execution options. {"task", "env_id", "protocols": {P: {"teacher"
// | "zero" | "random": {"episodes", "successes", "success_rate",
// "per_episode"}}}}.
nlohmann::json RunReferenceRows(Client* client, const BenchmarkTask& task);

// Robustness (docs/design.md §8.8): every axis step of the task (the
// execution options with the axis's option set to the step's value) on the
// task's robustness protocol. "axes": [{"name", "option", "values", "steps":
// [{"value", "episodes", "successes", "success_rate", "per_episode"}]}], the
// per-episode entries as run.json's.
//
// robustness.json of a cell: the policy stored in its run.json (`run`), so
// axes can be added to a finished run without training again. {"format",
// "task", "learner", "budget", "seed", "protocol", "axes"}; no wall times.
nlohmann::json RunCellRobustness(Client* client, const BenchmarkTask& task,
                                 const nlohmann::json& run);
// The reference rows on every axis step: {"format", "task", "protocol",
// "rows": {"teacher" | "zero" | "random": {"axes"}}}.
nlohmann::json RunReferenceRobustness(Client* client, const BenchmarkTask& task);
// True if a robustness document (a cell's or the reference rows') was made
// with the task's current axes (protocol, names, options and values): such a
// file is kept, any other is made again.
bool RobustnessMatches(const nlohmann::json& document, const BenchmarkTask& task);

}  // namespace demogym

#endif  // DEMOGYM_EXPERIMENTS_BENCHMARK_CELL_H_
