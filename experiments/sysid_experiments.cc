#include "experiments/sysid_experiments.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>

#include "clients/cpp/demonstrations.h"
#include "core/status.h"
#include "learners/dataset.h"
#include "learners/sysid/model.h"
#include "learners/sysid/model_file.h"
#include "learners/sysid/validation.h"

namespace demogym {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using sysid::IoSequence;

constexpr double kPi = 3.14159265358979323846;

// ------------------------------------------------------------------ plans

// One model of an experiment.
struct ModelPlan {
  std::string key;    // model file stem and key in predictions.json
  std::string label;  // table name (the seed's where it has one)
  sysid::SysidOptions options;
};

// What an experiment collects, how it cuts the data and what it fits.
struct Plan {
  DemonstrationJob job;
  std::vector<std::string> inputs;   // action names
  std::vector<std::string> outputs;  // observation names
  std::vector<std::string> unwrap;   // outputs unwrapped per record (angles that wrap)
  int phase_cut = 0;                 // > 0: each episode is two records, cut here
  int estimation_samples = 0;        // the first samples (episode order) estimate
  std::vector<ModelPlan> models;
  std::vector<int> ks = {1, 2, 3, 4, 5, 6, 8, 10, 12, 15, 20};  // k-step curve
  int k_plot = 10;                                              // k of the plotted k-step series
  json notes = json::object();
};

ModelPlan Model(const std::string& key, const std::string& label, const std::string& model, int na,
                int nb, int nc, std::vector<int> hidden, int epochs) {
  ModelPlan m;
  m.key = key;
  m.label = label;
  m.options.type = sysid::ParseModelName(model);
  m.options.orders.na = na;
  m.options.orders.nb = nb;
  m.options.orders.nk = 1;
  m.options.orders.nc = nc;
  m.options.hidden = std::move(hidden);
  m.options.epochs = epochs;
  return m;
}

int Epochs(const SysidExperimentOverrides& o, int full, int quick) {
  if (o.epochs > 0) return o.epochs;
  return o.quick ? quick : full;
}

// Seed 000: the mixed open/closed-loop sequence at 50 Hz, two episodes (the
// first estimates, the second validates), alpha and beta from the torque.
Plan FurutaPlan(const SysidExperimentOverrides& o) {
  Plan p;
  p.job.env_id = "FurutaSwingUp-v0";
  p.job.teacher_id = "furuta-energy-lqr";
  p.job.teacher_options["mode"] = std::string("mixed");
  p.job.options["sensor_noise_deg"] = 0.1;  // encoder-like measurement noise
  p.job.episodes = 2;
  p.job.duration_s = o.quick ? 30.0 : 100.0;
  if (o.quick) p.job.teacher_options["mlprs_s"] = 15.0;
  p.job.seed = o.seed;
  p.inputs = {"torque"};
  p.outputs = {"alpha", "beta"};
  p.unwrap = {"beta"};
  p.phase_cut = static_cast<int>(std::lround((o.quick ? 15.0 : 50.0) / 0.02));  // mlprs_s
  p.estimation_samples = static_cast<int>(std::lround(p.job.duration_s / 0.02));
  const int epochs = Epochs(o, 300, 30);
  for (const bool armax : {true, false}) {
    ModelPlan m = armax ? Model("nnarmax", "NNARMAX", "nnarmax", 4, 4, 1, {4}, epochs)
                        : Model("nnarx", "NNARX", "nnarx", 4, 4, 0, {4}, epochs);
    m.options.weight_decay = 1e-3;
    m.options.skip = 10;
    m.options.seed = o.seed;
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

// Seed 003: 1,000 samples of u and theta at 0.1 s, 500 train / 500 test.
Plan MusclePlan(const SysidExperimentOverrides& o) {
  Plan p;
  p.job.env_id = "MuscleArmReach-v0";
  p.job.teacher_id = "muscle-mlprs";
  p.job.episodes = 1;
  p.job.duration_s = 100.0;
  p.job.seed = o.seed;
  p.inputs = {"u"};
  p.outputs = {"theta"};
  p.estimation_samples = 500;
  p.ks = {1, 2, 5, 10, 20};
  // seed 003's orders (n_yr, n_ur), epochs, one hidden layer of 5 (n1 = 5);
  // dynamic = recurrent, trained with the recurrent derivatives neglected
  p.models = {Model("lnu", "LNU", "lnu", 12, 12, 0, {}, Epochs(o, 100, 10)),
              Model("dlnu", "DLNU", "lnu-oe", 12, 12, 0, {}, Epochs(o, 300, 30)),
              Model("qnu", "QNU", "qnu", 6, 6, 0, {}, Epochs(o, 400, 10)),
              Model("dqnu", "DQNU", "qnu-oe", 6, 6, 0, {}, Epochs(o, 400, 30)),
              Model("mlp", "MLP", "nnarx", 5, 10, 0, {5}, Epochs(o, 600, 60)),
              Model("dmlp", "DMLP", "nnoe", 5, 10, 0, {5}, Epochs(o, 500, 40))};
  for (ModelPlan& m : p.models) {
    m.options.seed = o.seed;
    m.options.truncated_jacobian = m.options.type.structure == sysid::Structure::kOe;
  }
  p.notes = {{"sampling_s", 0.1},
             {"split", "samples 0-499 train, 500-999 test (seed 003's Ntrain = 500)"},
             {"static", "series-parallel: measured theta lags (seed 003's yr in x)"},
             {"dynamic", "recurrent (OE): the model's own theta lags, truncated Jacobian"}};
  return p;
}

// Seed 002: 900 samples, 675 estimate / 225 validate; MLP [2 2 1] delay 8,
// Elman delay 5.
Plan ElmanPlan(const SysidExperimentOverrides& o) {
  Plan p;
  p.job.env_id = "MuscleArmReach-v0";
  p.job.teacher_id = "muscle-mlprs";
  p.job.options["sensor_noise_deg"] = 0.1;  // a rig's encoder noise (seed 002 is rig data)
  p.job.episodes = 1;
  p.job.duration_s = 90.0;
  p.job.seed = o.seed + 100;  // not sysid-muscle's record
  p.inputs = {"u"};
  p.outputs = {"theta"};
  p.estimation_samples = 675;
  p.ks = {1, 2, 5, 10, 20};
  p.models = {Model("mlp", "MLP", "nnarx", 8, 8, 0, {2, 2}, Epochs(o, 300, 30)),
              Model("elman", "ENN", "elman", 5, 5, 0, {3}, Epochs(o, 2000, 200))};
  for (ModelPlan& m : p.models) m.options.seed = o.seed;
  p.notes = {{"sampling_s", 0.1},
             {"split", "samples 0-674 estimate, 675-899 validate (seed 002's 675/225)"},
             {"elman",
              "one recurrent hidden layer of 3 tansig units (46 weights; the seed's "
              "two-layer [2 2 1] ENN has 39), traingdx"}};
  return p;
}

// --------------------------------------------------------------- records

json NumbersToJson(const Eigen::Ref<const Eigen::VectorXd>& v) {
  json out = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (std::isfinite(v(i))) {
      out.push_back(v(i));
    } else {
      out.push_back(nullptr);
    }
  }
  return out;
}

// A series rounded to float precision (predictions.json stays small).
json SeriesToJson(const Eigen::Ref<const Eigen::VectorXd>& v) {
  json out = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (std::isfinite(v(i))) {
      out.push_back(static_cast<float>(v(i)));
    } else {
      out.push_back(nullptr);
    }
  }
  return out;
}

int NameIndex(const std::vector<std::string>& names, const std::string& name) {
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) throw InvalidArgument("the dataset has no column '" + name + "'");
  return static_cast<int>(it - names.begin());
}

