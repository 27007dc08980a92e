// Identification model file: JSON, written atomically (temp + rename).
//   {
//     "format": "demogym-sysid-model", "version": 1,
//     "model": "nnarx",                      // ModelName (informative)
//     "unit": "mlp"|"lnu"|"qnu"|"elman", "structure": "arx"|"armax"|"oe",
//     "orders": {"na": 4, "nb": 4, "nk": 1, "nc": 1},
//     "hidden": [5],                          // MLP hidden sizes, Elman [H], [] for units
//     "inputs": ["force"], "outputs": ["theta", "x"],   // names (may be empty lists)
//     "input_scaling":  {"kind": "zscore", "offset": [...], "scale": [...]},
//     "output_scaling": {"kind": "zscore", "offset": [...], "scale": [...]},
//     "networks": [                           // one per output, in output order
//       {"num_regressors": 17, "weights": [...]}          // flat, as units.h / elman.h
//     ],                                      // (MLP: also "layer_sizes", "activations")
//     "training": {...}                       // free-form provenance (optional)
//   }
// Scaled signals are (x − offset)·scale; the regressor layout is that of
// learners/sysid/regressors.h.
#ifndef DEMOGYM_LEARNERS_SYSID_MODEL_FILE_H_
#define DEMOGYM_LEARNERS_SYSID_MODEL_FILE_H_

#include <nlohmann/json.hpp>
#include <string>

#include "learners/sysid/model.h"
#include "learners/sysid/validation.h"

namespace demogym {
namespace sysid {

nlohmann::json ModelToJson(const SysidModel& model,
                           const nlohmann::json& training = nlohmann::json::object());
// Throws InvalidArgument naming the field for anything malformed.
SysidModel ModelFromJson(const nlohmann::json& json, const std::string& source = "model",
                         nlohmann::json* training = nullptr);

void SaveModel(const std::string& path, const SysidModel& model,
               const nlohmann::json& training = nlohmann::json::object());
// NotFound for a missing file, InvalidArgument for a malformed one.
SysidModel LoadModel(const std::string& path, nlohmann::json* training = nullptr);

// A fit's stages as the model file's training block and the CLI report them:
// [{"stage", "epochs", "stop_reason", "mse_final_scaled"}], one per training run.
nlohmann::json FitStagesJson(const FitReport& report);

// The model file's training block of a fit with `options`: {"epochs",
// "weight_decay", "skip", "seed", "truncated_jacobian", "estimation_samples",
// "stages": FitStagesJson, "seconds"}; callers add their provenance (the
// dataset, the split, ...).
nlohmann::json FitTrainingJson(const SysidOptions& options, const FitReport& report);

// One output's correlation tests as the CLI and the experiments report them:
// {"pass", "verdicts": {name: bool}, "band": 1.96/sqrt(N), "samples",
//  "tests": [{"name", "input", "lags", "values", "band", "outside",
//  "max_abs", "pass"}]}.
nlohmann::json CorrelationReportToJson(const CorrelationReport& report);

}  // namespace sysid
}  // namespace demogym

#endif  // DEMOGYM_LEARNERS_SYSID_MODEL_FILE_H_
