// `demogym`: the command-line client (docs/design.md §9). Exit status 0 on success,
// 2 on bad usage (a local one, or an env/teacher option the server refused),
// 1 on failure.
#include <iostream>
#include <string>
#include <vector>

#include "cli/cli.h"
#include "core/status.h"

namespace demogym {
namespace cli {
namespace {

constexpr char kProgram[] = "demogym";

std::string TopLevelUsage() {
  std::string out =
      "usage: demogym COMMAND [ARGS] [--endpoint tcp://HOST:PORT] [--json]\n"
      "\n"
      "Without --endpoint each command starts an embedded server in-process.\n"
      "--json prints one JSON object on stdout; progress goes to stderr.\n"
      "\n"
      "commands:\n";
  for (const Command& command : Commands()) {
    out += "  " + command.name +
           std::string(command.name.size() < 10 ? 10 - command.name.size() : 1, ' ') +
           command.summary + "\n";
  }
  out += "\n'demogym COMMAND --help' shows a command's flags.\n";
  return out;
}

bool WantsJson(const std::vector<std::string>& argv) {
  for (const std::string& word : argv) {
    if (word == "--json") return true;
  }
  return false;
}

// An env or teacher option the server refused (unknown name, wrong type, out
// of range): the user's --option/--teacher-option (or a flag that sets one)
// is bad usage, like a malformed flag. Every such message of core/options.cc
// and teachers/ names "option '<name>'".
bool IsOptionError(const Error& e) {
  return e.code() == ErrorCode::kInvalidArgument &&
         std::string(e.what()).find("option '") != std::string::npos;
}

// A failure: stderr always, and one JSON object on stdout with --json.
int Fail(const std::vector<std::string>& argv, const std::string& code,
         const std::string& message) {
  std::cerr << kProgram << ": error: " << (code.empty() ? "" : code + ": ") << message << std::endl;
  if (WantsJson(argv)) {
    const nlohmann::json out = {
        {"error", {{"code", code.empty() ? "CLIENT" : code}, {"message", message}}}};
    std::cout << out.dump() << std::endl;
  }
  return 1;
}

int Main(const std::vector<std::string>& words) {
  if (words.empty()) {
    std::cerr << TopLevelUsage();
    return 2;
  }
  const std::string& name = words[0];
  if (name == "--help" || name == "-h" || name == "help") {
    std::cout << TopLevelUsage();
    return 0;
  }
  const Command* command = FindCommand(name);
  if (command == nullptr) {
    std::cerr << kProgram << ": unknown command '" << name << "'\n\n" << TopLevelUsage();
    return 2;
  }
  const std::vector<std::string> argv(words.begin() + 1, words.end());
  for (const std::string& word : argv) {
    if (word == "--help" || word == "-h") {
      std::cout << command->usage;
      return 0;
    }
  }
  try {
    return command->run(argv);
  } catch (const UsageError& e) {
    std::cerr << kProgram << " " << name << ": " << e.what() << "\n\n" << command->usage;
    return 2;
  } catch (const TimeoutError& e) {
    return Fail(argv, "", e.what());
  } catch (const Error& e) {
    if (IsOptionError(e)) {
      Fail(argv, ErrorCodeName(e.code()), e.what());
      std::cerr << "\n" << command->usage;
      return 2;
    }
    return Fail(argv, ErrorCodeName(e.code()), e.what());
  } catch (const std::exception& e) {
    return Fail(argv, "", e.what());
  }
}

}  // namespace

const std::vector<Command>& Commands() {
  static const std::vector<Command>* const commands = new std::vector<Command>{
      {"envs", "list environments, spaces, options, teachers, tasks", kEnvsUsage, RunEnvs},
      {"rollout", "run one episode with given actions", kRolloutUsage, RunRollout},
      {"collect", "teacher demonstrations into a Minari-layout dataset", kCollectUsage, RunCollect},
      {"train", "behavioural cloning of a dataset into a policy (LM)", kTrainUsage, RunTrain},
      {"evaluate", "score a policy or teacher with grid36 or random:N,SEED", kEvaluateUsage,
       RunEvaluate},
      {"dagger", "DAgger: the pupil in the loop, teacher labels, aggregate, retrain", kDaggerUsage,
       RunDaggerCommand},
      {"experiment", "an experiment end to end: imitation or identification", ExperimentUsage(),
       RunExperimentCommand},
      {"sysid", "identification: fit and validate NNARX/NNARMAX/NNOE/LNU/QNU/Elman", kSysidUsage,
       RunSysid},
      {"merge", "join collect, evaluate or experiment shards into one result", kMergeUsage,
       RunMerge},
      {"benchmark", "the imitation benchmark: suites, cells, summary", kBenchmarkUsage,
       RunBenchmarkCommand},
      {"bench", "benchmarks as ratios against same-run baselines", kBenchUsage, RunBench},
      {"keygen", "a CurveZMQ key pair for remote mode", kKeygenUsage, RunKeygen},
  };
  return *commands;
}

const Command* FindCommand(const std::string& name) {
  for (const Command& command : Commands()) {
    if (command.name == name) return &command;
  }
  return nullptr;
}

}  // namespace cli
}  // namespace demogym

int main(int argc, char** argv) {
  const std::vector<std::string> words(argv + 1, argv + argc);
  return demogym::cli::Main(words);
}