// Unwraps row i of y in place (no 2 pi jumps left); returns the corrections.
int Unwrap(Eigen::MatrixXd* y, int i) {
  int corrections = 0;
  double offset = 0.0;
  for (Eigen::Index t = 1; t < y->cols(); ++t) {
    const double raw = (*y)(i, t) + offset;
    const double turns = std::round((raw - (*y)(i, t - 1)) / (2 * kPi));
    if (turns != 0) {
      offset -= 2 * kPi * turns;
      corrections += static_cast<int>(std::abs(turns));
    }
    (*y)(i, t) = raw - 2 * kPi * turns;
  }
  return corrections;
}

// Episode e gives u(t) = actions(t), y(t) = observations(t), t = 0..T-1 (as
// `demogym sysid`), cut at plan.phase_cut into two records (0: one record).
// Angles in plan.unwrap are unwrapped within each record and shifted by
// 2 pi k: the first record of an episode (the excitation, around hanging)
// to a mean in [-2 pi, 0), later ones (the swing-up ending in the catch) to
// a last sample in (-pi, pi].
std::vector<IoSequence> Records(const Dataset& d, const Plan& plan, int* corrections) {
  const std::vector<std::string>& an = d.action_space.names;
  const std::vector<std::string>& on = d.observation_space.names;
  std::vector<IoSequence> out;
  *corrections = 0;
  for (const Trajectory& e : d.episodes) {
    const int n = e.steps();
    IoSequence whole;
    whole.u.resize(static_cast<Eigen::Index>(plan.inputs.size()), n);
    whole.y.resize(static_cast<Eigen::Index>(plan.outputs.size()), n);
    for (size_t j = 0; j < plan.inputs.size(); ++j) {
      whole.u.row(j) = e.actions.col(NameIndex(an, plan.inputs[j])).head(n).transpose();
    }
    for (size_t i = 0; i < plan.outputs.size(); ++i) {
      whole.y.row(i) = e.observations.col(NameIndex(on, plan.outputs[i])).head(n).transpose();
    }
    std::vector<IoSequence> parts;
    if (plan.phase_cut > 0 && plan.phase_cut < n) {
      parts.push_back({whole.u.leftCols(plan.phase_cut), whole.y.leftCols(plan.phase_cut)});
      parts.push_back(
          {whole.u.rightCols(n - plan.phase_cut), whole.y.rightCols(n - plan.phase_cut)});
    } else {
      parts.push_back(whole);
    }
    for (size_t p = 0; p < parts.size(); ++p) {
      IoSequence& s = parts[p];
      for (size_t i = 0; i < plan.outputs.size(); ++i) {
        if (std::find(plan.unwrap.begin(), plan.unwrap.end(), plan.outputs[i]) ==
                plan.unwrap.end() ||
            s.size() == 0)
          continue;
        *corrections += Unwrap(&s.y, static_cast<int>(i));
        const double turns = p == 0 ? std::floor(s.y.row(i).mean() / (2 * kPi)) + 1
                                    : std::round(s.y(i, s.size() - 1) / (2 * kPi));
        s.y.row(i).array() -= 2 * kPi * turns;
      }
      out.push_back(std::move(s));
    }
  }
  return out;
}

