// `demogym dagger`: DAgger with a server teacher (experiments/dagger.h).
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>

#include "cli/cli.h"
#include "core/status.h"
#include "experiments/dagger.h"
#include "experiments/results_file.h"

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

// True when `dir` holds rounds of the job `spec` (a resume): round 0's
// marker records the job as experiments/dagger.cc's fingerprint does; the
// fields compared are those both name, so a field added there alone does not
// block a resume (the library itself redoes rounds of another job). Without
// a marker, a folder of round_<r> folders alone is round 0 in progress (its
// collection journal checks its own job).
bool IsRunOf(const std::string& dir, const DaggerSpec& spec) {
  namespace fs = std::filesystem;
  std::error_code error;
  if (!fs::is_directory(dir, error)) return false;
  std::ifstream in(fs::path(dir) / "round_0" / "round.json");
  if (!in) {
    for (const fs::directory_entry& entry : fs::directory_iterator(dir, error)) {
      if (!entry.is_directory() || entry.path().filename().string().rfind("round_", 0) != 0) {
        return false;
      }
    }
    return true;
  }
  const nlohmann::json marker = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (marker.is_discarded() || !marker.is_object() || !marker.contains("job") ||
      !marker["job"].is_object()) {
    return false;
  }
  const nlohmann::json ours = DaggerJobFingerprint(spec);
  const nlohmann::json& theirs = marker["job"];
  for (const auto& [key, value] : ours.items()) {
    if (theirs.contains(key) && theirs[key] != value) return false;
  }
  return true;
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

std::string DaggerUsage() {
  const DaggerSpec d;
  const auto number = [](double x) { return FormatNumber(x); };
  std::string hidden;
  for (int h : d.hidden) hidden += (hidden.empty() ? "" : ",") + std::to_string(h);
  return "usage: demogym dagger ENV --teacher T --out DIR\n"
         "           (--init-data DATASET_DIR | --init-episodes N [--init fixed|random]\n"
         "            [--init-duration S]) [--rounds R] [--episodes-per-round K]\n"
         "           [--duration S] [--beta linear:R0|exp:P|C] [--hidden H[,H2]]\n"
         "           [--epochs E] [--round-epochs E] [--inputs NAME,NAME]\n"
         "           [--target teacher] [--restarts K] [--round-restarts K] [--goal G]\n"
         "           [--validation-episodes V] [--no-grid36] [--seed S]\n"
         "           [--sensor-noise-deg X] [--actuator-noise-power P]\n"
         "           [--actuator-noise-hold S] [--option name=value ...]\n"
         "           [--teacher-option name=value ...] [--force] [--quiet]\n"
         "           [common flags]\n"
         "\n"
         "DAgger (Ross, Gordon & Bagnell 2011) with the server's teacher. Round 0:\n"
         "behavioural cloning of the initial data. Round r = 1..R: K episodes from the\n"
         "task's random starts with the round r-1 pupil in the loop, the teacher's\n"
         "action executed with probability beta_r; the teacher labels every visited\n"
         "state; all rounds' data are aggregated and the net retrained by LM from\n"
         "round r-1's weights. Every round is scored on random:V,500000 (disjoint\n"
         "from grid36 and random:100,7) and the best round there is kept (ties: the\n"
         "earlier one); grid36 per round is reported, never used to choose.\n"
         "  --teacher T       the teacher (required)\n"
         "  --out DIR         the run's folder (required; its parents are created);\n"
         "                    a non-empty DIR that is not this run's is replaced\n"
         "                    only with --force\n"
         "  --init-data DIR   round 0's data: a dataset of ENV (default: none, the\n"
         "                    --init-episodes demonstrations)\n"
         "  --init-episodes N round 0's teacher demonstrations (default " +
         std::to_string(d.init_episodes) +
         ")\n"
         "  --init MODE       their starts, fixed or random (default " +
         d.init +
         ")\n"
         "  --init-duration S their seconds (default " +
         number(d.init_duration_s) +
         ")\n"
         "  --rounds R        DAgger rounds after round 0 (default " +
         std::to_string(d.rounds) +
         ")\n"
         "  --episodes-per-round K\n"
         "                    the pupil's episodes per round (default " +
         std::to_string(d.episodes_per_round) +
         ")\n"
         "  --duration S      their seconds (default " +
         number(d.duration_s) +
         ")\n"
         "  --beta B          linear:R0  beta_r = max(0, 1 - r/R0)\n"
         "                    exp:P      beta_r = P^r\n"
         "                    C          beta_r = C, C in [0, 1]\n"
         "                    (default " +
         d.beta_schedule +
         ")\n"
         "  --hidden H[,H2]   hidden layer sizes (default " +
         hidden +
         ")\n"
         "  --epochs E        round 0's LM epochs (default " +
         std::to_string(d.epochs) +
         ")\n"
         "  --round-epochs E  the warm-started rounds' epochs (default: --epochs)\n"
         "  --inputs NAMES    the observation components fed to the net (default: all)\n"
         "  --target T        what the net imitates; only teacher (the teacher's\n"
         "                    labels) is meaningful here (default " +
         d.target +
         ")\n"
         "  --restarts K      round 0: the best of K fresh starts (default " +
         std::to_string(d.restarts) +
         ")\n"
         "  --round-restarts K\n"
         "                    rounds >= 1: the warm start + K-1 fresh ones (default " +
         std::to_string(d.round_restarts) +
         ")\n"
         "  --goal G          training MSE goal (default " +
         number(d.goal) +
         ": every epoch runs)\n"
         "  --validation-episodes V\n"
         "                    episodes of random:V,500000 per round (default " +
         std::to_string(d.validation_episodes) +
         ")\n"
         "  --no-grid36       do not score every round on grid36 (default: score it)\n"
         "  --seed S          collection seeds 1e6 (1 + S) + 1000 r + k, training seeds\n"
         "                    S + 100 r; evaluation seeds stay fixed (default " +
         std::to_string(d.seed) +
         ")\n"
         "  --sensor-noise-deg X, --actuator-noise-power P, --actuator-noise-hold S\n"
         "                    the env options of those names, as for collect (default:\n"
         "                    the env's own); execution drops the actuator\n"
         "                    disturbance and keeps the sensor noise\n"
         "  --option name=value, --teacher-option name=value\n"
         "                    env and teacher options, repeatable (default: theirs)\n"
         "  --force           replace a non-empty --out of another run (default: refuse)\n"
         "  --quiet           no progress lines (default: on stderr)\n"
         "Writes DIR/round_<r>/dataset (the round's new episodes, Minari layout, with\n"
         "infos/acted_by), DIR/round_<r>/policy.json, DIR/policy.json (the chosen\n"
         "round's) and DIR/rounds.json; --json prints rounds.json's document.\n"
         "Resumable: a round ends by writing DIR/round_<r>/round.json; started again\n"
         "with the same arguments (--rounds may grow) it keeps the complete rounds and\n"
         "continues after the last, the round in progress resuming its collection by\n"
         "episode (DIR/round_<r>/dataset.journal/).\n"
         "Common flags (--endpoint, --threads, --timeout, --tries, --curve-*, --json):\n"
         "demogym --help.\n";
}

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
  flags.push_back({"force", false, false});
  flags.push_back({"quiet", false, false});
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
  spec.progress = !args.Has("quiet");
  const std::string out = *args.Get("out");

  Session session(args);
  CheckNamingFlags(&session.client(), spec);
  // before the work: DIR can be written and is empty or this run's (resumed)
  CheckOutput(args, "--out", out,
              IsRunOf(out, spec) ? OutputKind::kFolder : OutputKind::kKeptFolder);
  const DaggerResult d = RunDagger(&session.client(), spec, out);
  PrintRounds(d, out, args.Has("json"));
  return 0;
}

}  // namespace cli
}  // namespace demogym
