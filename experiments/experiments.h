// The seed experiments (SPEC §8): collect demonstrations with the seed's
// noise and starts, train an MLP by behavioural cloning (one tansig hidden
// layer, purelin output, Levenberg-Marquardt, 500 epochs, goal = actuator
// noise power), and score it on grid36 and random:100,7 beside the seed's
// own result. The same pipeline runs the imitation experiments the issues
// add for the other envs (furuta-bc).
#ifndef DEMOGYM_EXPERIMENTS_EXPERIMENTS_H_
#define DEMOGYM_EXPERIMENTS_EXPERIMENTS_H_

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "clients/cpp/client.h"

namespace demogym {

struct ExperimentSpec {
  std::string name;
  std::string env_id;
  std::string teacher;
  int demos = 5;
  double demo_duration_s = 50;
  std::string init = "fixed";  // fixed | random
  double sensor_noise_deg = 0;
  double actuator_noise_power = 0;
  double actuator_noise_hold_s = 1.0;
  std::vector<int> hidden = {5};
  Options env_options;              // env options for collection and execution
  std::vector<std::string> inputs;  // empty = the whole observation
  std::string target = "applied";   // what the net imitates (BcOptions::target)
  int epochs = 500;
  double goal = -1;                 // training MSE goal; < 0: the actuator noise power (seed 001)
  std::string source = "seed 001";  // where the experiment and its result come from
  std::string seed_result;          // the source's result ("" = none)
  std::string target_result;        // the target, e.g. ">= 30/36" ("" = the seed's)
  double seed_train_seconds = 0;    // seed 001's MATLAB training time, 0 = not given
  int restarts = 5;                 // best of 5 trainings by training MSE (docs/decisions.md)
};

const std::vector<ExperimentSpec>& SeedExperiments();
// NotFound listing the names for an unknown one.
const ExperimentSpec& FindExperiment(const std::string& name);

struct ExperimentOverrides {
  int epochs = 0;     // 0: the spec's
  uint64_t seed = 0;  // demonstrations seeded seed + k; training seed
  std::vector<std::string> protocols = {"grid36", "random:100,7"};
  bool progress = true;
};

// Runs the experiment against `client`'s server and writes DIR/dataset,
// DIR/policy.json and DIR/results.json (with per-episode outcomes and the
// training curve). Returns the results document; its "row" is the table row.
nlohmann::json RunExperiment(Client* client, const ExperimentSpec& spec,
                             const ExperimentOverrides& overrides, const std::string& out_dir);

}  // namespace demogym

#endif  // DEMOGYM_EXPERIMENTS_EXPERIMENTS_H_