// The records cut after `cut` samples in episode order.
void Split(const std::vector<IoSequence>& all, int cut, std::vector<IoSequence>* estimation,
           std::vector<IoSequence>* validation) {
  long seen = 0;
  for (const IoSequence& s : all) {
    const long here = std::clamp<long>(cut - seen, 0, s.size());
    if (here > 0) estimation->push_back({s.u.leftCols(here), s.y.leftCols(here)});
    if (here < s.size()) {
      validation->push_back({s.u.rightCols(s.size() - here), s.y.rightCols(s.size() - here)});
    }
    seen += s.size();
  }
  if (estimation->empty() || validation->empty()) {
    throw InvalidArgument("the identification data are too short for the split");
  }
}

// ------------------------------------------------------------ evaluation

json MetricsJson(const Eigen::Ref<const Eigen::MatrixXd>& measured,
                 const Eigen::Ref<const Eigen::MatrixXd>& predicted) {
  const sysid::FitMetrics m = sysid::ComputeMetrics(measured, predicted);
  const Eigen::VectorXd max_abs = (measured - predicted).cwiseAbs().rowwise().maxCoeff();
  return {{"mse", NumbersToJson(m.mse)},       {"rmse", NumbersToJson(m.mse.cwiseSqrt())},
          {"sse", NumbersToJson(m.sse)},       {"r2", NumbersToJson(m.r2)},
          {"max_abs", NumbersToJson(max_abs)}, {"samples", m.samples}};
}

json CorrelationJson(const Eigen::Ref<const Eigen::MatrixXd>& measured,
                     const Eigen::Ref<const Eigen::MatrixXd>& predicted,
                     const Eigen::Ref<const Eigen::MatrixXd>& inputs,
                     const std::vector<std::string>& outputs) {
  const sysid::CorrelationOptions options;
  json out = json::array();
  for (int i = 0; i < static_cast<int>(outputs.size()); ++i) {
    const Eigen::VectorXd e = (measured.row(i) - predicted.row(i)).transpose();
    json o = {{"output", outputs[i]}};
    try {
      const sysid::CorrelationReport c = sysid::CorrelationTests(e, inputs, options);
      o.update(sysid::CorrelationReportToJson(c));
    } catch (const Error& err) {
      o["pass"] = false;
      o["error"] = err.what();
    }
    out.push_back(o);
  }
  return {{"max_lag", options.max_lag},
          {"max_outside_fraction", options.max_outside_fraction},
          {"outputs", out}};
}

