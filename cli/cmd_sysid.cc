// `demogym sysid fit|validate`: identification of a dataset's input/output
// records (docs/design.md §7, sources 000, 002, 003) and validation of a model file.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "cli/cli.h"
#include "learners/dataset.h"
#include "learners/sysid/model.h"
#include "learners/sysid/model_file.h"
#include "learners/sysid/records.h"
#include "learners/sysid/validation.h"

namespace demogym {
namespace cli {
namespace {

using nlohmann::json;
using sysid::IoSequence;

std::string Join(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ",") + n;
  return out;
}

std::vector<std::string> ComponentNames(const Dataset& d, const char* key, int dim,
                                        const char* fallback) {
  std::vector<std::string> names = d.provenance.value(key, std::vector<std::string>());
  if (static_cast<int>(names.size()) != dim) {
    names.clear();
    for (int i = 0; i < dim; ++i) names.push_back(fallback + std::to_string(i));
  }
  return names;
}

// The column `name`: an action component or an observation component.
sysid::RecordColumn FindColumn(const std::string& name, const std::vector<std::string>& actions,
                               const std::vector<std::string>& observations) {
  auto a = std::find(actions.begin(), actions.end(), name);
  if (a != actions.end()) return {true, static_cast<int>(a - actions.begin())};
  auto o = std::find(observations.begin(), observations.end(), name);
  if (o != observations.end()) return {false, static_cast<int>(o - observations.begin())};
  throw UsageError("the dataset has no column '" + name + "'; actions: " + Join(actions) +
                   "; observations: " + Join(observations));
}

// The dataset as records, then cut at `split` of all samples (in episode
// order) into estimation and validation parts. Episode e gives samples
// t = 0..T−1 with u(t) = the named action/observation columns at t (the action
// applied after observation t) and y(t) = observation t.
struct Records {
  std::vector<IoSequence> estimation;
  std::vector<IoSequence> validation;
  int total = 0;
};

Records LoadRecords(const Dataset& d, const std::vector<std::string>& inputs,
                    const std::vector<std::string>& outputs, double split) {
  const std::vector<std::string> an =
      ComponentNames(d, "action_names", d.action_space.dim(), "action_");
  const std::vector<std::string> on =
      ComponentNames(d, "observation_names", d.observation_space.dim(), "obs_");
  std::vector<sysid::RecordColumn> in, out;
  for (const std::string& n : inputs) in.push_back(FindColumn(n, an, on));
  for (const std::string& n : outputs) {
    const sysid::RecordColumn c = FindColumn(n, an, on);
    if (c.action) throw UsageError("output '" + n + "' is an action; outputs are observations");
    out.push_back(c);
  }
  const std::vector<IoSequence> all = sysid::EpisodeRecords(d, in, out);
  Records r;
  for (const IoSequence& s : all) r.total += s.size();
  if (r.total == 0) throw CliError("the dataset has no steps");
  sysid::SplitRecords(all, std::lround(split * r.total), &r.estimation, &r.validation);
  return r;
}

// Parts long enough for the model's lags.
std::vector<IoSequence> Usable(const std::vector<IoSequence>& parts, int t0) {
  std::vector<IoSequence> out;
  for (const IoSequence& p : parts) {
    if (p.size() > t0) out.push_back(p);
  }
  return out;
}

std::vector<int> ParseSizes(const std::string& text) {
  std::vector<int> sizes;
  if (text == "0" || text == "none") return sizes;
  for (double h : ParseDoubleList(text, "--hidden")) {
    if (h < 1 || h != static_cast<int>(h)) {
      throw UsageError("--hidden takes layer sizes >= 1 such as 5 or 2,2 (0 = none), got '" + text +
                       "'");
    }
    sizes.push_back(static_cast<int>(h));
  }
  return sizes;
}

int IntFlag(const Args& args, const std::string& name, int fallback, int min) {
  const int64_t v = args.GetInt(name, fallback);
  if (v < min || v > 1000000) {
    throw UsageError("--" + name + " must be an integer in [" + std::to_string(min) +
                     ", 1000000], got " + std::to_string(v));
  }
  return static_cast<int>(v);
}

json MetricsJson(const sysid::FitMetrics& m) {
  return {{"mse", VectorToJson(m.mse)},
          {"sse", VectorToJson(m.sse)},
          {"r2", VectorToJson(m.r2)},
          {"samples", m.samples}};
}

struct PartResult {
  json report;
  std::vector<std::string> lines;
};

// One-step, k-step and simulation metrics of a part, and (optionally) the
// correlation tests of its one-step residuals.
PartResult EvaluatePart(const sysid::SysidModel& model, const std::vector<IoSequence>& parts, int k,
                        const sysid::CorrelationOptions* corr) {
  const int t0 = model.orders().first_sample();
  std::vector<Eigen::MatrixXd> y, one, kst, sim, u;
  for (const IoSequence& p : parts) {
    y.push_back(p.y);
    u.push_back(p.u);
    one.push_back(sysid::PredictOneStep(model, p));
    kst.push_back(sysid::PredictKStep(model, p, k));
    sim.push_back(sysid::Simulate(model, p));
  }
  const Eigen::MatrixXd ys = sysid::StackFrom(y, t0);
  const Eigen::MatrixXd ones = sysid::StackFrom(one, t0);
  PartResult r;
  const sysid::FitMetrics m1 = sysid::ComputeMetrics(ys, ones);
  const sysid::FitMetrics mk = sysid::ComputeMetrics(ys, sysid::StackFrom(kst, t0));
  const sysid::FitMetrics ms = sysid::ComputeMetrics(ys, sysid::StackFrom(sim, t0));
  r.report = {{"samples", m1.samples},
              {"one_step", MetricsJson(m1)},
              {"k_step", MetricsJson(mk)},
              {"simulation", MetricsJson(ms)}};
  for (int i = 0; i < model.num_outputs(); ++i) {
    const std::string name = i < static_cast<int>(model.output_names.size())
                                 ? model.output_names[i]
                                 : "y" + std::to_string(i);
    std::ostringstream line;
    line << std::setprecision(4) << "  " << name << ": 1-step mse " << m1.mse(i) << " sse "
         << m1.sse(i) << " R2 " << m1.r2(i) << " | " << k << "-step mse " << mk.mse(i) << " R2 "
         << mk.r2(i) << " | simulation mse " << ms.mse(i) << " R2 " << ms.r2(i);
    r.lines.push_back(line.str());
  }
  if (corr == nullptr) return r;
  const Eigen::MatrixXd us = sysid::StackFrom(u, t0);
  json outputs = json::array();
  for (int i = 0; i < model.num_outputs(); ++i) {
    const std::string name = i < static_cast<int>(model.output_names.size())
                                 ? model.output_names[i]
                                 : "y" + std::to_string(i);
    const Eigen::VectorXd e = (ys.row(i) - ones.row(i)).transpose();
    json o = {{"output", name}};
    std::ostringstream line;
    line << "  " << name << " correlation tests:";
    try {
      const sysid::CorrelationReport c = sysid::CorrelationTests(e, us, *corr);
      o.update(sysid::CorrelationReportToJson(c));
      for (size_t v = 0; v < c.names.size(); ++v) {
        line << " " << c.names[v] << (c.verdicts[v] ? " pass" : " FAIL");
      }
      line << (c.pass ? "  -> unbiased" : "  -> biased");
    } catch (const Error& err) {
      o["error"] = err.what();
      line << " not computed (" << err.what() << ")";
    }
    outputs.push_back(o);
    r.lines.push_back(line.str());
  }
  r.report["correlation"] = {{"max_lag", corr->max_lag},
                             {"max_outside_fraction", corr->max_outside_fraction},
                             {"outputs", outputs}};
  return r;
}

int RunFit(const std::vector<std::string>& argv) {
  std::vector<FlagSpec> flags = CommonFlags();
  for (const char* name : {"model", "na", "nb", "nc", "nk", "hidden", "epochs", "weight-decay",
                           "skip", "split", "inputs", "outputs", "seed", "out"}) {
    flags.push_back({name, true, false});
  }
  flags.push_back({"truncated-jacobian", false, false});
  const Args args(argv, flags);
  if (args.positional().size() != 1) throw UsageError("sysid fit takes one DATASET_DIR");
  for (const char* required : {"model", "na", "nb", "out"}) {
    if (!args.Has(required)) throw UsageError(std::string("--") + required + " is required");
  }
  sysid::SysidOptions o;
  try {
    o.type = sysid::ParseModelName(*args.Get("model"));
  } catch (const Error& e) {
    throw UsageError(e.what());
  }
  o.orders.na = IntFlag(args, "na", 0, 0);
  o.orders.nb = IntFlag(args, "nb", 0, 0);
  o.orders.nk = IntFlag(args, "nk", 1, 0);
  o.orders.nc = IntFlag(args, "nc", o.type.structure == sysid::Structure::kArmax ? 1 : 0, 0);
  o.hidden = ParseSizes(args.Get("hidden").value_or("5"));
  if (o.type.unit == sysid::UnitKind::kElman && (o.hidden.empty() || o.hidden.size() > 2)) {
    throw UsageError("an Elman network takes one or two hidden layers: --hidden H[,H2]");
  }
  o.epochs = IntFlag(args, "epochs", o.type.unit == sysid::UnitKind::kElman ? 1000 : 300, 0);
  o.weight_decay = args.GetDouble("weight-decay", 0.0);
  if (!(o.weight_decay >= 0.0)) throw UsageError("--weight-decay must be >= 0");
  o.skip = IntFlag(args, "skip", 0, 0);
  o.seed = args.GetUint64("seed", 0);
  o.truncated_jacobian = args.Has("truncated-jacobian");
  const double split = args.GetDouble("split", 0.75);
  if (!(split > 0.0 && split <= 1.0)) throw UsageError("--split must be in (0, 1]");
  const std::string dir = args.positional()[0];
  // before the work: the model file can be written
  CheckOutput(args, "--out", *args.Get("out"), OutputKind::kFile);
  const Dataset d = ReadDataset(dir);
  const std::vector<std::string> inputs =
      args.Has("inputs") ? SplitNames(*args.Get("inputs"))
                         : ComponentNames(d, "action_names", d.action_space.dim(), "action_");
  const std::vector<std::string> outputs =
      args.Has("outputs")
          ? SplitNames(*args.Get("outputs"))
          : ComponentNames(d, "observation_names", d.observation_space.dim(), "obs_");
  if (outputs.empty()) throw UsageError("--outputs names no column");
  const Records rec = LoadRecords(d, inputs, outputs, split);
  const int t0 = o.orders.first_sample();
  const std::vector<IoSequence> est = Usable(rec.estimation, std::max(t0, o.skip));
  if (est.empty()) {
    throw CliError("no estimation record is longer than the lags (t0 = " + std::to_string(t0) +
                   ") and skip; use smaller lags or a larger --split");
  }
  o.on_epoch = [](const std::string& stage, int epoch, double mse) {
    if (epoch % 10 == 0)
      std::fprintf(stderr, "%s  epoch %4d  mse %.6g\n", stage.c_str(), epoch, mse);
  };
  sysid::FitReport report;
  sysid::SysidModel model = sysid::FitModel(est, o, &report);
  model.input_names = inputs;
  model.output_names = outputs;
  json training = sysid::FitTrainingJson(o, report);
  training.update(
      {{"dataset", dir}, {"dataset_id", d.dataset_id}, {"env", d.env_id}, {"split", split}});
  const json& stages = training["stages"];
  sysid::SaveModel(*args.Get("out"), model, training);
  if (args.Has("json")) {
    std::cout << json({{"out", *args.Get("out")},
                       {"model", sysid::ModelName(model.type())},
                       {"weights", model.num_weights()},
                       {"inputs", inputs},
                       {"outputs", outputs},
                       {"estimation_samples", report.num_samples},
                       {"total_samples", rec.total},
                       {"stages", stages},
                       {"seconds", report.seconds}})
                     .dump()
              << std::endl;
  } else {
    std::cout << "fitted " << sysid::ModelName(model.type()) << " (" << model.num_weights()
              << " weights) on " << report.num_samples << " of " << rec.total << " samples, inputs "
              << Join(inputs) << ", outputs " << Join(outputs) << "\n";
    for (const json& s : stages) {
      std::cout << "  " << s["stage"].get<std::string>() << ": " << s["epochs"] << " epochs, mse "
                << s["mse_final_scaled"].get<double>() << " (scaled, "
                << s["stop_reason"].get<std::string>() << ")\n";
    }
    std::cout << "-> " << *args.Get("out") << "\n";
  }
  return 0;
}

int RunValidate(const std::vector<std::string>& argv) {
  std::vector<FlagSpec> flags = CommonFlags();
  for (const char* name : {"model", "k", "split", "max-lag"}) flags.push_back({name, true, false});
  const Args args(argv, flags);
  if (args.positional().size() != 1) throw UsageError("sysid validate takes one DATASET_DIR");
  if (!args.Has("model")) throw UsageError("--model MODEL.json is required");
  const int k = IntFlag(args, "k", 10, 1);
  sysid::CorrelationOptions corr;
  corr.max_lag = IntFlag(args, "max-lag", 20, 1);
  json training;
  const sysid::SysidModel model = sysid::LoadModel(*args.Get("model"), &training);
  const double split = args.GetDouble("split", training.value("split", 0.75));
  if (!(split > 0.0 && split <= 1.0)) throw UsageError("--split must be in (0, 1]");
  const std::string dir = args.positional()[0];
  const Dataset d = ReadDataset(dir);
  if (model.output_names.size() != static_cast<size_t>(model.num_outputs()) ||
      model.input_names.size() != static_cast<size_t>(model.num_inputs())) {
    throw CliError("the model file does not name its inputs and outputs");
  }
  const Records rec = LoadRecords(d, model.input_names, model.output_names, split);
  const int t0 = model.orders().first_sample();
  const std::vector<IoSequence> est = Usable(rec.estimation, t0);
  const std::vector<IoSequence> val = Usable(rec.validation, t0);
  json out = {{"model", sysid::ModelName(model.type())},
              {"model_file", *args.Get("model")},
              {"dataset", dir},
              {"k", k},
              {"split", split},
              {"inputs", model.input_names},
              {"outputs", model.output_names}};
  std::vector<std::string> lines;
  if (!est.empty()) {
    PartResult r = EvaluatePart(model, est, k, val.empty() ? &corr : nullptr);
    out["estimation"] = r.report;
    lines.push_back("estimation (" + std::to_string(r.report["samples"].get<int>()) + " samples):");
    lines.insert(lines.end(), r.lines.begin(), r.lines.end());
    if (val.empty()) out["correlation"] = r.report["correlation"];
  }
  if (!val.empty()) {
    PartResult r = EvaluatePart(model, val, k, &corr);
    out["validation"] = r.report;
    out["correlation"] = r.report["correlation"];
    lines.push_back("validation (" + std::to_string(r.report["samples"].get<int>()) + " samples):");
    lines.insert(lines.end(), r.lines.begin(), r.lines.end());
  }
  if (est.empty() && val.empty())
    throw CliError("no record of the dataset is longer than the lags");
  if (args.Has("json")) {
    std::cout << out.dump() << std::endl;
  } else {
    std::cout << sysid::ModelName(model.type()) << " on " << dir << " (split " << split
              << ", k = " << k << ")\n";
    for (const std::string& l : lines) std::cout << l << "\n";
  }
  return 0;
}

}  // namespace

const char kSysidUsage[] =
    "usage: demogym sysid fit DATASET_DIR --model nnarx|nnarmax|nnoe|lnu|qnu|elman\n"
    "           --na N --nb N --out MODEL.json [--nc N] [--nk N] [--hidden H[,H2]]\n"
    "           [--epochs E] [--weight-decay W] [--skip S] [--split F]\n"
    "           [--inputs NAMES] [--outputs NAMES] [--seed S] [--truncated-jacobian]\n"
    "           [--json]\n"
    "       demogym sysid validate DATASET_DIR --model MODEL.json [--k K] [--split F]\n"
    "           [--max-lag L] [--json]\n"
    "\n"
    "Identification of a Minari-layout dataset (demogym collect writes one); runs\n"
    "locally (no server). Each episode gives u(t) = the --inputs columns and\n"
    "y(t) = the --outputs observation columns, t = 0..T-1; the first --split of\n"
    "all samples estimates, the rest validates. One MISO network per output on\n"
    "phi = [y(t-1..t-na) of every output, u(t-nk..t-nk-nb+1), eps(t-1..t-nc)],\n"
    "tansig hidden layers and a purelin output; signals scaled to zero mean and\n"
    "unit variance. NNARMAX/NNOE by LM on the recurrent Jacobian, Elman by\n"
    "traingdx, the others by LM (trainlm).\n"
    "fit:\n"
    "  --model M         nnarx, nnarmax, nnoe, lnu, qnu, elman, or UNIT-STRUCTURE\n"
    "                    such as lnu-oe, qnu-armax (required)\n"
    "  --na N, --nb N    output and input lags (required)\n"
    "  --out FILE        the model file (required); its folders are created\n"
    "  --nc N            residual lags (default 1 for nnarmax, else 0)\n"
    "  --nk N            input delay (default 1)\n"
    "  --hidden H[,H2]   hidden layer sizes, 0 = linear (default 5); Elman: H or H,H2\n"
    "  --epochs E        training epochs (default 300; Elman 1000)\n"
    "  --weight-decay W  weight decay (default 0; the Furuta paper (source 000)\n"
    "                    uses 1e-3)\n"
    "  --skip S          the first S samples left out of the fit (default 0)\n"
    "  --split F         the estimation fraction (default 0.75, the flexible-arm\n"
    "                    study's (source 002) 675/225)\n"
    "  --inputs NAMES    u's columns, action or observation names (default: every\n"
    "                    action component)\n"
    "  --outputs NAMES   y's observation columns (default: every observation)\n"
    "  --seed S          initial weights (default 0)\n"
    "  --truncated-jacobian\n"
    "                    NNARMAX/NNOE: the truncated Jacobian of the pneumatic-\n"
    "                    muscle study (source 003) (default: the full recurrent one)\n"
    "validate: MSE/SSE/R2 of the 1-step, k-step and free-run predictions for both\n"
    "parts and the five correlation tests of the one-step residuals (validation\n"
    "part; pass = at most 10 % of the lags outside +-1.96/sqrt(N)).\n"
    "  --model FILE      the model file of sysid fit (required)\n"
    "  --k K             the k-step horizon (default 10)\n"
    "  --split F         the estimation fraction (default: the fit's)\n"
    "  --max-lag L       correlation lags +-L (default 20)\n"
    "  --json            one JSON object on stdout (default: text)\n";

int RunSysid(const std::vector<std::string>& argv) {
  if (argv.empty()) throw UsageError("sysid needs a subcommand: fit or validate");
  const std::vector<std::string> rest(argv.begin() + 1, argv.end());
  if (argv[0] == "fit") return RunFit(rest);
  if (argv[0] == "validate") return RunValidate(rest);
  throw UsageError("unknown sysid subcommand '" + argv[0] + "'; use fit or validate");
}

}  // namespace cli
}  // namespace demogym
