// The identification pipeline (docs/design.md §7, §8): collect
// identification data from an env with an excitation teacher, cut it into
// records and into an estimation and a validation part, fit the seed's
// models (learners/sysid), validate them on the held-out part (1-step,
// k-step and free-run errors, the correlation tests) and put the numbers
// beside the seed's. Each experiment gives its plan (data, split, models)
// and its table rows; data, split and model choices: docs/decisions.md
// "Identification".
#ifndef DEMOGYM_EXPERIMENTS_IDENTIFICATION_H_
#define DEMOGYM_EXPERIMENTS_IDENTIFICATION_H_

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "clients/cpp/client.h"
#include "clients/cpp/demonstrations.h"
#include "experiments/experiment.h"
#include "learners/sysid/model.h"

namespace demogym {

// One model of an experiment.
struct ModelPlan {
  std::string key;    // model file stem and key in predictions.json
  std::string label;  // table name (the seed's where it has one)
  sysid::SysidOptions options;
  // The plan's inputs and outputs this model maps (empty: all of them), e.g.
  // one SISO model per input/output pair.
  std::vector<std::string> inputs, outputs;
  // Fits with seeds options.seed + 1000 r, r < restarts, and keeps the one
  // with the least validation one-step MSE (summed over its outputs).
  int restarts = 1;
};

// A model plan: `model` as sysid::ParseModelName reads it, orders na, nb,
// nk = 1, nc, hidden layer sizes and epochs.
ModelPlan MakeModelPlan(const std::string& key, const std::string& label, const std::string& model,
                        int na, int nb, int nc, std::vector<int> hidden, int epochs);

// The run's epochs: run.epochs if given, else `quick` for --quick, else `full`.
int PlanEpochs(const ExperimentRun& run, int full, int quick);

// What an experiment collects, how it cuts the data and what it fits.
struct IdentificationPlan {
  DemonstrationJob job;
  std::vector<std::string> inputs;   // action names
  std::vector<std::string> outputs;  // observation names
  std::vector<std::string> unwrap;   // outputs unwrapped per record (angles that wrap)
  int phase_cut = 0;                 // > 0: each episode is two records, cut here
  int estimation_samples = 0;        // the first samples (episode order) estimate
  // Scale every input and output to [-1, 1] over all records before the split
  // (MATLAB's mapminmax): x' = 2 (x - min) / (max - min) - 1; the metrics and
  // predictions.json are then in these units (the dataset stays raw).
  bool minmax = false;
  std::vector<ModelPlan> models;
  std::vector<int> ks = {1, 2, 3, 4, 5, 6, 8, 10, 12, 15, 20};  // k-step curve
  int k_plot = 10;                                              // k of the plotted k-step series
  nlohmann::json notes = nlohmann::json::object();
};

// The records (all) and their split, estimation records first.
struct IdentificationData {
  std::vector<sysid::IoSequence> all, estimation, validation;
};

struct IdentificationSpec {
  std::function<IdentificationPlan(const ExperimentRun& run)> plan;
  // The table rows {experiment, model, quantity, seed, ours} from results.json's
  // "models"; may set `*scaling` (how the seed's numbers were scaled).
  std::function<nlohmann::json(const std::string& name, const nlohmann::json& models,
                               const IdentificationData& data, nlohmann::json* scaling)>
      rows;
};

// The record of an identification experiment: kind, steps, the --list
// summary and RunIdentification as its pipeline.
Experiment IdentificationExperiment(std::string name, std::string source, std::string summary,
                                    std::string seed_result, IdentificationSpec spec);

// Runs the pipeline against `client`'s server and writes DIR/dataset,
// DIR/<model>.json (one model file per model), DIR/predictions.json (the
// measured and predicted series for the pictures) and DIR/results.json.
// Returns the results document ("kind": "sysid"); its "rows" are the table
// rows.
nlohmann::json RunIdentification(Client* client, const Experiment& experiment,
                                 const IdentificationSpec& spec, const ExperimentRun& run,
                                 const std::string& out_dir);

// ------------------------------------------------------------ table rows

// A number for a table ("diverged" when not finite: a free run blew up).
std::string TableNumber(double v, int precision = 3);
// One row {experiment, model, quantity, seed, ours}.
nlohmann::json TableRow(const std::string& experiment, const std::string& model,
                        const std::string& quantity, const std::string& seed,
                        const std::string& ours);
// metrics[key][output] (NaN for null).
double MetricAt(const nlohmann::json& metrics, const char* key, int output = 0);
// "ee pass (0.05), ue FAIL (0.12), ..." of one output of a "correlation" entry.
std::string CorrelationVerdicts(const nlohmann::json& correlation, int output);
// "Unbiased" when every output passes, else "Biased".
std::string Unbiased(const nlohmann::json& correlation);

}  // namespace demogym

#endif  // DEMOGYM_EXPERIMENTS_IDENTIFICATION_H_
