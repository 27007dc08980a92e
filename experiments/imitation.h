// The imitation pipeline (docs/design.md §8): collect demonstrations with the
// experiment's noise and starts, train an MLP by behavioural cloning (tansig
// hidden layers, purelin output, Levenberg-Marquardt, goal = the actuator
// noise power unless given, best of the restarts by training MSE), and score
// it on grid36 and random:100,7 beside the source's own result. For the
// pictures (`python3 -m demogym.report DIR`, which needs no server) the run
// also records the grid36 trajectories and the teacher's action over a map
// of two state components.
#ifndef DEMOGYM_EXPERIMENTS_IMITATION_H_
#define DEMOGYM_EXPERIMENTS_IMITATION_H_

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "clients/cpp/client.h"
#include "core/options.h"
#include "experiments/experiment.h"
#include "proto/demogym.pb.h"

namespace demogym {

// One axis of the teacher's map: `points` values of the state component
// `name`, first + i (last - first) / (points - 1), i = 0..points-1.
struct MapAxis {
  std::string name;
  double first = 0;
  double last = 0;
  int points = 0;
};

// The states the teacher's map is taken at: every (x, y) of the two axes,
// the components in `fixed` at their values, those in `from_first_start` at
// the first demonstration's initial state, all others 0. The teacher acts
// right after a reset there (its internal state fresh), without noise.
struct TeacherMapSpec {
  MapAxis x;
  MapAxis y;
  std::map<std::string, double> fixed;
  std::vector<std::string> from_first_start;
};

struct ImitationSpec {
  std::string env_id;
  std::string teacher;
  Options teacher_options;  // the teacher's (demonstrations and the teacher map)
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
  double goal = -1;               // training MSE goal; < 0: the actuator noise power (seed 001)
  double seed_train_seconds = 0;  // seed 001's MATLAB training time, 0 = not given
  int restarts = 5;               // best of 5 trainings by training MSE (docs/decisions.md)
  std::string net_init = "nguyen-widrow";  // BcOptions::net_init
  double eval_duration_s = 0;  // evaluation episodes' length; 0: the env's (the tests' short runs)
  TeacherMapSpec teacher_map;
};

// The record of an imitation experiment: kind, steps, the --list summary
// and RunImitation as its pipeline.
Experiment ImitationExperiment(std::string name, std::string source, std::string seed_result,
                               std::string target_result, ImitationSpec spec);

// Per-episode outcomes of an Evaluate reply as JSON; with `state_dim` > 0
// (the reply has trajectories) each entry also has "trajectory": "states"
// (T+1) x state_dim and "actions" T x act_dim, the applied actions.
nlohmann::json OutcomesToJson(const v1::EvaluateReply& r, int state_dim, int act_dim);

// Runs the pipeline against `client`'s server and writes DIR/dataset,
// DIR/policy.json and DIR/results.json: "kind": "imitation", "env" (its
// names and dt), per-episode outcomes of every protocol (grid36's with
// "trajectory": states and actions), the training curve and "teacher_map".
// Returns the results document; its "row" is the table row.
nlohmann::json RunImitation(Client* client, const Experiment& experiment, const ImitationSpec& spec,
                            const ExperimentRun& run, const std::string& out_dir);

}  // namespace demogym

#endif  // DEMOGYM_EXPERIMENTS_IMITATION_H_
