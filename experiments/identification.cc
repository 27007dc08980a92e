#include "experiments/identification.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <optional>
#include <sstream>
#include <utility>

#include "core/status.h"
#include "experiments/results_file.h"
#include "learners/dataset.h"
#include "learners/sysid/model_file.h"
#include "learners/sysid/records.h"
#include "learners/sysid/validation.h"

namespace demogym {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using sysid::IoSequence;

constexpr double kPi = 3.14159265358979323846;

// --------------------------------------------------------------- records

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
std::vector<IoSequence> Records(const Dataset& d, const IdentificationPlan& plan,
                                int* corrections) {
  std::vector<sysid::RecordColumn> inputs, outputs;
  for (const std::string& name : plan.inputs) {
    inputs.push_back({true, NameIndex(d.action_space.names, name)});
  }
  for (const std::string& name : plan.outputs) {
    outputs.push_back({false, NameIndex(d.observation_space.names, name)});
  }
  std::vector<IoSequence> out;
  *corrections = 0;
  for (IoSequence& whole : sysid::EpisodeRecords(d, inputs, outputs)) {
    const int n = whole.size();
    std::vector<IoSequence> parts;
    if (plan.phase_cut > 0 && plan.phase_cut < n) {
      parts.push_back({whole.u.leftCols(plan.phase_cut), whole.y.leftCols(plan.phase_cut)});
      parts.push_back(
          {whole.u.rightCols(n - plan.phase_cut), whole.y.rightCols(n - plan.phase_cut)});
    } else {
      parts.push_back(std::move(whole));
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
  sysid::SplitRecords(all, cut, estimation, validation);
  if (estimation->empty() || validation->empty()) {
    throw InvalidArgument("the identification data are too short for the split");
  }
}

// Scales every input and output row of `records` to [-1, 1] over all of
// them (mapminmax; a constant row is left as it is); returns the ranges.
json ScaleToUnitRange(std::vector<IoSequence>* records, const IdentificationPlan& plan) {
  json ranges = json::object();
  const auto scale = [&](Eigen::MatrixXd IoSequence::*part, const std::vector<std::string>& names) {
    for (size_t i = 0; i < names.size(); ++i) {
      double lo = INFINITY, hi = -INFINITY;
      for (const IoSequence& s : *records) {
        lo = std::min(lo, (s.*part).row(i).minCoeff());
        hi = std::max(hi, (s.*part).row(i).maxCoeff());
      }
      ranges[names[i]] = {lo, hi};
      if (!(hi > lo)) continue;
      for (IoSequence& s : *records) {
        (s.*part).row(i) = ((s.*part).row(i).array() - lo) * (2.0 / (hi - lo)) - 1.0;
      }
    }
  };
  scale(&IoSequence::u, plan.inputs);
  scale(&IoSequence::y, plan.outputs);
  return ranges;
}

// The indices in `all` of the names in `pick` (every index when empty).
std::vector<int> PickRows(const std::vector<std::string>& all,
                          const std::vector<std::string>& pick) {
  std::vector<int> rows;
  for (size_t i = 0; i < (pick.empty() ? all : pick).size(); ++i) {
    rows.push_back(pick.empty() ? static_cast<int>(i) : NameIndex(all, pick[i]));
  }
  return rows;
}

// The records with only the given input and output rows.
std::vector<IoSequence> SelectRows(const std::vector<IoSequence>& part, const std::vector<int>& u,
                                   const std::vector<int>& y) {
  std::vector<IoSequence> out;
  for (const IoSequence& s : part) {
    IoSequence r;
    r.u.resize(static_cast<Eigen::Index>(u.size()), s.size());
    r.y.resize(static_cast<Eigen::Index>(y.size()), s.size());
    for (size_t j = 0; j < u.size(); ++j) r.u.row(j) = s.u.row(u[j]);
    for (size_t i = 0; i < y.size(); ++i) r.y.row(i) = s.y.row(y[i]);
    out.push_back(std::move(r));
  }
  return out;
}

// ------------------------------------------------------------ evaluation

json MetricsJson(const Eigen::Ref<const Eigen::MatrixXd>& measured,
                 const Eigen::Ref<const Eigen::MatrixXd>& predicted) {
  const sysid::FitMetrics m = sysid::ComputeMetrics(measured, predicted);
  const Eigen::VectorXd max_abs = (measured - predicted).cwiseAbs().rowwise().maxCoeff();
  return {{"mse", FiniteOrNull(m.mse)},       {"rmse", FiniteOrNull(m.mse.cwiseSqrt())},
          {"sse", FiniteOrNull(m.sse)},       {"r2", FiniteOrNull(m.r2)},
          {"max_abs", FiniteOrNull(max_abs)}, {"samples", m.samples}};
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

// Sum over outputs of the one-step MSE on `part`.
double OneStepMse(const sysid::SysidModel& model, const std::vector<IoSequence>& part) {
  std::vector<Eigen::MatrixXd> y, one;
  for (const IoSequence& s : part) {
    y.push_back(s.y);
    one.push_back(sysid::PredictOneStep(model, s));
  }
  const int t0 = model.orders().first_sample();
  const double mse =
      sysid::ComputeMetrics(sysid::StackFrom(y, t0), sysid::StackFrom(one, t0)).mse.sum();
  return std::isfinite(mse) ? mse : std::numeric_limits<double>::infinity();
}

Evaluated FitAndEvaluate(const ModelPlan& plan, const IdentificationPlan& experiment,
                         const std::vector<IoSequence>& all_est,
                         const std::vector<IoSequence>& all_val, const std::string& out_dir,
                         bool progress) {
  // this model's inputs and outputs
  const std::vector<int> u_rows = PickRows(experiment.inputs, plan.inputs);
  const std::vector<int> y_rows = PickRows(experiment.outputs, plan.outputs);
  std::vector<std::string> inputs, outputs;
  for (int j : u_rows) inputs.push_back(experiment.inputs[j]);
  for (int i : y_rows) outputs.push_back(experiment.outputs[i]);
  const std::vector<IoSequence> est = SelectRows(all_est, u_rows, y_rows);
  const std::vector<IoSequence> val = SelectRows(all_val, u_rows, y_rows);

  // fit, `restarts` times: keep the least validation one-step MSE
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
  std::optional<sysid::SysidModel> best_model;
  json restarts = {{"count", std::max(1, plan.restarts)},
                   {"seeds", json::array()},
                   {"validation_mse", json::array()},
                   {"train_seconds", json::array()}};
  double best = std::numeric_limits<double>::infinity();
  for (int r = 0; r < std::max(1, plan.restarts); ++r) {
    options.seed = plan.options.seed + 1000 * static_cast<uint64_t>(r);
    sysid::FitReport trial_fit;
    sysid::SysidModel trial = sysid::FitModel(est, options, &trial_fit);
    const double mse = OneStepMse(trial, val);
    restarts["seeds"].push_back(options.seed);
    restarts["validation_mse"].push_back(std::isfinite(mse) ? json(mse) : json());
    restarts["train_seconds"].push_back(trial_fit.seconds);
    if (r == 0 || mse < best) {
      best = mse;
      best_model = std::move(trial);
      fit = std::move(trial_fit);
      restarts["best"] = r;
    }
  }
  options.seed = restarts["seeds"][restarts["best"].get<int>()].get<uint64_t>();
  sysid::SysidModel model = std::move(*best_model);
  model.input_names = inputs;
  model.output_names = outputs;
  const json training = sysid::FitTrainingJson(options, fit);
  const std::string file = plan.key + ".json";
  sysid::SaveModel((fs::path(out_dir) / file).string(), model, training);

  const auto start = std::chrono::steady_clock::now();
  const PartPredictions pe = PredictPart(model, est, experiment.k_plot);
  const PartPredictions pv = PredictPart(model, val, experiment.k_plot);
  json k_curve = {{"k", experiment.ks}, {"mse", json::array()}, {"rmse", json::array()}};
  for (int k : experiment.ks) {
    const sysid::FitMetrics m = sysid::ComputeMetrics(pv.measured, StackedKStep(model, val, k));
    k_curve["mse"].push_back(FiniteOrNull(m.mse));
    k_curve["rmse"].push_back(FiniteOrNull(m.mse.cwiseSqrt()));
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
  r.report = {{"key", plan.key},
              {"label", plan.label},
              {"inputs", inputs},
              {"outputs", outputs},
              {"restarts", restarts},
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
              {"correlation", CorrelationJson(pv.measured, pv.one_step, pv.inputs, outputs)}};
  const int rows = static_cast<int>(outputs.size());
  r.predictions = {{"outputs", outputs},
                   {"one_step", ConcatSeries(pe.one_step_series, pv.one_step_series, rows)},
                   {"k_step", ConcatSeries(pe.k_plot_series, pv.k_plot_series, rows)},
                   {"k", experiment.k_plot}};
  return r;
}

}  // namespace

ModelPlan MakeModelPlan(const std::string& key, const std::string& label, const std::string& model,
                        int na, int nb, int nc, std::vector<int> hidden, int epochs) {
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

int PlanEpochs(const ExperimentRun& run, int full, int quick) {
  if (run.epochs > 0) return run.epochs;
  return run.quick ? quick : full;
}

// ------------------------------------------------------------- table rows

// Non-finite metrics come from a free run that diverged (inf or NaN outputs).
std::string TableNumber(double v, int precision) {
  if (!std::isfinite(v)) return "diverged";
  std::ostringstream out;
  out << std::setprecision(precision) << v;
  return out.str();
}

json TableRow(const std::string& experiment, const std::string& model, const std::string& quantity,
              const std::string& seed, const std::string& ours) {
  return {{"experiment", experiment},
          {"model", model},
          {"quantity", quantity},
          {"seed", seed},
          {"ours", ours}};
}

double MetricAt(const json& metrics, const char* key, int output) {
  const json& v = metrics.at(key).at(output);
  return v.is_number() ? v.get<double>() : std::numeric_limits<double>::quiet_NaN();
}

std::string CorrelationVerdicts(const json& correlation, int output) {
  const json& o = correlation.at("outputs").at(output);
  if (o.contains("error")) return "not computed";
  std::string out;
  for (const auto& [name, pass] : o.at("verdicts").items()) {
    double max_abs = 0;
    for (const json& t : o.at("tests")) {
      if (t.at("name") == name) max_abs = std::max(max_abs, t.at("max_abs").get<double>());
    }
    out += (out.empty() ? "" : ", ") + name + (pass.get<bool>() ? " pass" : " FAIL") + " (" +
           TableNumber(max_abs, 2) + ")";
  }
  return out;
}

std::string Unbiased(const json& correlation) {
  bool pass = true;
  for (const json& o : correlation.at("outputs")) pass = pass && o.value("pass", false);
  return pass ? "Unbiased" : "Biased";
}

Experiment IdentificationExperiment(std::string name, std::string source, std::string summary,
                                    std::string seed_result, IdentificationSpec spec) {
  Experiment e = NewExperiment(std::move(name), ExperimentKind::kIdentification, std::move(source),
                               std::move(seed_result), "");
  e.summary = std::move(summary);
  e.steps = {"collect identification data", "fit the source's models on the estimation part",
             "validate them on the validation part (1-step, k-step, correlation tests)"};
  e.pipeline = [spec](Client* client, const Experiment& experiment, const ExperimentRun& run,
                      const std::string& out_dir) {
    return RunIdentification(client, experiment, spec, run, out_dir);
  };
  return e;
}

json RunIdentification(Client* client, const Experiment& experiment, const IdentificationSpec& spec,
                       const ExperimentRun& run, const std::string& out_dir) {
  const auto start = std::chrono::steady_clock::now();
  IdentificationPlan plan = spec.plan(run);
  plan.job.progress = run.progress;
  const std::string& name = experiment.name;

  // 1. data
  Demonstrations demos = CollectDemonstrations(client, plan.job);
  const double dt = demos.spec.dt;
  const json teacher_options = OptionsToJson(plan.job.teacher_options);
  const json env_options = OptionsToJson(plan.job.options);
  const Dataset dataset = DatasetOfDemonstrations(
      "demogym/" + name + "-v0", plan.job, std::move(demos),
      {{"experiment", name}, {"teacher_options", teacher_options}, {"env_options", env_options}});
  WriteDataset((fs::path(out_dir) / "dataset").string(), dataset);
  int turns = 0;
  IdentificationData data;
  data.all = Records(dataset, plan, &turns);
  const json ranges = plan.minmax ? ScaleToUnitRange(&data.all, plan) : json();
  Split(data.all, plan.estimation_samples, &data.estimation, &data.validation);
  const std::vector<IoSequence>& est = data.estimation;
  const std::vector<IoSequence>& val = data.validation;
  int est_n = 0, val_n = 0;
  for (const IoSequence& s : est) est_n += s.size();
  for (const IoSequence& s : val) val_n += s.size();
  if (run.progress) {
    std::fprintf(stderr, "%s: %d estimation + %d validation samples\n", name.c_str(), est_n, val_n);
  }

  // 2. models
  json models = json::array();
  json series = json::object();
  for (const ModelPlan& m : plan.models) {
    Evaluated e = FitAndEvaluate(m, plan, est, val, out_dir, run.progress);
    if (run.progress) {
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
      {"dt", dt},
      {"inputs", plan.inputs},
      {"outputs", plan.outputs},
      {"split", est_n},
      {"record_starts", record_starts},
      {"measured", ConcatSeries(ey, vy, static_cast<int>(plan.outputs.size()))},
      {"input_series", ConcatSeries(eu, vu, static_cast<int>(plan.inputs.size()))},
      {"models", series}};
  std::ofstream((fs::path(out_dir) / "predictions.json")) << predictions.dump() << "\n";

  // 4. rows beside the seed's numbers
  json scaling = json::object();
  const json rows = spec.rows(name, models, data, &scaling);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  json results = {{"kind", "sysid"},
                  {"experiment", name},
                  {"source", experiment.source},
                  {"summary", experiment.summary},
                  {"env_id", plan.job.env_id},
                  {"quick", run.quick},
                  {"data",
                   {{"teacher", plan.job.teacher_id},
                    {"teacher_options", teacher_options},
                    {"env_options", env_options},
                    {"episodes", plan.job.episodes},
                    {"duration_s", plan.job.duration_s},
                    {"dt", dt},
                    {"seed", plan.job.seed},
                    {"inputs", plan.inputs},
                    {"outputs", plan.outputs},
                    {"samples", est_n + val_n},
                    {"estimation_samples", est_n},
                    {"validation_samples", val_n},
                    {"unwrap_corrections", turns},
                    {"minmax", ranges},
                    {"notes", plan.notes}}},
                  {"scaling", scaling},
                  {"models", models},
                  {"rows", rows},
                  {"seconds", seconds},
                  {"files", {{"dataset", "dataset"}, {"predictions", "predictions.json"}}}};
  WriteResults((fs::path(out_dir) / "results.json").string(), results);
  return results;
}

}  // namespace demogym
