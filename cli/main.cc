// `demogym`: the command-line client (docs/design.md §9). Exit status 0 on success,
// 2 on bad usage (a local one, an env/teacher option the server refused, or an
// env id, teacher id or experiment name that does not exist), 1 on failure.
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
  const ClientConfig defaults;
  std::string out =
      "usage: demogym COMMAND [ARGS] [common flags]\n"
      "       demogym help COMMAND    (the same as demogym COMMAND --help)\n"
      "       demogym --version\n"
      "\n"
      "commands:\n";
  for (const Command& command : Commands()) {
    out += "  " + command.name +
           std::string(command.name.size() < 12 ? 12 - command.name.size() : 1, ' ') +
           command.summary + "\n";
  }
  out +=
      "\n"
      "common flags (every command that talks to a server; train, sysid and merge\n"
      "run locally and take --json and --help only):\n"
      "  --endpoint E[,E2...]  a running demogym-server, e.g. tcp://127.0.0.1:5555;\n"
      "                        several: the work is spread over them (default: an\n"
      "                        embedded server in-process on tcp://127.0.0.1:*)\n"
      "  --threads N           the embedded server's worker threads (default: one per\n"
      "                        core; no effect with --endpoint, where the server's own\n"
      "                        --threads counts)\n"
      "  --timeout S           seconds to wait for the reply of one try (default " +
      FormatNumber(defaults.timeout_s) +
      ")\n"
      "  --tries N             tries of a request before giving up; each retry reopens\n"
      "                        the socket and resends the same request (default " +
      std::to_string(defaults.max_tries) +
      ")\n"
      "  --curve-server-key FILE, --curve-secret-key FILE\n"
      "                        CurveZMQ to a server started with --curve-secret-key:\n"
      "                        the server's .key.pub and this client's .key (demogym\n"
      "                        keygen); with --endpoint (default: plain TCP)\n"
      "  --json                one JSON object on stdout (default: text); progress and\n"
      "                        errors go to stderr\n"
      "  --help, -h            the command's flags and their defaults\n"
      "\n"
      "Exit status: 0 success, 2 bad usage (the message, then where the help is),\n"
      "1 failure.\n";
  return out;
}

// "see 'demogym CMD --help'", the line after a usage error's message.
std::string SeeHelp(const std::string& command) {
  return "see '" + std::string(kProgram) + (command.empty() ? "" : " " + command) + " --help'\n";
}

// The project version (CMake's project(VERSION)) and the protocol version,
// the latter from the Pong of a server run in-process (docs/design.md §2).
std::string VersionText() {
  ServerConfig config;
  config.log = false;
  Server server(config, BuiltinEnvs());
  server.StartDirect();
  v1::Request ping;
  ping.set_request_id(1);
  ping.mutable_ping();
  const std::vector<std::string> replies = server.HandleDirect("version", ping.SerializeAsString());
  v1::Reply reply;
  if (replies.empty() || !reply.ParseFromString(replies[0]) || !reply.has_pong()) {
    throw Internal("the in-process server gave no Pong");
  }
  return std::string(kProgram) + " " + DEMOGYM_VERSION + " (protocol version " +
         std::to_string(reply.pong().protocol_version()) + ", " + reply.pong().server() + ")\n";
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

// An env id, teacher id or experiment name the user gave that does not
// exist (NOT_FOUND from the server or the registries): bad usage too.
bool IsUnknownNameError(const Error& e) {
  if (e.code() != ErrorCode::kNotFound) return false;
  const std::string message = e.what();
  for (const char* prefix : {"unknown env id", "unknown teacher", "unknown experiment",
                             "the server does not list env"}) {
    if (message.find(prefix) != std::string::npos) return true;
  }
  return false;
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
  if (name == "--version") {
    std::cout << VersionText();
    return 0;
  }
  if (name == "--help" || name == "-h" || (name == "help" && words.size() == 1)) {
    std::cout << TopLevelUsage();
    return 0;
  }
  if (name == "help") {
    // demogym help CMD: exactly demogym CMD --help
    const Command* command = FindCommand(words[1]);
    if (command == nullptr || words.size() > 2) {
      std::cerr << kProgram << " help: "
                << (command == nullptr ? "unknown command '" + words[1] + "'"
                                       : std::string("takes one COMMAND"))
                << "\n"
                << SeeHelp("");
      return 2;
    }
    std::cout << command->usage;
    return 0;
  }
  const Command* command = FindCommand(name);
  if (command == nullptr) {
    std::cerr << kProgram << ": unknown command '" << name << "'\n" << SeeHelp("");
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
    std::cerr << kProgram << " " << name << ": " << e.what() << "\n" << SeeHelp(name);
    return 2;
  } catch (const TimeoutError& e) {
    return Fail(argv, "", e.what());
  } catch (const Error& e) {
    if (IsOptionError(e) || IsUnknownNameError(e)) {
      Fail(argv, ErrorCodeName(e.code()), e.what());
      std::cerr << SeeHelp(name);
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
      {"train", "behavioural cloning of a dataset into a policy (LM)", TrainUsage(), RunTrain},
      {"evaluate", "score a policy or teacher with grid36 or random:N,SEED", kEvaluateUsage,
       RunEvaluate},
      {"dagger", "DAgger: the pupil in the loop, teacher labels, aggregate, retrain", DaggerUsage(),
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
