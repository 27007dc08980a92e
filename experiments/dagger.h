// DAgger with the server's teachers (Ross, Gordon & Bagnell 2011,
// Algorithm 3.1): round 0 is behavioural cloning of the initial data (a
// dataset directory, or N teacher demonstrations); round r >= 1 runs the
// round r-1 pupil in the loop at beta_r (Demonstrate's mixture, teachers/
// common/mixing.h) from the task's random starts, lets the teacher label
// every visited state, aggregates all rounds' data and retrains by LM from
// the previous round's weights (warm start; optionally also from fresh
// starts, the validation picking among them). Every round's pupil is scored
// on a validation protocol disjoint from grid36 and random:100,7; the kept
// policy is the round with the most validation successes (ties: the earlier
// round, i.e. fewer teacher labels; docs/decisions.md "DAgger").
//
// Seeds (collection and training vary with `seed`; evaluation seeds do not):
//   collection base B = 1,000,000 (1 + seed); initial episode k: B + k;
//   round r episode k: B + 1000 r + k (k < 1000);
//   validation: random:V,500000 (starts 500000..500000+V-1) in every round
//   and for every seed, so rounds compare on the same starts;
//   training of round r: BcOptions.seed = seed + 100 r.
//
// Files in OUT: round_<r>/dataset (Minari layout: that round's NEW episodes,
// with infos/acted_by for r >= 1), round_<r>/policy.json, policy.json (the
// chosen round's) and rounds.json:
//   {"kind": "dagger", "env_id", "teacher", "beta_schedule", "inputs",
//    "hidden", "target", "validation_protocol_first_seed",
//    "rounds": [{"round", "beta", "episodes", "samples" (new), "teacher_
//      labelled_samples" (all aggregated), "train_mse", "validation":
//      {"protocol", "successes", "episodes"}, "grid36": {"successes",
//      "episodes"} (for the picture only, never used to choose), "seconds"
//      (collect + retrain + validate), "policy", "dataset"}],
//    "chosen_round", "chosen_by": "validation"}
#ifndef DEMOGYM_EXPERIMENTS_DAGGER_H_
#define DEMOGYM_EXPERIMENTS_DAGGER_H_

#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "clients/cpp/client.h"
#include "core/options.h"
#include "envs/common/env.h"
#include "experiments/experiment.h"
#include "learners/dataset.h"
#include "learners/policy_file.h"

namespace demogym {

// beta_r of round r >= 1 (round 0 is the teacher alone, beta 1):
//   "linear:R0"  beta_r = max(0, 1 - r / R0), R0 > 0
//   "exp:P"      beta_r = P^r, P in [0, 1]
//   "C"          beta_r = C, C in [0, 1]
struct BetaSchedule {
  enum class Kind { kLinear, kExp, kConstant };
  Kind kind = Kind::kLinear;
  double parameter = 3;
  std::string text = "linear:3";

  double Beta(int round) const;
};

// Throws InvalidArgument naming the text and the expected forms (beta
// outside [0, 1], R0 <= 0, junk).
BetaSchedule ParseBetaSchedule(const std::string& text);

struct DaggerSpec {
  std::string env_id;
  std::string teacher;
  Options env_options;      // collection: noise and all (execution drops the actuator noise)
  Options teacher_options;  // the teacher's
  // round 0's data: a dataset directory of env_id, or init_episodes
  // demonstrations (init fixed | random) of init_duration_s each
  std::string init_data_dir;
  int init_episodes = 2;
  std::string init = "fixed";
  double init_duration_s = 50;
  int rounds = 8;  // DAgger rounds after round 0
  int episodes_per_round = 5;
  double duration_s = 20;
  std::string beta_schedule = "linear:3";
  std::vector<int> hidden = {5};
  std::vector<std::string> inputs;  // empty: the whole observation
  std::string target = "teacher";   // the teacher's labels (the only meaningful one)
  int epochs = 300;                 // round 0
  int round_epochs = 0;             // rounds >= 1 (warm started); 0: epochs
  int restarts = 3;                 // round 0: best of these fresh starts
  // rounds >= 1: candidates, the warm start + (this - 1) fresh starts, each
  // validated; the round's policy is the candidate best on validation (ties:
  // the earlier, the warm start first)
  int round_restarts = 1;
  std::string net_init = "nguyen-widrow";  // fresh starts' (BcOptions::net_init)
  double goal = 0;                         // training MSE goal (teacher labels are noise-free)
  uint64_t seed = 0;
  int validation_episodes = 100;  // random:V,500000 (docs/decisions.md: 20 saturates)
  bool grid36 = true;             // score every round on grid36 too (the picture)
  bool progress = true;           // lines on stderr
  std::string dataset_id = "demogym/dagger-v0";
};

constexpr uint64_t kDaggerValidationSeed = 500000;

struct DaggerResult {
  nlohmann::json rounds;  // rounds.json's document
  int chosen_round = 0;
  std::shared_ptr<const Policy> policy;  // the chosen round's
  int samples = 0;
  double train_mse = 0;
  double train_seconds = 0;  // the chosen round's training, all restarts
  int restarts = 1;          // the chosen round's
  int epochs = 0;            // the chosen round's
};

// Checks `spec` and, through `client`, that the env has the teacher and the
// initial dataset is of the env. Throws InvalidArgument "FIELD: what" with
// FIELD the DaggerSpec member at fault (rounds, beta_schedule, teacher,
// init_data_dir, ...), so that callers can name their own option.
void CheckDaggerSpec(Client* client, const DaggerSpec& spec);

// `options` with the observation convention the initial dataset `initial`
// (read from `dir`) was collected under (its recorded env_options, the
// options `env` marks observation_convention; docs/design.md §7.4) added;
// InvalidArgument naming both values when `options` set one otherwise.
Options WithInitDataConvention(const EnvSpec& env, const Dataset& initial, const std::string& dir,
                               const Options& options);

// Runs DAgger against `client`'s server, writing OUT's files (above) to
// `out_dir` (created), with progress lines on stderr. CheckDaggerSpec first.
DaggerResult RunDagger(Client* client, const DaggerSpec& spec, const std::string& out_dir);

// The job a DAgger directory holds (round_<r>/round.json's "job"): every
// DaggerSpec field that changes a round's files (all but `rounds`, so that
// more rounds extend a run, and `progress`). A directory whose job equals it
// resumes.
nlohmann::json DaggerJobFingerprint(const DaggerSpec& spec);

// The record of a DAgger experiment (kind "dagger"): RunDagger with
// ExperimentRun.seed as `seed` (and .epochs for both epoch counts), then the
// chosen policy on run.protocols. results.json: "kind": "dagger", "rounds"
// (rounds.json's document), "row" with the imitation row's keys ("grid36",
// "random:100,7", "final_mse", "samples" = teacher-labelled samples,
// "train_seconds_per_restart", ...) and "chosen_round".
Experiment DaggerExperiment(std::string name, std::string source, std::string seed_result,
                            std::string target_result, DaggerSpec spec);

}  // namespace demogym

#endif  // DEMOGYM_EXPERIMENTS_DAGGER_H_
