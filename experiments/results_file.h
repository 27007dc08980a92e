// What the experiments write: results.json's layout helpers and its writer.
#ifndef DEMOGYM_EXPERIMENTS_RESULTS_FILE_H_
#define DEMOGYM_EXPERIMENTS_RESULTS_FILE_H_

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>

#include "core/options.h"

namespace demogym {

// Finite numbers as numbers, others (a diverged free run) as null.
nlohmann::json FiniteOrNull(const Eigen::Ref<const Eigen::VectorXd>& values);

// A row-major rows x cols matrix as `rows` arrays of `cols` numbers, each
// rounded to 7 significant digits (the pictures' precision; results.json
// stays a few MB with the grid36 trajectories in it).
nlohmann::json RoundedRows(const double* data, int rows, int cols);

// Options as a JSON object (numbers, text, lists of numbers, flags).
nlohmann::json OptionsToJson(const Options& options);

// The text of results.json: indented by one space, arrays of plain values
// (numbers, text, flags, null) on one line, so that a trajectory is one line
// per time step.
std::string FormatResults(const nlohmann::json& results);

// Writes FormatResults(results) and a newline to `path` atomically.
void WriteResults(const std::string& path, const nlohmann::json& results);

}  // namespace demogym

#endif  // DEMOGYM_EXPERIMENTS_RESULTS_FILE_H_
