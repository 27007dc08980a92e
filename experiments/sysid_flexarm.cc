// sysid-mlp-vs-elman (issue 8, seed 002): an NNARX MLP [2 2 1] with delay 8
// against an Elman network, 900 muscle samples split 675/225; MSE and the
// correlation verdicts beside seed 002's Table 1.
#include <algorithm>
#include <cmath>

#include "experiments/catalog.h"
#include "experiments/identification.h"

namespace demogym {
namespace {

using nlohmann::json;

// 900 samples, 675 estimate / 225 validate; MLP [2 2 1] delay 8, Elman delay 5.
IdentificationPlan ElmanPlan(const ExperimentRun& run) {
  IdentificationPlan p;
  p.job.env_id = "MuscleArmReach-v0";
  p.job.teacher_id = "muscle-mlprs";
  p.job.options["sensor_noise_deg"] = 0.1;  // a rig's encoder noise (seed 002 is rig data)
  p.job.episodes = 1;
  p.job.duration_s = 90.0;
  p.job.seed = run.seed + 100;  // not sysid-muscle's record
  p.inputs = {"u"};
  p.outputs = {"theta"};
  p.estimation_samples = 675;
  p.ks = {1, 2, 5, 10, 20};
  p.models = {MakeModelPlan("mlp", "MLP", "nnarx", 8, 8, 0, {2, 2}, PlanEpochs(run, 300, 30)),
              MakeModelPlan("elman", "ENN", "elman", 5, 5, 0, {3}, PlanEpochs(run, 2000, 200))};
  for (ModelPlan& m : p.models) m.options.seed = run.seed;
  p.notes = {{"sampling_s", 0.1},
             {"split", "samples 0-674 estimate, 675-899 validate (seed 002's 675/225)"},
             {"elman",
              "one recurrent hidden layer of 3 tansig units (46 weights; the seed's "
              "two-layer [2 2 1] ENN has 39), traingdx"}};
  return p;
}

json ElmanRows(const std::string& name, const json& models, const IdentificationData& data,
               json* scaling) {
  // seed 002 scales the data to [-1, 1]: (y - mid) * 2 / (max - min) over all samples
  double lo = INFINITY, hi = -INFINITY;
  for (const sysid::IoSequence& s : data.all) {
    lo = std::min(lo, s.y.row(0).minCoeff());
    hi = std::max(hi, s.y.row(0).maxCoeff());
  }
  const double seed_scale = 4.0 / ((hi - lo) * (hi - lo));
  *scaling = {{"seed_mse_scale", seed_scale}, {"definition", "MSE * (2 / (max - min))^2"}};
  json rows = json::array();
  for (const json& m : models) {
    const std::string label = m["label"];
    const bool mlp = label == "MLP";
    const json& v1 = m["validation"]["one_step"];
    rows.push_back(TableRow(name, label, "structure", mlp ? "[2 2 1], delay 8" : "[2 2 1], delay 5",
                            mlp ? "[2 2 1], delay 8" : "Elman 3 hidden, delay 5"));
    rows.push_back(
        TableRow(name, label, "validation MSE (data scaled to [-1, 1])",
                 mlp ? "0.0000685 / 0.000752 (hub 1 / 2)" : "0.0047 / 0.0023 (hub 1 / 2)",
                 TableNumber(MetricAt(v1, "mse") * seed_scale) + " (" +
                     TableNumber(MetricAt(v1, "mse")) + " rad2)"));
    rows.push_back(TableRow(name, label, "validation R2", "–", TableNumber(MetricAt(v1, "r2"), 4)));
    rows.push_back(
        TableRow(name, label, "correlation test", mlp ? "Unbiased" : "Biased",
                 Unbiased(m["correlation"]) + ": " + CorrelationVerdicts(m["correlation"], 0)));
    rows.push_back(TableRow(name, label, "T (s)", mlp ? "3" : "2",
                            TableNumber(m["train_seconds"].get<double>(), 3)));
  }
  return rows;
}

}  // namespace

Experiment SysidMlpVsElman() {
  return IdentificationExperiment(
      "sysid-mlp-vs-elman", "seed 002",
      "MuscleArmReach-v0 muscle-mlprs, 900 x 0.1 s (675 / 225), NNARX MLP [2 2 1] delay 8 vs "
      "Elman: MSE, correlation tests (Table 1: MLP unbiased, ENN biased)",
      "Table 1: MLP unbiased, ENN biased", {ElmanPlan, ElmanRows});
}

}  // namespace demogym