// Predictions of one part, stacked from each record's t0 on, and the full
// series (NaN before t0) for predictions.json.
struct PartPredictions {
  Eigen::MatrixXd measured, one_step, simulation, k_plot, inputs;  // stacked from t0
  std::vector<Eigen::MatrixXd> one_step_series, k_plot_series;     // per record, NaN before t0
};

PartPredictions PredictPart(const sysid::SysidModel& model, const std::vector<IoSequence>& part,
                            int k_plot) {
  const int t0 = model.orders().first_sample();
  std::vector<Eigen::MatrixXd> y, u, one, sim, kp;
  PartPredictions p;
  for (const IoSequence& s : part) {
    y.push_back(s.y);
    u.push_back(s.u);
    one.push_back(sysid::PredictOneStep(model, s));
    sim.push_back(sysid::Simulate(model, s));
    kp.push_back(sysid::PredictKStep(model, s, k_plot));
    for (Eigen::MatrixXd* m : {&one.back(), &kp.back()}) {
      m->leftCols(std::min(t0, s.size())).setConstant(std::numeric_limits<double>::quiet_NaN());
    }
    p.one_step_series.push_back(one.back());
    p.k_plot_series.push_back(kp.back());
  }
  p.measured = sysid::StackFrom(y, t0);
  p.inputs = sysid::StackFrom(u, t0);
  p.one_step = sysid::StackFrom(one, t0);
  p.simulation = sysid::StackFrom(sim, t0);
  p.k_plot = sysid::StackFrom(kp, t0);
  return p;
}

Eigen::MatrixXd StackedKStep(const sysid::SysidModel& model, const std::vector<IoSequence>& part,
                             int k) {
  std::vector<Eigen::MatrixXd> kst;
  for (const IoSequence& s : part) kst.push_back(sysid::PredictKStep(model, s, k));
  return sysid::StackFrom(kst, model.orders().first_sample());
}

// Concatenated series (estimation records, then validation records).
json ConcatSeries(const std::vector<Eigen::MatrixXd>& est, const std::vector<Eigen::MatrixXd>& val,
                  int rows) {
  json out = json::array();
  for (int i = 0; i < rows; ++i) {
    Eigen::Index n = 0;
    for (const auto* part : {&est, &val}) {
      for (const Eigen::MatrixXd& m : *part) n += m.cols();
    }
    Eigen::VectorXd row(n);
    Eigen::Index at = 0;
    for (const auto* part : {&est, &val}) {
      for (const Eigen::MatrixXd& m : *part) {
        row.segment(at, m.cols()) = m.row(i).transpose();
        at += m.cols();
      }
    }
    out.push_back(SeriesToJson(row));
  }
  return out;
}

struct Evaluated {
  json report;       // results.json's model entry
  json predictions;  // predictions.json's model entry
};

