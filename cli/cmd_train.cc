// `demogym train`: behavioural cloning of a dataset into a policy file.
#include <chrono>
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

// train's defaults: the learner's own (BcOptions), so that help and code agree
const BcOptions kTrainDefaults;

// Training progress on stderr (docs/design.md §9): each line names its
// restart and epoch; at most one line a second, plus the last epoch of every
// restart (printed when the next restart begins, or by Finish).
class TrainingProgress {
 public:
  TrainingProgress(int restarts, int epochs) : restarts_(restarts), epochs_(epochs) {}

  void OnEpoch(int epoch, double mse, double val_mse, double mu, double grad) {
    if (epoch <= epoch_) {  // the epochs start again: the next restart
      if (!printed_) Print();
      ++restart_;
    }
    epoch_ = epoch;
    mse_ = mse;
    val_mse_ = val_mse;
    mu_ = mu;
    grad_ = grad;
    printed_ = false;
    const auto now = std::chrono::steady_clock::now();
    if (!any_ || now - last_print_ >= std::chrono::seconds(1)) Print();
  }

  // the last restart's last epoch
  void Finish() {
    if (any_ && !printed_) Print();
  }

 private:
  void Print() {
    std::fprintf(stderr, "train: restart %d/%d epoch %d/%d mse %.6g%s mu %.3g grad %.3g\n",
                 restart_, restarts_, epoch_, epochs_, mse_,
                 std::isnan(val_mse_) ? "" : (" val " + std::to_string(val_mse_)).c_str(), mu_,
                 grad_);
    last_print_ = std::chrono::steady_clock::now();
    any_ = true;
    printed_ = true;
  }

  int restarts_, epochs_;
  int restart_ = 1;
  int epoch_ = -1;
  double mse_ = 0, val_mse_ = 0, mu_ = 0, grad_ = 0;
  bool any_ = false;     // a line was printed
  bool printed_ = true;  // the current epoch's line was printed
  std::chrono::steady_clock::time_point last_print_;
};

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

std::string TrainUsage() {
  const BcOptions& d = kTrainDefaults;
  return "usage: demogym train DIR --hidden H[,H2] --out POLICY.json [--epochs E]\n"
         "           [--goal G] [--seed S] [--inputs NAME,NAME] [--validation F]\n"
         "           [--weight-decay D] [--restarts K] [--target applied|teacher]\n"
         "           [--force] [--quiet] [--json]\n"
         "\n"
         "Behavioural cloning of the dataset in DIR (demogym collect writes one): the\n"
         "observations (or the components named by --inputs) -> the actions, an MLP\n"
         "with tansig hidden layers and a purelin output, mapminmax scaling, trained\n"
         "by Levenberg-Marquardt (MATLAB trainlm semantics). Runs locally (no server).\n"
         "  --hidden H[,H2]   hidden layer sizes (required), e.g. 5 or 10,5\n"
         "  --out FILE        the policy file (required); its folders are created; an\n"
         "                    existing file is replaced only with --force\n"
         "  --epochs E        LM epochs of each restart (default " +
         std::to_string(d.epochs) +
         ")\n"
         "  --goal G          stop at this training MSE, in the action's units (default " +
         FormatNumber(d.goal) +
         ":\n"
         "                    every epoch runs; the cart-pole thesis (source 001) uses\n"
         "                    the actuator noise power)\n"
         "  --seed S          restart r starts from Nguyen-Widrow weights seeded S + r;\n"
         "                    S also splits --validation (default " +
         std::to_string(d.seed) +
         ")\n"
         "  --inputs NAMES    the observation components fed to the net, e.g.\n"
         "                    theta,theta_dot (default: all of them)\n"
         "  --validation F    fraction of the samples held out to stop on (max_fail)\n"
         "                    (default " +
         FormatNumber(d.validation_fraction) +
         ": none)\n"
         "  --weight-decay D  L2 penalty on the weights (default " +
         FormatNumber(d.weight_decay) +
         ")\n"
         "  --restarts K      train from K initial weights, keep the lowest training\n"
         "                    MSE (default " +
         std::to_string(d.restarts) +
         ")\n"
         "  --target T        applied: the recorded actuator values (the teacher's\n"
         "                    output + the disturbance); teacher: the teacher's own\n"
         "                    output (default " +
         d.target +
         ")\n"
         "  --force           replace an existing --out (default: refuse)\n"
         "  --quiet           no progress lines (default: on stderr, at most one a\n"
         "                    second and the last epoch of each restart, e.g.\n"
         "                    'restart 2/5 epoch 100/500 mse ...')\n"
         "  --json            one JSON object on stdout (default: text)\n";
}

int RunTrain(const std::vector<std::string>& argv) {
  std::vector<FlagSpec> flags = CommonFlags();
  for (const char* name : {"hidden", "epochs", "goal", "seed", "out", "inputs", "validation",
                           "weight-decay", "restarts", "target"}) {
    flags.push_back({name, true, false});
  }
  flags.push_back({"force", false, false});
  flags.push_back({"quiet", false, false});
  const Args args(argv, flags);
  if (args.positional().size() != 1) throw UsageError("train takes one dataset DIR");
  for (const char* required : {"hidden", "out"}) {
    if (!args.Has(required)) throw UsageError(std::string("--") + required + " is required");
  }
  BcOptions bc;
  bc.hidden = ParseHidden(*args.Get("hidden"));
  bc.epochs = static_cast<int>(args.GetInt("epochs", kTrainDefaults.epochs));
  if (bc.epochs < 1) throw UsageError("--epochs must be at least 1");
  bc.goal = args.GetDouble("goal", kTrainDefaults.goal);
  bc.seed = args.GetUint64("seed", kTrainDefaults.seed);
  bc.validation_fraction = args.GetDouble("validation", kTrainDefaults.validation_fraction);
  bc.weight_decay = args.GetDouble("weight-decay", kTrainDefaults.weight_decay);
  bc.restarts = static_cast<int>(args.GetInt("restarts", kTrainDefaults.restarts));
  bc.target = args.Get("target").value_or(kTrainDefaults.target);
  if (bc.target != "applied" && bc.target != "teacher") {
    throw UsageError("--target must be applied or teacher");
  }
  if (bc.restarts < 1) throw UsageError("--restarts must be at least 1");
  if (args.Has("inputs")) bc.inputs = SplitNames(*args.Get("inputs"));
  const std::string out = *args.Get("out");
  // before the work: the policy can be written, and replaces none without --force
  CheckOutput(args, "--out", out, OutputKind::kKeptFile);
  TrainingProgress progress(bc.restarts, bc.epochs);
  if (!args.Has("quiet")) {
    bc.on_epoch = [&progress](int epoch, double mse, double val_mse, double mu, double grad) {
      progress.OnEpoch(epoch, mse, val_mse, mu, grad);
    };
  }
  const Dataset dataset = ReadDataset(args.positional()[0]);
  const Options convention = DatasetObservationConvention(dataset, args.positional()[0]);
  BcResult r = TrainBehaviouralCloning(dataset, bc);
  progress.Finish();
  r.policy.observation_options = convention;
  SavePolicy(out, r.policy);
  if (args.Has("json")) {
    std::cout << nlohmann::json({{"out", out},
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
              << " s -> " << out << "\n";
  }
  return 0;
}

}  // namespace cli
}  // namespace demogym
