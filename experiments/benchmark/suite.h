// A benchmark suite (docs/design.md §8.8): tasks, label budgets, learners,
// protocols and seeds, read from ONE JSON file. The built-in suite
// imitation-v1 is experiments/benchmark/imitation_v1.json, embedded into the
// binary at build time (the same file the Python package reads); any other
// suite (a test's tiny one) is read with LoadSuiteFile.
//
// The file:
//   {"format": "demogym-benchmark-suite", "name": "imitation-v1",
//    "version": "1.0.0", "description": "...",
//    "seeds": 5, "seed_stride": 1000,        // run i's seed s = i * stride
//    "primary_protocol": "grid36",           // the aggregates' score
//    "bootstrap": {"reps": 50000, "profile_reps": 2000, "seed": 0},
//    "quick": {"budget_index": 0, "seeds": 2, "epochs": 0,   // epochs 0: the task's
//              "learner_caps": {"validation_episodes": 20}},  // upper bounds, quick only
//    "learners": [{"name": "bc", "kind": "bc", ...parameters}, ...],
//    "tasks": [{"name", "env_id", "teacher", "teacher_options", "env_options"
//               (collection: noise and all; execution drops actuator_noise_*),
//               "init": "fixed" | "random", "episode_duration_s",
//               "train": {"inputs", "hidden", "target", "goal", "epochs", "restarts"},
//               "budgets": [labels...] (ascending), "protocols": [...],
//               "learners": {NAME: {parameter overrides}},
//               "robustness": {"budget_index": 2, "protocol": "grid36",
//                              "axes": [{"name", "option", "values": [...]}, ...]}}, ...]}
// Robustness (docs/design.md §8.8): the cells at budget_index also run every
// axis step, a step being the task's execution options with that one env
// option replaced by the value, on `protocol`. An axis's option must be a
// numeric option of the env (the error names the env's options).
// Learner kinds and their parameters (a task may override any of them):
//   bc           -
//   dart         probe_fraction (of the budget for the BC probe, in (0, 1))
//   dagger       init_fraction, rounds, episodes_per_round, round_duration_s,
//                beta_schedule, round_epochs, round_restarts, validation_episodes
//   bc-ensemble  members, member_restarts
#ifndef DEMOGYM_EXPERIMENTS_BENCHMARK_SUITE_H_
#define DEMOGYM_EXPERIMENTS_BENCHMARK_SUITE_H_

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/options.h"

namespace demogym {

struct BenchmarkTrain {
  std::vector<std::string> inputs;  // empty: the whole observation
  std::vector<int> hidden = {5};
  std::string target = "applied";  // applied | teacher (BcOptions::target)
  double goal = 0;
  int epochs = 500;
  int restarts = 5;
  std::string net_init = "nguyen-widrow";  // BcOptions::net_init
};

struct BenchmarkAxis {
  std::string name;    // e.g. "pole-mass"
  std::string option;  // the env option it sweeps, e.g. "pole_mass"
  std::vector<double> values;
};

struct BenchmarkRobustness {
  int budget_index = -1;  // -1: the task has no robustness axes
  std::string protocol = "grid36";
  std::vector<BenchmarkAxis> axes;

  bool enabled() const { return budget_index >= 0 && !axes.empty(); }
};

struct BenchmarkTask {
  std::string name;
  std::string env_id;
  std::string teacher;
  Options teacher_options;
  Options env_options;  // collection
  std::string init = "fixed";
  double episode_duration_s = 50;
  BenchmarkTrain train;
  std::vector<int> budgets;  // teacher labels, ascending
  std::vector<std::string> protocols;
  nlohmann::json learner_overrides = nlohmann::json::object();  // NAME -> {parameter: value}
  BenchmarkRobustness robustness;

  // Execution: env_options without the actuator disturbance (docs/design.md §8).
  Options ExecutionOptions() const;
  // The execution options with the axis's option set to `value`.
  Options AxisStepOptions(const BenchmarkAxis& axis, double value) const;
};

struct BenchmarkLearner {
  std::string name;
  std::string kind;  // bc | dart | dagger | bc-ensemble
  nlohmann::json parameters = nlohmann::json::object();
};

struct BenchmarkQuick {
  int budget_index = 0;
  int seeds = 2;
  int epochs = 0;  // > 0: every training's epochs in a quick run
  // upper bounds on learner parameters in a quick run (each applies where a
  // learner's parameters, with the task's overrides, set that name higher)
  nlohmann::json learner_caps = nlohmann::json::object();
};

struct BenchmarkSuite {
  std::string name;
  std::string version;
  std::string description;
  int seeds = 5;
  uint64_t seed_stride = 1000;
  std::string primary_protocol = "grid36";
  int bootstrap_reps = 50000;
  int profile_reps = 2000;
  uint64_t bootstrap_seed = 0;
  BenchmarkQuick quick;
  std::vector<BenchmarkLearner> learners;
  std::vector<BenchmarkTask> tasks;
  nlohmann::json document;  // the file as read

  const BenchmarkTask& Task(const std::string& name) const;        // InvalidArgument if unknown
  const BenchmarkLearner& Learner(const std::string& name) const;  // InvalidArgument if unknown
  // The learner's parameters with the task's overrides applied.
  nlohmann::json Parameters(const BenchmarkLearner& learner, const BenchmarkTask& task) const;
  // The parameters a cell runs with: Parameters, and in a quick run each
  // quick.learner_caps bound applied (what run.json records).
  nlohmann::json CellParameters(const BenchmarkLearner& learner, const BenchmarkTask& task,
                                bool quick) const;
};

// Parses a suite document; InvalidArgument naming the field (and `source`).
BenchmarkSuite ParseSuite(const nlohmann::json& document, const std::string& source);
// Reads and parses a suite file.
BenchmarkSuite LoadSuiteFile(const std::string& path);
// The built-in suites' names ("imitation-v1").
std::vector<std::string> BuiltinSuiteNames();
// A built-in suite; InvalidArgument listing the names for an unknown one.
BenchmarkSuite BuiltinSuite(const std::string& name);

}  // namespace demogym

#endif  // DEMOGYM_EXPERIMENTS_BENCHMARK_SUITE_H_