Evaluated FitAndEvaluate(const ModelPlan& plan, const Plan& experiment,
                         const std::vector<IoSequence>& est, const std::vector<IoSequence>& val,
                         const std::string& out_dir, bool progress) {
  sysid::SysidOptions options = plan.options;
  if (progress) {
    const std::string label = plan.label;
    options.on_epoch = [label](const std::string& stage, int epoch, double mse) {
      if (epoch % 50 == 0) {
        std::fprintf(stderr, "%s %s: epoch %d mse %.6g\n", label.c_str(), stage.c_str(), epoch,
                     mse);
      }
    };
  }
  sysid::FitReport fit;
  sysid::SysidModel model = sysid::FitModel(est, options, &fit);
  model.input_names = experiment.inputs;
  model.output_names = experiment.outputs;
  json stages = json::array();
  for (size_t s = 0; s < fit.stages.size(); ++s) {
    stages.push_back({{"stage", fit.stages[s]},
                      {"epochs", fit.epochs[s]},
                      {"stop_reason", fit.stop_reasons[s]},
                      {"mse_final_scaled", fit.mse_final[s]}});
  }
  const json training = {{"epochs", options.epochs},
                         {"weight_decay", options.weight_decay},
                         {"skip", options.skip},
                         {"seed", options.seed},
                         {"truncated_jacobian", options.truncated_jacobian},
                         {"estimation_samples", fit.num_samples},
                         {"stages", stages},
                         {"seconds", fit.seconds}};
  const std::string file = plan.key + ".json";
  sysid::SaveModel((fs::path(out_dir) / file).string(), model, training);

  const auto start = std::chrono::steady_clock::now();
  const PartPredictions pe = PredictPart(model, est, experiment.k_plot);
  const PartPredictions pv = PredictPart(model, val, experiment.k_plot);
  json k_curve = {{"k", experiment.ks}, {"mse", json::array()}, {"rmse", json::array()}};
  for (int k : experiment.ks) {
    const sysid::FitMetrics m = sysid::ComputeMetrics(pv.measured, StackedKStep(model, val, k));
    k_curve["mse"].push_back(NumbersToJson(m.mse));
    k_curve["rmse"].push_back(NumbersToJson(m.mse.cwiseSqrt()));
  }
  json per_record = json::array();  // one-step, each validation record on its own
  for (size_t r = 0; r < val.size(); ++r) {
    const int t0 = std::min(model.orders().first_sample(), val[r].size());
    per_record.push_back(MetricsJson(val[r].y.rightCols(val[r].size() - t0),
                                     pv.one_step_series[r].rightCols(val[r].size() - t0)));
  }
  const double eval_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const sysid::ModelOrders& o = model.orders();
  Evaluated r;
  r.report = {
      {"key", plan.key},
      {"label", plan.label},
      {"model", sysid::ModelName(model.type())},
      {"unit", sysid::UnitKindName(model.type().unit)},
      {"structure", sysid::StructureName(model.type().structure)},
      {"orders", {{"na", o.na}, {"nb", o.nb}, {"nk", o.nk}, {"nc", o.nc}}},
      {"t0", o.first_sample()},
      {"hidden", model.hidden()},
      {"weights", model.num_weights()},
      {"file", file},
      {"training", training},
      {"train_seconds", fit.seconds},
      {"eval_seconds", eval_seconds},
      {"estimation",
       {{"one_step", MetricsJson(pe.measured, pe.one_step)},
        {"simulation", MetricsJson(pe.measured, pe.simulation)}}},
      {"validation",
       {{"one_step", MetricsJson(pv.measured, pv.one_step)},
        {"k_step", MetricsJson(pv.measured, pv.k_plot)},
        {"one_step_records", per_record},
        {"simulation", MetricsJson(pv.measured, pv.simulation)}}},
      {"k_plot", experiment.k_plot},
      {"k_curve", k_curve},
      {"correlation", CorrelationJson(pv.measured, pv.one_step, pv.inputs, experiment.outputs)}};
  const int rows = static_cast<int>(experiment.outputs.size());
  r.predictions = {{"one_step", ConcatSeries(pe.one_step_series, pv.one_step_series, rows)},
                   {"k_step", ConcatSeries(pe.k_plot_series, pv.k_plot_series, rows)},
                   {"k", experiment.k_plot}};
  return r;
}

// ------------------------------------------------------------- table rows

// Non-finite metrics come from a free run that diverged (inf or NaN outputs).
std::string Num(double v, int precision = 3) {
  if (!std::isfinite(v)) return "diverged";
  std::ostringstream out;
  out << std::setprecision(precision) << v;
  return out.str();
}

json Row(const std::string& experiment, const std::string& model, const std::string& quantity,
         const std::string& seed, const std::string& ours) {
  return {{"experiment", experiment},
          {"model", model},
          {"quantity", quantity},
          {"seed", seed},
          {"ours", ours}};
}

double At(const json& metrics, const char* key, int output = 0) {
  const json& v = metrics.at(key).at(output);
  return v.is_number() ? v.get<double>() : std::numeric_limits<double>::quiet_NaN();
}

// "ee pass, ue FAIL (max |r| 0.12), ..." for one output.
std::string Verdicts(const json& correlation, int output) {
  const json& o = correlation.at("outputs").at(output);
  if (o.contains("error")) return "not computed";
  std::string out;
  for (const auto& [name, pass] : o.at("verdicts").items()) {
    double max_abs = 0;
    for (const json& t : o.at("tests")) {
      if (t.at("name") == name) max_abs = std::max(max_abs, t.at("max_abs").get<double>());
    }
    out += (out.empty() ? "" : ", ") + name + (pass.get<bool>() ? " pass" : " FAIL") + " (" +
           Num(max_abs, 2) + ")";
  }
  return out;
}

