// sysid-flexarm (seed 002's Table 1): four SISO NNARX models of
// FlexArm-v0 (u1 -> theta1, u2 -> theta2, u1 -> a1, u2 -> a2), an MLP against
// an Elman network each, on one 900-sample bang-bang `excite` episode split
// 675 / 225 and scaled to [-1, 1]; test-set one-step MSE, the five
// correlation tests and the training time beside Table 1 (docs/design.md §8).
#include <algorithm>
#include <string>
#include <vector>

#include "experiments/builtin_experiments.h"
#include "experiments/identification.h"

namespace demogym {
namespace {

using nlohmann::json;

// One output of Table 1: its input, the seed's structures and numbers.
struct Table1Column {
  const char* output;
  const char* input;
  const char* name;  // the seed's row name
  int mlp_delay;
  std::vector<int> mlp_hidden;
  const char* mlp_mse;
  int enn_delay;
  const char* enn_mse;
};

const std::vector<Table1Column>& Table1() {
  static const std::vector<Table1Column> columns = {
      {"theta1", "u1", "Hub 1", 8, {2, 2}, "0.0000685", 5, "0.0047"},
      {"theta2", "u2", "Hub 2", 8, {2, 2}, "0.000752", 5, "0.0023"},
      {"a1", "u1", "End point acceleration 1", 6, {8, 8}, "0.0025", 8, "0.018"},
      {"a2", "u2", "End point acceleration 2", 6, {8, 8}, "0.0049", 8, "0.015"}};
  return columns;
}

std::string Structure(const std::vector<int>& hidden, int delay) {
  return "[" + std::to_string(hidden[0]) + " " + std::to_string(hidden[1]) + " 1], delay " +
         std::to_string(delay);
}

// trainlm's default early stopping (MATLAB divides the data it is given 70 /
// 15 / 15 at random): 15 % of the 675 - delay estimation regressors are held
// out at random and LM stops after 6 epochs in a row above their best MSE,
// keeping the best epoch's weights (docs/decisions.md "Sysid-flexarm").
constexpr double kEarlyStopFraction = 0.15;

// 900 samples at 0.01 s, 675 estimate / 225 validate, mapminmax to [-1, 1];
// na = nb = delay, nk = 1; best of 10 initialisations by validation MSE; the
// MLPs stop early on a held-out part of the estimation data.
IdentificationPlan FlexArmPlan(const ExperimentRun& run) {
  IdentificationPlan p;
  p.job.env_id = "FlexArm-v0";
  p.job.teacher_id = "bangbang-excite";
  p.job.episodes = 1;
  p.job.duration_s = 9.0;
  p.job.seed = run.seed;
  p.inputs = {"u1", "u2"};
  p.outputs = {"theta1", "theta2", "a1", "a2"};
  p.estimation_samples = 675;
  p.minmax = true;
  p.ks = {1, 2, 5, 10, 20};
  const int restarts = run.quick ? 2 : 10;
  for (const Table1Column& c : Table1()) {
    const std::string out = c.output;
    ModelPlan mlp = MakeModelPlan("mlp_" + out, "MLP " + out, "nnarx", c.mlp_delay, c.mlp_delay, 0,
                                  c.mlp_hidden, PlanEpochs(run, 300, 30));
    mlp.options.validation_fraction = kEarlyStopFraction;
    ModelPlan enn = MakeModelPlan("elman_" + out, "ENN " + out, "elman", c.enn_delay, c.enn_delay,
                                  0, {2, 2}, PlanEpochs(run, 1000, 100));
    for (ModelPlan* m : {&mlp, &enn}) {
      m->inputs = {c.input};
      m->outputs = {c.output};
      m->restarts = restarts;
      m->options.seed = run.seed;
      p.models.push_back(*m);
    }
  }
  p.notes = {{"sampling_s", 0.01},
             {"split", "samples 0-674 estimate, 675-899 validate (source 002's 675/225)"},
             {"scaling", "every input and output mapped to [-1, 1] over the 900 samples"},
             {"restarts", std::to_string(restarts) + " initialisations per model, the least "
                                                     "validation one-step MSE kept"},
             {"early_stopping",
              "MLP (trainlm): 15 % of the estimation regressors held out at random, "
              "max_fail 6, the best held-out epoch kept"},
             {"elman",
              "context on hidden layer 1 of [2 2 1] (two tansig layers, purelin output), "
              "traingdx with MATLAB's defaults"}};
  return p;
}

// The most lags outside the band in any of the five tests (over the inputs).
int MostOutside(const json& correlation) {
  int most = 0;
  for (const json& t : correlation.at("outputs").at(0).value("tests", json::array())) {
    most = std::max(most, t.at("outside").get<int>());
  }
  return correlation.at("outputs").at(0).contains("error") ? 1000 : most;
}

json FlexArmRows(const std::string& name, const json& models, const IdentificationData& /*data*/,
                 json* scaling) {
  *scaling = {{"definition", "MSE of the data mapped to [-1, 1] (mapminmax over 900 samples)"}};
  json rows = json::array();
  int mlp_below = 0, mlp_unbiased = 0, enn_biased = 0, within_10x = 0;
  for (const Table1Column& c : Table1()) {
    const json* mlp = nullptr;
    const json* enn = nullptr;
    for (const json& m : models) {
      if (m["outputs"][0] != c.output) continue;
      (m["model"] == "elman" ? enn : mlp) = &m;
    }
    const double mse[2] = {MetricAt((*mlp)["validation"]["one_step"], "mse"),
                           MetricAt((*enn)["validation"]["one_step"], "mse")};
    const int outside[2] = {MostOutside((*mlp)["correlation"]), MostOutside((*enn)["correlation"])};
    mlp_below += mse[0] < mse[1];
    mlp_unbiased += outside[0] <= 1;
    enn_biased += outside[1] > 1;
    within_10x += mse[0] <= 10 * std::stod(c.mlp_mse);
    for (int k = 0; k < 2; ++k) {
      const json& m = k == 0 ? *mlp : *enn;
      const std::string label = m["label"];
      const std::string structure = Structure(k == 0 ? c.mlp_hidden : std::vector<int>{2, 2},
                                              k == 0 ? c.mlp_delay : c.enn_delay);
      rows.push_back(
          TableRow(name, label, std::string(c.name) + ": structure", structure,
                   structure + " (" + std::to_string(m["weights"].get<int>()) + " weights)"));
      rows.push_back(TableRow(name, label, std::string(c.name) + ": test MSE ([-1, 1] data)",
                              k == 0 ? c.mlp_mse : c.enn_mse, TableNumber(mse[k])));
      rows.push_back(TableRow(
          name, label, std::string(c.name) + ": correlation test", k == 0 ? "Unbiased" : "Biased",
          std::string(outside[k] <= 1 ? "Unbiased" : "Biased") + " (most lags out of a test: " +
              std::to_string(outside[k]) + "): " + CorrelationVerdicts(m["correlation"], 0)));
      rows.push_back(TableRow(name, label, std::string(c.name) + ": T (s)",
                              k == 0 ? "3" : (c.mlp_delay == 8 ? "2" : "3"),
                              TableNumber(m["train_seconds"].get<double>(), 2)));
    }
  }
  // the targets of docs/design.md §8 (shape, not digits)
  const auto count = [](int n) { return std::to_string(n) + " of 4"; };
  rows.push_back(TableRow(name, "all", "MLP MSE < ENN MSE", "4 of 4", count(mlp_below)));
  rows.push_back(
      TableRow(name, "all", "MLP unbiased (<= 1 lag out per test)", "4 of 4", count(mlp_unbiased)));
  rows.push_back(
      TableRow(name, "all", "ENN biased (> 1 lag out in a test)", ">= 3 of 4", count(enn_biased)));
  rows.push_back(
      TableRow(name, "all", "MLP MSE within 10x of Table 1", "4 of 4", count(within_10x)));
  return rows;
}

}  // namespace

Experiment SysidFlexArm() {
  return IdentificationExperiment(
      "sysid-flexarm", "source 002",
      "FlexArm-v0 bangbang-excite, 900 x 0.01 s (675 / 225) in [-1, 1]: SISO NNARX MLP vs Elman "
      "for u1->theta1, u2->theta2, u1->a1, u2->a2, best of 10 starts (Table 1)",
      "Table 1: MLP MSE below ENN on all four outputs, MLP unbiased, ENN biased",
      {FlexArmPlan, FlexArmRows});
}

}  // namespace demogym
