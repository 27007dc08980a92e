// `demogym train`: behavioural cloning of a dataset into a policy file, and
// `demogym experiment`: a seed experiment end to end.
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "cli/cli.h"
#include "experiments/experiments.h"
#include "learners/behavioural_cloning.h"
#include "learners/dataset.h"
#include "learners/policy_file.h"

namespace demogym {
namespace cli {
namespace {

std::vector<int> ParseHidden(const std::string& text) {
  std::vector<int> sizes;
  for (double h : ParseDoubleList(text, "--hidden")) {
    if (h < 1 || h != static_cast<int>(h)) {
      throw UsageError("--hidden takes layer sizes >= 1 such as 5 or 10,5, got '" + text + "'");
    }
    sizes.push_back(static_cast<int>(h));
  }
  return sizes;
}

std::vector<std::string> SplitNames(const std::string& text) {
  std::vector<std::string> names;
  std::stringstream in(text);
  std::string name;
  while (std::getline(in, name, ',')) {
    if (!name.empty()) names.push_back(name);
  }
  return names;
}

}  // namespace

const char kTrainUsage[] =
    "usage: demogym train DIR --hidden H[,H2] --epochs E --out POLICY.json [--goal G]\n"
    "           [--seed S] [--inputs NAME,NAME] [--validation F] [--weight-decay D]\n"
    "           [--restarts K] [--target applied|teacher] [--json]\n"
    "\n"
    "Behavioural cloning of the dataset in DIR (demogym collect writes one): the\n"
    "observations (or the components named by --inputs) -> the applied actions, an\n"
    "MLP with tansig hidden layers and a purelin output, mapminmax scaling, trained\n"
    "by Levenberg-Marquardt (MATLAB trainlm semantics). The MSE of every epoch goes\n"
    "to stderr. --goal is the training MSE in the action's units (seed 001 uses the\n"
    "actuator noise power); --validation F holds out a fraction for max_fail;\n"
    "--restarts K trains from K seeded initial weights and keeps the lowest MSE.\n";

int RunTrain(const std::vector<std::string>& argv) {
  std::vector<FlagSpec> flags = CommonFlags();
  for (const char* name : {"hidden", "epochs", "goal", "seed", "out", "inputs", "validation",
                           "weight-decay", "restarts", "target"}) {
    flags.push_back({name, true, false});
  }
  const Args args(argv, flags);
  if (args.positional().size() != 1) throw UsageError("train takes one dataset DIR");
  for (const char* required : {"hidden", "epochs", "out"}) {
    if (!args.Has(required)) throw UsageError(std::string("--") + required + " is required");
  }
  BcOptions bc;
  bc.hidden = ParseHidden(*args.Get("hidden"));
  bc.epochs = static_cast<int>(args.GetInt("epochs", 0));
  if (bc.epochs < 1) throw UsageError("--epochs must be at least 1");
  bc.goal = args.GetDouble("goal", 0.0);
  bc.seed = args.GetUint64("seed", 0);
  bc.validation_fraction = args.GetDouble("validation", 0.0);
  bc.weight_decay = args.GetDouble("weight-decay", 0.0);
  bc.restarts = static_cast<int>(args.GetInt("restarts", 1));
  bc.target = args.Get("target").value_or("applied");
  if (bc.target != "applied" && bc.target != "teacher") {
    throw UsageError("--target must be applied or teacher");
  }
  if (bc.restarts < 1) throw UsageError("--restarts must be at least 1");
  if (args.Has("inputs")) bc.inputs = SplitNames(*args.Get("inputs"));
  bc.on_epoch = [](int epoch, double mse, double val_mse, double mu, double grad) {
    std::fprintf(stderr, "epoch %4d  mse %.6g%s  mu %.3g  grad %.3g\n", epoch, mse,
                 std::isnan(val_mse) ? "" : ("  val " + std::to_string(val_mse)).c_str(), mu, grad);
  };
  const Dataset dataset = ReadDataset(args.positional()[0]);
  const BcResult r = TrainBehaviouralCloning(dataset, bc);
  SavePolicy(*args.Get("out"), r.policy);
  if (args.Has("json")) {
    std::cout << nlohmann::json({{"out", *args.Get("out")},
                                 {"samples", r.samples},
                                 {"epochs", r.training.epochs},
                                 {"stop_reason", r.training.stop_reason},
                                 {"mse_final", r.training.mse_final},
                                 {"train_seconds", r.train_seconds}})
                     .dump()
              << std::endl;
  } else {
    std::cout << "trained " << r.policy.net.num_weights() << " weights on " << r.samples
              << " samples: " << r.training.epochs << " epochs, mse " << r.training.mse_final
              << " (" << r.training.stop_reason << "), " << std::setprecision(3) << r.train_seconds
              << " s -> " << *args.Get("out") << "\n";
  }
  return 0;
}

const char kExperimentUsage[] =
    "usage: demogym experiment NAME [--out DIR] [--seed S] [--epochs E] [--quick] [--json]\n"
    "       demogym experiment --list\n"
    "\n"
    "Runs a seed experiment end to end: collect the demonstrations, train by\n"
    "behavioural cloning, evaluate on grid36 and random:100,7, and print the\n"
    "table row beside the seed's result. Writes DIR/dataset, DIR/policy.json and\n"
    "DIR/results.json (default DIR: out/NAME). Experiments: cartpole-t1-e1,\n"
    "cartpole-t1-e2, cartpole-t1-e3, cartpole-t2-fixed5, cartpole-t2-rand5,\n"
    "cartpole-t2-rand10 (SPEC §8), furuta-bc (issue 6), muscle-bc (issue 7);\n"
    "--list describes them.\n"
    "Identification (issue 8): sysid-furuta-nnarmax, sysid-muscle, sysid-mlp-vs-elman\n"
    "collect identification data, fit and validate the seeds' models and write\n"
    "DIR/dataset, DIR/<model>.json, DIR/predictions.json, DIR/results.json\n"
    "(--quick: the tests' short version).\n";

int RunExperimentCommand(const std::vector<std::string>& argv) {
  std::vector<FlagSpec> flags = CommonFlags();
  for (const char* name : {"out", "seed", "epochs"}) flags.push_back({name, true, false});
  flags.push_back({"list", false, false});
  for (const FlagSpec& f : SysidExperimentFlags()) flags.push_back(f);
  const Args args(argv, flags);
  if (args.Has("list")) {
    for (const ExperimentSpec& s : SeedExperiments()) {
      std::cout << s.name << "  " << s.env_id << " " << s.teacher << ", " << s.demos << " x "
                << s.demo_duration_s << " s " << s.init << ", noise " << s.sensor_noise_deg
                << " deg / " << s.actuator_noise_power << " (action unit)^2, " << s.source << ": "
                << (s.seed_result.empty() ? "-" : s.seed_result)
                << (s.target_result.empty() ? "" : ", target " + s.target_result) << "\n";
    }
    ListSysidExperiments(std::cout);
    return 0;
  }
  if (args.positional().size() != 1) throw UsageError("experiment takes one NAME (or --list)");
  if (IsSysidExperiment(args.positional()[0])) return RunSysidExperimentCommand(args);
  if (args.Has("quick")) throw UsageError("--quick is for the sysid-* experiments");
  const ExperimentSpec& spec = FindExperiment(args.positional()[0]);
  ExperimentOverrides overrides;
  overrides.seed = args.GetUint64("seed", 0);
  overrides.epochs = static_cast<int>(args.GetInt("epochs", 0));
  const std::string out = args.Get("out").value_or("out/" + spec.name);
  Session session(args);
  const nlohmann::json results = RunExperiment(&session.client(), spec, overrides, out);
  const nlohmann::json& row = results["row"];
  if (args.Has("json")) {
    nlohmann::json j = row;
    j["seed_result"] = spec.seed_result;
    j["row"] = row;
    j["out"] = out;
    std::cout << j.dump() << std::endl;
  } else {
    std::cout
        << "| experiment | seed result | target | grid36 | random:100,7 | final MSE | train s per "
           "restart |\n"
        << "| " << spec.name << " | " << (spec.seed_result.empty() ? "-" : spec.seed_result)
        << " | " << (spec.target_result.empty() ? "-" : spec.target_result) << " | "
        << row.value("grid36", "-") << " | " << row.value("random:100,7", "-") << " | "
        << std::setprecision(4) << row["final_mse"].get<double>() << " | " << std::setprecision(3)
        << row["train_seconds_per_restart"].get<double>() << " |\n"
        << "results in " << out << "/results.json\n";
  }
  return 0;
}

}  // namespace cli
}  // namespace demogym
