// sysid-furuta-nnarmax (seed 000): FurutaSwingUp-v0 driven by
// furuta-energy-lqr in mode = mixed (MLPrS excitation, swing-up + catch,
// sinusoidal tracking) at 50 Hz; two MISO NNARMAX networks for alpha and
// beta (na = nb = 4, nc = 1, 4 tansig units, LM, weight decay 1e-3, skip 10)
// beside an NNARX of the same size; 1-step and k-step errors and the
// correlation tests.
#include <cmath>

#include "experiments/builtin_experiments.h"
#include "experiments/identification.h"

namespace demogym {
namespace {

using nlohmann::json;

// The mixed open/closed-loop sequence at 50 Hz, two episodes (the first
// estimates, the second validates), alpha and beta from the torque.
IdentificationPlan FurutaPlan(const ExperimentRun& run) {
  IdentificationPlan p;
  p.job.env_id = "FurutaSwingUp-v0";
  p.job.teacher_id = "furuta-energy-lqr";
  p.job.teacher_options["mode"] = std::string("mixed");
  p.job.options["sensor_noise_deg"] = 0.1;  // encoder-like measurement noise
  p.job.episodes = 2;
  p.job.duration_s = run.quick ? 30.0 : 100.0;
  if (run.quick) p.job.teacher_options["mlprs_s"] = 15.0;
  p.job.seed = run.seed;
  p.inputs = {"torque"};
  p.outputs = {"alpha", "beta"};
  p.unwrap = {"beta"};
  p.phase_cut = static_cast<int>(std::lround((run.quick ? 15.0 : 50.0) / 0.02));  // mlprs_s
  p.estimation_samples = static_cast<int>(std::lround(p.job.duration_s / 0.02));
  const int epochs = PlanEpochs(run, 300, 30);
  for (const bool armax : {true, false}) {
    ModelPlan m = armax ? MakeModelPlan("nnarmax", "NNARMAX", "nnarmax", 4, 4, 1, {4}, epochs)
                        : MakeModelPlan("nnarx", "NNARX", "nnarx", 4, 4, 0, {4}, epochs);
    m.options.weight_decay = 1e-3;
    m.options.skip = 10;
    m.options.seed = run.seed;
    p.models.push_back(m);
  }
  p.notes = {{"sampling_hz", 50},
             {"records",
              "each episode is two records: the MLPrS excitation (0-50 s) and the closed "
              "loop (swing-up, catch, tracking)"},
             {"beta",
              "unwrapped within each record; the excitation record shifted by 2 pi k to a "
              "mean in [-2 pi, 0) (hanging at -pi), the closed-loop record to a last sample "
              "in (-pi, pi] (the catch and the tracking at beta ~ 0)"},
             {"split", "episode 1 estimates, episode 2 (another MLPrS draw) validates"}};
  return p;
}

// Seed 000 figs. 11-16 beside ours, per model.
json FurutaRows(const std::string& name, const json& models, const IdentificationData&, json*) {
  json rows = json::array();
  for (const json& m : models) {
    const std::string label = m["label"];
    const bool armax = m["key"] == "nnarmax";
    const json& v1 = m["validation"]["one_step"];
    const json& vk = m["validation"]["k_step"];
    const std::string k = std::to_string(m["k_plot"].get<int>());
    rows.push_back(TableRow(name, label, "alpha 1-step max |error|, validation [rad]",
                            armax ? "< 0.02 (Fig. 11)" : "–",
                            TableNumber(MetricAt(v1, "max_abs", 0))));
    rows.push_back(TableRow(name, label, "alpha 1-step RMSE, validation [rad]", "–",
                            TableNumber(MetricAt(v1, "rmse", 0))));
    rows.push_back(TableRow(name, label, "beta 1-step max |error|, validation [rad]",
                            armax ? "'similar' (Fig. 13)" : "–",
                            TableNumber(MetricAt(v1, "max_abs", 1))));
    rows.push_back(TableRow(name, label, "beta 1-step RMSE, validation [rad]", "–",
                            TableNumber(MetricAt(v1, "rmse", 1))));
    const json& records = m["validation"]["one_step_records"];
    if (records.size() == 2) {
      for (int r = 0; r < 2; ++r) {
        rows.push_back(TableRow(name, label,
                                std::string("alpha, beta 1-step max |error|, validation ") +
                                    (r == 0 ? "MLPrS" : "closed-loop") + " record [rad]",
                                armax ? "< 0.02" : "–",
                                TableNumber(MetricAt(records[r], "max_abs", 0)) + ", " +
                                    TableNumber(MetricAt(records[r], "max_abs", 1))));
      }
    }
    rows.push_back(TableRow(
        name, label, "alpha, beta " + k + "-step RMSE, validation [rad]",
        armax ? "'accurate' (Figs. 15-16)" : "–",
        TableNumber(MetricAt(vk, "rmse", 0)) + ", " + TableNumber(MetricAt(vk, "rmse", 1))));
    rows.push_back(TableRow(name, label, "correlation tests alpha (max |r|)",
                            armax ? "satisfactory: r_ue < 0.1 (Fig. 12)" : "–",
                            CorrelationVerdicts(m["correlation"], 0)));
    rows.push_back(TableRow(name, label, "correlation tests beta (max |r|)",
                            armax ? "satisfactory (Fig. 14)" : "–",
                            CorrelationVerdicts(m["correlation"], 1)));
    rows.push_back(
        TableRow(name, label, "train s", "–", TableNumber(m["train_seconds"].get<double>(), 3)));
  }
  return rows;
}

}  // namespace

Experiment SysidFurutaNnarmax() {
  return IdentificationExperiment(
      "sysid-furuta-nnarmax", "source 000",
      "FurutaSwingUp-v0 furuta-energy-lqr mode=mixed, 2 x 100 s at 50 Hz (1 estimates, 1 "
      "validates), NNARMAX vs NNARX (na = nb = 4, nc = 1, 4 tansig, LM, D = 1e-3, skip 10): "
      "alpha 1-step error < 0.02 rad",
      "alpha 1-step error < 0.02 rad (Fig. 11)", {FurutaPlan, FurutaRows});
}

}  // namespace demogym