std::string Unbiased(const json& correlation) {
  bool pass = true;
  for (const json& o : correlation.at("outputs")) pass = pass && o.value("pass", false);
  return pass ? "Unbiased" : "Biased";
}

json FurutaRows(const std::string& name, const json& models) {
  json rows = json::array();
  for (const json& m : models) {
    const std::string label = m["label"];
    const bool armax = m["key"] == "nnarmax";
    const json& v1 = m["validation"]["one_step"];
    const json& vk = m["validation"]["k_step"];
    const std::string k = std::to_string(m["k_plot"].get<int>());
    rows.push_back(Row(name, label, "alpha 1-step max |error|, validation [rad]",
                       armax ? "< 0.02 (Fig. 11)" : "–", Num(At(v1, "max_abs", 0))));
    rows.push_back(
        Row(name, label, "alpha 1-step RMSE, validation [rad]", "–", Num(At(v1, "rmse", 0))));
    rows.push_back(Row(name, label, "beta 1-step max |error|, validation [rad]",
                       armax ? "'similar' (Fig. 13)" : "–", Num(At(v1, "max_abs", 1))));
    rows.push_back(
        Row(name, label, "beta 1-step RMSE, validation [rad]", "–", Num(At(v1, "rmse", 1))));
    const json& records = m["validation"]["one_step_records"];
    if (records.size() == 2) {
      rows.push_back(
          Row(name, label, "alpha, beta 1-step max |error|, validation MLPrS record [rad]",
              armax ? "< 0.02" : "–",
              Num(At(records[0], "max_abs", 0)) + ", " + Num(At(records[0], "max_abs", 1))));
      rows.push_back(
          Row(name, label, "alpha, beta 1-step max |error|, validation closed-loop record [rad]",
              armax ? "< 0.02" : "–",
              Num(At(records[1], "max_abs", 0)) + ", " + Num(At(records[1], "max_abs", 1))));
    }
    rows.push_back(Row(name, label, "alpha, beta " + k + "-step RMSE, validation [rad]",
                       armax ? "'accurate' (Figs. 15-16)" : "–",
                       Num(At(vk, "rmse", 0)) + ", " + Num(At(vk, "rmse", 1))));
    rows.push_back(Row(name, label, "correlation tests alpha (max |r|)",
                       armax ? "satisfactory: r_ue < 0.1 (Fig. 12)" : "–",
                       Verdicts(m["correlation"], 0)));
    rows.push_back(Row(name, label, "correlation tests beta (max |r|)",
                       armax ? "satisfactory (Fig. 14)" : "–", Verdicts(m["correlation"], 1)));
    rows.push_back(Row(name, label, "train s", "–", Num(m["train_seconds"].get<double>(), 3)));
  }
  return rows;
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

json MuscleRows(const std::string& name, const json& models, double seed_scale) {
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
      rows.push_back(Row(name, label, what + " R2", Num(train ? s->train_r2 : s->test_r2),
                         Num(At(one, "r2"), 4)));
      rows.push_back(Row(name, label, what + " SSE (seed's scaling)",
                         Num(train ? s->train_sse : s->test_sse),
                         Num(At(one, "sse") * seed_scale) + " (" + Num(At(one, "sse")) + " rad2)"));
    }
  }
  return rows;
}

json ElmanRows(const std::string& name, const json& models, double seed_scale) {
  json rows = json::array();
  for (const json& m : models) {
    const std::string label = m["label"];
    const bool mlp = label == "MLP";
    const json& v1 = m["validation"]["one_step"];
    rows.push_back(Row(name, label, "structure", mlp ? "[2 2 1], delay 8" : "[2 2 1], delay 5",
                       mlp ? "[2 2 1], delay 8" : "Elman 3 hidden, delay 5"));
    rows.push_back(Row(name, label, "validation MSE (data scaled to [-1, 1])",
                       mlp ? "0.0000685 / 0.000752 (hub 1 / 2)" : "0.0047 / 0.0023 (hub 1 / 2)",
                       Num(At(v1, "mse") * seed_scale) + " (" + Num(At(v1, "mse")) + " rad2)"));
    rows.push_back(Row(name, label, "validation R2", "–", Num(At(v1, "r2"), 4)));
    rows.push_back(Row(name, label, "correlation test", mlp ? "Unbiased" : "Biased",
                       Unbiased(m["correlation"]) + ": " + Verdicts(m["correlation"], 0)));
    rows.push_back(
        Row(name, label, "T (s)", mlp ? "3" : "2", Num(m["train_seconds"].get<double>(), 3)));
  }
  return rows;
}

}  // namespace

