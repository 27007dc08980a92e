// What the experiments write: the dataset of a collection, results.json's
// header, layout helpers and its writer.
#ifndef DEMOGYM_EXPERIMENTS_RESULTS_FILE_H_
#define DEMOGYM_EXPERIMENTS_RESULTS_FILE_H_

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "clients/cpp/demonstrations.h"
#include "core/options.h"
#include "envs/common/env.h"
#include "experiments/experiment.h"
#include "learners/dataset.h"

namespace demogym {

// The dataset of a collection `job` answered by `demos`: the env's spaces,
// the episodes, and the provenance every dataset carries (env_id, teacher,
// episodes, seed, init, duration_s, dt and the observation, action and state
// names) updated with `provenance` (the experiment, the options, ...).
Dataset DatasetOfDemonstrations(std::string dataset_id, const DemonstrationJob& job,
                                Demonstrations demos, const nlohmann::json& provenance);

// The head of an imitation or DAgger results.json: {"kind": kind,
// "experiment": its name, "source": its source, "env_id": env_id, "env": {dt,
// state_names, observation_names, action_names} of `env`}; the caller adds
// the rest (the row, the evaluations, ...).
nlohmann::json ResultsHeader(const std::string& kind, const Experiment& experiment,
                             const std::string& env_id, const EnvSpec& env);

// What an imitation or DAgger table row says of its run.
struct TrainingRow {
  std::string teacher;
  std::string demos;  // e.g. "5 x 50 s"
  std::string init;
  double sensor_noise_deg = 0;
  double actuator_noise_power = 0;
  std::vector<int> hidden;
  std::string target;
  std::vector<std::string> inputs;
  double goal = 0;
  double final_mse = 0;
  int epochs = 0;
  double train_seconds = 0;  // all restarts
  int restarts = 1;
  int samples = 0;
};

// results.json's "row" of an imitation or DAgger run: the experiment's name,
// source, seed_result and target_result, `r`'s fields under their names and
// train_seconds_per_restart; the caller adds its own (stop_reason, ...).
nlohmann::json ResultsRow(const Experiment& experiment, const TrainingRow& r);

// Finite numbers as numbers, others (a diverged free run) as null.
nlohmann::json FiniteOrNull(const Eigen::Ref<const Eigen::VectorXd>& values);

// A row-major rows x cols matrix as `rows` arrays of `cols` numbers, each
// rounded to 7 significant digits (the pictures' precision; results.json
// stays a few MB with the grid36 trajectories in it).
nlohmann::json RoundedRows(const double* data, int rows, int cols);

// OptionsToJson (options as a JSON object) is learners/policy_file.h's.

// The text of results.json: indented by one space, arrays of plain values
// (numbers, text, flags, null) on one line, so that a trajectory is one line
// per time step.
std::string FormatResults(const nlohmann::json& results);

// Writes FormatResults(results) and a newline to `path` atomically.
void WriteResults(const std::string& path, const nlohmann::json& results);

}  // namespace demogym

#endif  // DEMOGYM_EXPERIMENTS_RESULTS_FILE_H_
