// `demogym dagger`: DAgger with a server teacher (experiments/dagger.h).
#include <iomanip>
#include <iostream>
#include <map>

#include "cli/cli.h"
#include "core/status.h"
#include "experiments/dagger.h"

namespace demogym {
namespace cli {
namespace {

// The flag of each DaggerSpec field CheckDaggerSpec may name.
const std::map<std::string, std::string>& FlagOfField() {
  static const std::map<std::string, std::string>* const flags =
      new std::map<std::string, std::string>{{"rounds", "--rounds"},
                                             {"episodes_per_round", "--episodes-per-round"},
                                             {"init_episodes", "--init-episodes"},
                                             {"init", "--init"},
                                             {"duration_s", "--duration"},
                                             {"init_duration_s", "--init-duration"},
                                             {"target", "--target"},
                                             {"validation_episodes", "--validation-episodes"},
                                             {"epochs", "--epochs"},
                                             {"restarts", "--restarts"},
                                             {"beta_schedule", "--beta"},
                                             {"env_id", "ENV"},
                                             {"teacher", "--teacher"},
                                             {"init_data_dir", "--init-data"}};
  return *flags;
}

// CheckDaggerSpec's "FIELD: what" as a usage error "--flag: what".
void CheckNamingFlags(Client* client, const DaggerSpec& spec) {
  try {
    CheckDaggerSpec(client, spec);
  } catch (const Error& e) {
    const std::string message = e.what();
    const size_t colon = message.find(": ");
    const auto it = FlagOfField().find(message.substr(0, colon));
    if (colon == std::string::npos || it == FlagOfField().end()) throw;
    throw UsageError(it->second + ": " + message.substr(colon + 2));
  }
}

void PrintRounds(const DaggerResult& d, const std::string& out, bool json) {
  if (json) {
    nlohmann::json j = d.rounds;
    j["out"] = out;
    std::cout << j.dump() << std::endl;
    return;
  }
  std::cout << "| round | beta | new samples | labelled | train MSE | validation | grid36 | s |\n";
  for (const nlohmann::json& r : d.rounds["rounds"]) {
    const nlohmann::json& v = r["validation"];
    std::cout << "| " << r["round"].get<int>() << " | " << std::setprecision(3)
              << r["beta"].get<double>() << " | " << r["samples"].get<int>() << " | "
              << r["teacher_labelled_samples"].get<int>() << " | " << std::setprecision(4)
              << r["train_mse"].get<double>() << " | " << v["successes"].get<int>() << "/"
              << v["episodes"].get<int>() << " | "
              << (r.contains("grid36") ? std::to_string(r["grid36"]["successes"].get<int>()) + "/36"
                                       : "-")
              << " | " << std::setprecision(3) << r["seconds"].get<double>() << " |\n";
  }
  std::cout << "chosen round " << d.chosen_round << " (by validation) -> " << out
            << "/policy.json; rounds in " << out << "/rounds.json\n";
}

}  // namespace

const char kDaggerUsage[] =
    "usage: demogym dagger ENV --teacher T --out DIR\n"
    "           (--init-data DATASET_DIR | --init-episodes N [--init fixed|random]\n"
    "            [--init-duration S]) [--rounds R] [--episodes-per-round K]\n"
    "           [--duration S] [--beta linear:R0|exp:P|C] [--hidden H[,H2]]\n"
    "           [--epochs E] [--round-epochs E] [--inputs NAME,NAME]\n"
    "           [--target teacher] [--restarts K] [--round-restarts K] [--goal G]\n"
    "           [--validation-episodes V] [--no-grid36] [--seed S]\n"
    "           [--sensor-noise-deg X] [--actuator-noise-power P]\n"
    "           [--actuator-noise-hold S] [--option name=value ...]\n"
    "           [--teacher-option name=value ...] [--endpoint E] [--json]\n"
    "           [--threads N]  the embedded server's worker threads (default: one per core)\n"
    "\n"
    "DAgger (Ross, Gordon & Bagnell 2011) with the server's teacher. Round 0:\n"
    "behavioural cloning of the initial data (a dataset of ENV, or N teacher\n"
    "demonstrations, default 2 x 50 s fixed). Round r = 1..R (default 8): K\n"
    "(default 5) episodes of S s (default 20) from the task's random starts with\n"
    "the round r-1 pupil in the loop, the teacher's action executed with\n"
    "probability beta_r; the teacher labels every visited state; all rounds'\n"
    "data are aggregated and the net retrained by LM from round r-1's weights.\n"
    "Every round is scored on random:V,500000 (default V 100; disjoint from\n"
    "grid36 and random:100,7) and the best round there is kept (ties: the\n"
    "earlier one); grid36 per round is reported, never used to choose.\n"
    "  --beta            linear:R0  beta_r = max(0, 1 - r/R0) (default linear:3)\n"
    "                    exp:P      beta_r = P^r\n"
    "                    C          beta_r = C, C in [0, 1]\n"
    "  --epochs E        round 0's LM epochs (default 300); --round-epochs those of\n"
    "                    the warm-started rounds (default: E)\n"
    "  --restarts K      round 0: best of K starts (default 3); --round-restarts:\n"
    "                    the warm start + K-1 fresh ones (default 1)\n"
    "  --seed S          collection seeds 1e6 (1 + S) + 1000 r + k, training seeds\n"
    "                    S + 100 r; evaluation seeds stay fixed\n"
    "  noise flags       env options as for collect; execution drops the actuator\n"
    "                    disturbance and keeps the sensor noise\n"
    "Writes DIR/round_<r>/dataset (the round's new episodes, Minari layout, with\n"
    "infos/acted_by), DIR/round_<r>/policy.json, DIR/policy.json (the chosen\n"
    "round's) and DIR/rounds.json; --json prints rounds.json's document.\n"
    "Resumable: a round ends by writing DIR/round_<r>/round.json; started again\n"
    "with the same arguments (--rounds may grow) it keeps the complete rounds and\n"
    "continues after the last, the round in progress resuming its collection by\n"
    "episode (DIR/round_<r>/dataset.journal/).\n";

int RunDaggerCommand(const std::vector<std::string>& argv) {
  std::vector<FlagSpec> flags = SessionFlags();
  for (const char* name : {"teacher",
                           "out",
                           "init-data",
                           "init-episodes",
                           "init",
                           "init-duration",
                           "rounds",
                           "episodes-per-round",
                           "duration",
                           "beta",
                           "hidden",
                           "epochs",
                           "round-epochs",
                           "inputs",
                           "target",
                           "restarts",
                           "round-restarts",
                           "goal",
                           "validation-episodes",
                           "seed",
                           "sensor-noise-deg",
                           "actuator-noise-power",
                           "actuator-noise-hold"}) {
    flags.push_back({name, true, false});
  }
  flags.push_back({"option", true, true});
  flags.push_back({"teacher-option", true, true});
  flags.push_back({"no-grid36", false, false});
  const Args args(argv, flags);
  if (args.positional().size() != 1) throw UsageError("dagger takes one ENV");
  for (const char* required : {"teacher", "out"}) {
    if (!args.Has(required)) throw UsageError(std::string("--") + required + " is required");
  }
  if (args.Has("init-data") && (args.Has("init-episodes") || args.Has("init"))) {
    throw UsageError("--init-data and --init-episodes/--init exclude each other");
  }
  DaggerSpec spec;
  spec.env_id = args.positional()[0];
  spec.teacher = *args.Get("teacher");
  spec.env_options = EnvOptionsFromFlags(args);
  spec.teacher_options = TeacherOptionsFromFlags(args);
  spec.init_data_dir = args.Get("init-data").value_or("");
  spec.init_episodes = static_cast<int>(args.GetInt("init-episodes", spec.init_episodes));
  spec.init = args.Get("init").value_or(spec.init);
  spec.init_duration_s = args.GetDouble("init-duration", spec.init_duration_s);
  spec.rounds = static_cast<int>(args.GetInt("rounds", spec.rounds));
  spec.episodes_per_round =
      static_cast<int>(args.GetInt("episodes-per-round", spec.episodes_per_round));
  spec.duration_s = args.GetDouble("duration", spec.duration_s);
  spec.beta_schedule = args.Get("beta").value_or(spec.beta_schedule);
  if (args.Has("hidden")) spec.hidden = ParseHidden(*args.Get("hidden"));
  spec.epochs = static_cast<int>(args.GetInt("epochs", spec.epochs));
  spec.round_epochs = static_cast<int>(args.GetInt("round-epochs", 0));
  if (args.Has("inputs")) spec.inputs = SplitNames(*args.Get("inputs"));
  spec.target = args.Get("target").value_or(spec.target);
  spec.restarts = static_cast<int>(args.GetInt("restarts", spec.restarts));
  spec.round_restarts = static_cast<int>(args.GetInt("round-restarts", spec.round_restarts));
  spec.goal = args.GetDouble("goal", spec.goal);
  spec.validation_episodes =
      static_cast<int>(args.GetInt("validation-episodes", spec.validation_episodes));
  spec.grid36 = !args.Has("no-grid36");
  spec.seed = args.GetUint64("seed", 0);
  const std::string out = *args.Get("out");

  Session session(args);
  CheckNamingFlags(&session.client(), spec);
  const DaggerResult d = RunDagger(&session.client(), spec, out);
  PrintRounds(d, out, args.Has("json"));
  return 0;
}

}  // namespace cli
}  // namespace demogym