const std::vector<SysidExperimentSpec>& SysidExperiments() {
  static const std::vector<SysidExperimentSpec>* const specs = new std::vector<SysidExperimentSpec>{
      {"sysid-furuta-nnarmax", "seed 000",
       "FurutaSwingUp-v0 furuta-energy-lqr mode=mixed, 2 x 100 s at 50 Hz (1 estimates, 1 "
       "validates), NNARMAX vs NNARX (na = nb = 4, nc = 1, 4 tansig, LM, D = 1e-3, skip 10): "
       "alpha 1-step error < 0.02 rad"},
      {"sysid-muscle", "seed 003",
       "MuscleArmReach-v0 muscle-mlprs, 1000 x 0.1 s (500 train / 500 test), static and "
       "dynamic LNU, QNU, MLP: SSE and R2 (Tables 2, 3)"},
      {"sysid-mlp-vs-elman", "seed 002",
       "MuscleArmReach-v0 muscle-mlprs, 900 x 0.1 s (675 / 225), NNARX MLP [2 2 1] delay 8 vs "
       "Elman: MSE, correlation tests (Table 1: MLP unbiased, ENN biased)"},
  };
  return *specs;
}

const SysidExperimentSpec* FindSysidExperiment(const std::string& name) {
  for (const SysidExperimentSpec& s : SysidExperiments()) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

json RunSysidExperiment(Client* client, const SysidExperimentSpec& spec,
                        const SysidExperimentOverrides& overrides, const std::string& out_dir) {
  const auto start = std::chrono::steady_clock::now();
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw InvalidArgument("cannot create " + out_dir + ": " + ec.message());
  Plan plan;
  if (spec.name == "sysid-furuta-nnarmax") {
    plan = FurutaPlan(overrides);
  } else if (spec.name == "sysid-muscle") {
    plan = MusclePlan(overrides);
  } else if (spec.name == "sysid-mlp-vs-elman") {
    plan = ElmanPlan(overrides);
  } else {
    throw NotFound("unknown identification experiment '" + spec.name + "'");
  }
  plan.job.progress = overrides.progress;

  // 1. data
  Demonstrations demos = CollectDemonstrations(client, plan.job);
  Dataset dataset;
  dataset.dataset_id = "demogym/" + spec.name + "-v0";
  dataset.env_id = plan.job.env_id;
  dataset.observation_space = demos.spec.observation_space;
  dataset.action_space = demos.spec.action_space;
  json teacher_options = json::object();
  for (const auto& [k, v] : plan.job.teacher_options) {
    if (const double* d = std::get_if<double>(&v)) teacher_options[k] = *d;
    if (const std::string* s = std::get_if<std::string>(&v)) teacher_options[k] = *s;
  }
  json env_options = json::object();
  for (const auto& [k, v] : plan.job.options) {
    if (const double* d = std::get_if<double>(&v)) env_options[k] = *d;
  }
  dataset.provenance = {{"env_id", plan.job.env_id},
                        {"experiment", spec.name},
                        {"teacher", plan.job.teacher_id},
                        {"teacher_options", teacher_options},
                        {"env_options", env_options},
                        {"episodes", plan.job.episodes},
                        {"seed", plan.job.seed},
                        {"init", plan.job.init},
                        {"duration_s", plan.job.duration_s},
                        {"dt", demos.spec.dt},
                        {"observation_names", demos.spec.observation_space.names},
                        {"action_names", demos.spec.action_space.names},
                        {"state_names", demos.spec.state_names}};
  dataset.episodes = std::move(demos.episodes);
  WriteDataset((fs::path(out_dir) / "dataset").string(), dataset);
  int turns = 0;
  const std::vector<IoSequence> all = Records(dataset, plan, &turns);
  std::vector<IoSequence> est, val;
  Split(all, plan.estimation_samples, &est, &val);
  int est_n = 0, val_n = 0;
  for (const IoSequence& s : est) est_n += s.size();
  for (const IoSequence& s : val) val_n += s.size();
  if (overrides.progress) {
    std::fprintf(stderr, "%s: %d estimation + %d validation samples\n", spec.name.c_str(), est_n,
                 val_n);
  }

  // 2. models
  json models = json::array();
  json series = json::object();
  for (const ModelPlan& m : plan.models) {
    Evaluated e = FitAndEvaluate(m, plan, est, val, out_dir, overrides.progress);
    if (overrides.progress) {
      std::fprintf(stderr, "%s: %.2f s training\n", m.label.c_str(),
                   e.report["train_seconds"].get<double>());
    }
    models.push_back(std::move(e.report));
    series[m.key] = std::move(e.predictions);
  }

  // 3. predictions.json: measured and predicted, estimation records first
  std::vector<Eigen::MatrixXd> ey, vy, eu, vu;
  json record_starts = json::array();
  int at = 0;
  for (const IoSequence& s : est) {
    ey.push_back(s.y);
    eu.push_back(s.u);
    record_starts.push_back(at);
    at += s.size();
  }
  for (const IoSequence& s : val) {
    vy.push_back(s.y);
    vu.push_back(s.u);
    record_starts.push_back(at);
    at += s.size();
  }
  const json predictions = {
      {"dt", demos.spec.dt},
      {"inputs", plan.inputs},
      {"outputs", plan.outputs},
      {"split", est_n},
      {"record_starts", record_starts},
      {"measured", ConcatSeries(ey, vy, static_cast<int>(plan.outputs.size()))},
      {"input_series", ConcatSeries(eu, vu, static_cast<int>(plan.inputs.size()))},
      {"models", series}};
  std::ofstream((fs::path(out_dir) / "predictions.json")) << predictions.dump() << "\n";

  // 4. rows beside the seed's numbers
  json rows;
  json scaling = json::object();
  if (spec.name == "sysid-furuta-nnarmax") {
    rows = FurutaRows(spec.name, models);
  } else if (spec.name == "sysid-muscle") {
    // seed 003 standardises y as (y - mean) / (3 std) over the training part (numpy std)
    const Eigen::VectorXd y = est.front().y.row(0).transpose();
    const double sd = std::sqrt((y.array() - y.mean()).square().mean());
    const double scale = 1.0 / (9.0 * sd * sd);
    scaling = {{"seed_sse_scale", scale}, {"definition", "SSE / (3 std(theta_train))^2"}};
    rows = MuscleRows(spec.name, models, scale);
  } else {
    // seed 002 scales the data to [-1, 1]: (y - mid) * 2 / (max - min) over all samples
    double lo = INFINITY, hi = -INFINITY;
    for (const IoSequence& s : all) {
      lo = std::min(lo, s.y.row(0).minCoeff());
      hi = std::max(hi, s.y.row(0).maxCoeff());
    }
    const double scale = 4.0 / ((hi - lo) * (hi - lo));
    scaling = {{"seed_mse_scale", scale}, {"definition", "MSE * (2 / (max - min))^2"}};
    rows = ElmanRows(spec.name, models, scale);
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  json results = {{"kind", "sysid"},
                  {"experiment", spec.name},
                  {"source", spec.source},
                  {"summary", spec.summary},
                  {"env_id", plan.job.env_id},
                  {"quick", overrides.quick},
                  {"data",
                   {{"teacher", plan.job.teacher_id},
                    {"teacher_options", teacher_options},
                    {"env_options", env_options},
                    {"episodes", plan.job.episodes},
                    {"duration_s", plan.job.duration_s},
                    {"dt", demos.spec.dt},
                    {"seed", plan.job.seed},
                    {"inputs", plan.inputs},
                    {"outputs", plan.outputs},
                    {"samples", est_n + val_n},
                    {"estimation_samples", est_n},
                    {"validation_samples", val_n},
                    {"unwrap_corrections", turns},
                    {"notes", plan.notes}}},
                  {"scaling", scaling},
                  {"models", models},
                  {"rows", rows},
                  {"seconds", seconds},
                  {"files", {{"dataset", "dataset"}, {"predictions", "predictions.json"}}}};
  std::ofstream(fs::path(out_dir) / "results.json") << results.dump(1) << "\n";
  return results;
}

}  // namespace demogym
