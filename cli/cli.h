// Internals of the `demogym` CLI (docs/design.md §9): argument parsing, the server
// session (embedded or --endpoint), JSON rendering and the subcommands.
#ifndef DEMOGYM_CLI_CLI_H_
#define DEMOGYM_CLI_CLI_H_

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "clients/cpp/client.h"
#include "core/options.h"
#include "envs/common/env.h"
#include "proto/demogym.pb.h"
#include "server/server.h"

namespace demogym {
struct Shard;  // learners/dataset_merge.h
namespace cli {

// Bad usage: exit status 2, the message and the subcommand's usage.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A local failure that is not a server error (exit status 1).
class CliError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// ------------------------------------------------------------- arguments

struct FlagSpec {
  std::string name;  // without the leading "--"
  bool takes_value = true;
  bool repeatable = false;
};

// The flags every subcommand takes: --endpoint, --timeout, --tries,
// --curve-server-key, --curve-secret-key, --json, --help.
std::vector<FlagSpec> CommonFlags();
// The flags of a command that talks to a server (a Session): CommonFlags and
// --threads N, the embedded server's worker threads (default: one per core).
std::vector<FlagSpec> SessionFlags();

// Parsed arguments of one subcommand: `--flag value`, `--flag=value`,
// switches and positional arguments. Unknown flags are a UsageError.
class Args {
 public:
  Args(const std::vector<std::string>& argv, std::vector<FlagSpec> flags);

  bool Has(const std::string& name) const;
  // The flag's value (the last one if repeated).
  std::optional<std::string> Get(const std::string& name) const;
  std::vector<std::string> GetAll(const std::string& name) const;
  // Typed getters; a malformed value is a UsageError naming the flag.
  double GetDouble(const std::string& name, double fallback) const;
  int64_t GetInt(const std::string& name, int64_t fallback) const;
  uint64_t GetUint64(const std::string& name, uint64_t fallback) const;
  // A comma-separated list of numbers.
  std::vector<double> GetDoubleList(const std::string& name) const;
  const std::vector<std::string>& positional() const { return positional_; }

 private:
  std::vector<FlagSpec> flags_;
  std::map<std::string, std::vector<std::string>> values_;
  std::vector<std::string> positional_;
};

// Number parsing that rejects trailing junk; `what` names the flag.
double ParseDouble(const std::string& text, const std::string& what);
std::vector<double> ParseDoubleList(const std::string& text, const std::string& what);
// An option value from text: a number, a comma list of numbers, true/false,
// otherwise text.
OptionValue ParseOptionValue(const std::string& text);
// "name=value" -> (name, value); UsageError otherwise.
std::pair<std::string, OptionValue> ParseOptionAssignment(const std::string& text);

// --------------------------------------------------------------- outputs

// What a command writes at an --out path (docs/design.md §9 "Outputs").
enum class OutputKind {
  kFile,        // a file written atomically (a temporary beside it, renamed over it)
  kKeptFile,    // kFile that is kept: an existing one is replaced only with --force (a policy)
  kDataset,     // a folder swapped into place whole; a non-empty one only with --force
  kFolder,      // a folder the command fills itself (created by it)
  kKeptFolder,  // kFolder; a non-empty one only with --force (an experiment's results)
};

// Checks, before any work, that the output can be written: creates the
// folders it goes into (mkdir -p), checks the receiving folder takes a new
// file (a probe file made and removed), and refuses an existing kept output
// unless --force (UsageError naming the path and --force). Unwritable:
// CliError naming the folder and the reason. `flag` names the path's flag.
void CheckOutput(const Args& args, const std::string& flag, const std::string& path,
                 OutputKind kind);

// --------------------------------------------------------------- session

// The server a subcommand talks to: --endpoint, or an embedded server on
// tcp://127.0.0.1:* (log off) that stops when the session ends.
class Session {
 public:
  explicit Session(const Args& args);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  Client& client() { return *client_; }
  const ClientConfig& client_config() const { return client_config_; }
  const std::string& endpoint() const { return endpoint_; }
  bool embedded() const { return server_ != nullptr; }

 private:
  std::unique_ptr<Server> server_;  // declared first: outlives the client
  std::string endpoint_;
  ClientConfig client_config_;
  std::unique_ptr<Client> client_;
};

// ------------------------------------------------------------------ json

// Finite numbers as numbers, infinities as "inf"/"-inf", NaN as "nan"
// (the Minari convention).
nlohmann::json NumberToJson(double value);
nlohmann::json VectorToJson(const Eigen::Ref<const Eigen::VectorXd>& values);
nlohmann::json SpaceToJson(const BoxSpace& space);
nlohmann::json OptionValueToJson(const OptionValue& value);
nlohmann::json EnvSpecToJson(const EnvSpec& spec);
nlohmann::json LimitsToJson(const v1::Limits& limits);
nlohmann::json StepInfoToJson(const StepInfo& info);
// Compact human rendering of a number ("-inf", "0.01", "20").
std::string FormatNumber(double value);

// ----------------------------------------------------------- subcommands

struct Command {
  std::string name;
  std::string summary;  // one line for the top-level usage
  std::string usage;    // full usage of the subcommand
  int (*run)(const std::vector<std::string>& argv);
};

const std::vector<Command>& Commands();
const Command* FindCommand(const std::string& name);

int RunEnvs(const std::vector<std::string>& argv);
int RunRollout(const std::vector<std::string>& argv);
int RunBench(const std::vector<std::string>& argv);
int RunCollect(const std::vector<std::string>& argv);
int RunEvaluate(const std::vector<std::string>& argv);
int RunTrain(const std::vector<std::string>& argv);
int RunExperimentCommand(const std::vector<std::string>& argv);
int RunSysid(const std::vector<std::string>& argv);
int RunKeygen(const std::vector<std::string>& argv);
int RunDaggerCommand(const std::vector<std::string>& argv);
int RunMerge(const std::vector<std::string>& argv);
int RunBenchmarkCommand(const std::vector<std::string>& argv);

// cmd_merge.cc: --shard I/N over `total` episodes (UsageError naming --shard).
Shard ShardFlag(const Args& args, int total);

// Env options (args.cc) from --option name=value and the noise shortcuts
// (--sensor-noise-deg, --actuator-noise-power, --actuator-noise-hold);
// teacher options from --teacher-option name=value.
Options EnvOptionsFromFlags(const Args& args);
Options TeacherOptionsFromFlags(const Args& args);
// cmd_train.cc: --hidden "5" or "10,5" (UsageError naming --hidden) and a
// comma list of names (--inputs).
std::vector<int> ParseHidden(const std::string& text);
std::vector<std::string> SplitNames(const std::string& text);

extern const char kEnvsUsage[];
extern const char kRolloutUsage[];
extern const char kBenchUsage[];
extern const char kCollectUsage[];
extern const char kEvaluateUsage[];
// Built from the learners' defaults (BcOptions, DaggerSpec).
std::string TrainUsage();
// Lists the registered experiments' names.
std::string ExperimentUsage();
extern const char kSysidUsage[];
extern const char kKeygenUsage[];
std::string DaggerUsage();
extern const char kMergeUsage[];
extern const char kBenchmarkUsage[];

}  // namespace cli
}  // namespace demogym

#endif  // DEMOGYM_CLI_CLI_H_
