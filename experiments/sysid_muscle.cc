// sysid-muscle (seed 003): MuscleArmReach-v0 driven by
// muscle-mlprs, 1,000 samples at 0.1 s split 500/500; static (series-
// parallel) and dynamic (recurrent) LNU, QNU and MLP; SSE and R^2 of
// training and testing beside seed 003's Tables 2 and 3.
#include <cmath>

#include "experiments/builtin_experiments.h"
#include "experiments/identification.h"

namespace demogym {
namespace {

using nlohmann::json;

// 1,000 samples of u and theta at 0.1 s, 500 train / 500 test.
IdentificationPlan MusclePlan(const ExperimentRun& run) {
  IdentificationPlan p;
  p.job.env_id = "MuscleArmReach-v0";
  p.job.teacher_id = "muscle-mlprs";
  p.job.episodes = 1;
  p.job.duration_s = 100.0;
  p.job.seed = run.seed;
  p.inputs = {"u"};
  p.outputs = {"theta"};
  p.estimation_samples = 500;
  p.ks = {1, 2, 5, 10, 20};
  // seed 003's orders (n_yr, n_ur), epochs, one hidden layer of 5 (n1 = 5);
  // dynamic = recurrent, trained with the recurrent derivatives neglected
  p.models = {MakeModelPlan("lnu", "LNU", "lnu", 12, 12, 0, {}, PlanEpochs(run, 100, 10)),
              MakeModelPlan("dlnu", "DLNU", "lnu-oe", 12, 12, 0, {}, PlanEpochs(run, 300, 30)),
              MakeModelPlan("qnu", "QNU", "qnu", 6, 6, 0, {}, PlanEpochs(run, 400, 10)),
              MakeModelPlan("dqnu", "DQNU", "qnu-oe", 6, 6, 0, {}, PlanEpochs(run, 400, 30)),
              MakeModelPlan("mlp", "MLP", "nnarx", 5, 10, 0, {5}, PlanEpochs(run, 600, 60)),
              MakeModelPlan("dmlp", "DMLP", "nnoe", 5, 10, 0, {5}, PlanEpochs(run, 500, 40))};
  for (ModelPlan& m : p.models) {
    m.options.seed = run.seed;
    m.options.truncated_jacobian = m.options.type.structure == sysid::Structure::kOe;
  }
  p.notes = {{"sampling_s", 0.1},
             {"split", "samples 0-499 train, 500-999 test (source 003's Ntrain = 500)"},
             {"static", "series-parallel: measured theta lags (source 003's yr in x)"},
             {"dynamic", "recurrent (OE): the model's own theta lags, truncated Jacobian"}};
  return p;
}

// Seed 003 Tables 2 (training) and 3 (testing): R^2, SSE.
struct MuscleSeed {
  const char* label;
  double train_r2, train_sse, test_r2, test_sse;
};
constexpr MuscleSeed kMuscleSeed[] = {
    {"LNU", 0.996, 0.102, 0.994, 0.528}, {"DLNU", 0.294, 33.436, 0.238, 38.209},
    {"QNU", 0.993, 0.164, 0.994, 3.177}, {"DQNU", 0.405, 36.125, 0.347, 38.966},
    {"MLP", 0.958, 0.169, 0.980, 5.837}, {"DMLP", 0.504, 5.653, 0.986, 8.864},
};

json MuscleRows(const std::string& name, const json& models, const IdentificationData& data,
                json* scaling) {
  // seed 003 standardises y as (y - mean) / (3 std) over the training part (numpy std)
  const Eigen::VectorXd y = data.estimation.front().y.row(0).transpose();
  const double sd = std::sqrt((y.array() - y.mean()).square().mean());
  const double seed_scale = 1.0 / (9.0 * sd * sd);
  *scaling = {{"seed_sse_scale", seed_scale}, {"definition", "SSE / (3 std(theta_train))^2"}};
  json rows = json::array();
  for (const json& m : models) {
    const std::string label = m["label"];
    const MuscleSeed* s = nullptr;
    for (const MuscleSeed& c : kMuscleSeed) {
      if (label == c.label) s = &c;
    }
    for (const char* part : {"estimation", "validation"}) {
      const json& one = m[part]["one_step"];
      const bool train = std::string(part) == "estimation";
      const std::string what = train ? "training" : "testing";
      rows.push_back(TableRow(name, label, what + " R2",
                              TableNumber(train ? s->train_r2 : s->test_r2),
                              TableNumber(MetricAt(one, "r2"), 4)));
      rows.push_back(TableRow(name, label, what + " SSE (the source's scaling)",
                              TableNumber(train ? s->train_sse : s->test_sse),
                              TableNumber(MetricAt(one, "sse") * seed_scale) + " (" +
                                  TableNumber(MetricAt(one, "sse")) + " rad2)"));
    }
  }
  return rows;
}

}  // namespace

Experiment SysidMuscle() {
  return IdentificationExperiment(
      "sysid-muscle", "source 003",
      "MuscleArmReach-v0 muscle-mlprs, 1000 x 0.1 s (500 train / 500 test), static and "
      "dynamic LNU, QNU, MLP: SSE and R2 (Tables 2, 3)",
      "Tables 2, 3: training and testing SSE and R2", {MusclePlan, MuscleRows});
}

}  // namespace demogym
