// What the experiments write: the dataset of a collection, results.json's
// header, layout helpers and its writer.
#ifndef DEMOGYM_EXPERIMENTS_RESULTS_FILE_H_
#define DEMOGYM_EXPERIMENTS_RESULTS_FILE_H_

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>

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
