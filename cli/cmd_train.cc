// `demogym train`: behavioural cloning of a dataset into a policy file.
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "cli/cli.h"
#include "envs/common/registry.h"
#include "learners/behavioural_cloning.h"
#include "learners/dataset.h"
#include "learners/policy_file.h"

namespace demogym {
namespace cli {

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

namespace {

// The observation convention the dataset in `dir` was collected under
// (docs/design.md §7.4): its recorded env options' values of the options the
// env marks observation_convention. Empty (no record) for a dataset without
// recorded env options or of an env this build does not know.
Options DatasetObservationConvention(const Dataset& dataset, const std::string& dir) {
  const EnvSpec* env = BuiltinEnvs().FindSpec(dataset.env_id);
  if (env == nullptr || !dataset.provenance.is_object() ||
      !dataset.provenance.contains("env_options")) {
    return {};
  }
  return ObservationConvention(
      *env, OptionsFromJson(dataset.provenance["env_options"],
                            "dataset " + dir + ": metadata.json's demogym.env_options"));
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
  const Options convention = DatasetObservationConvention(dataset, args.positional()[0]);
  BcResult r = TrainBehaviouralCloning(dataset, bc);
  r.policy.observation_options = convention;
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

}  // namespace cli
}  // namespace demogym
