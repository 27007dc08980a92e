// `demogym rollout`: one episode on a single RemoteEnv with a constant
// action or actions from a CSV file; noise is off unless asked for.
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "cli/cli.h"

namespace demogym {
namespace cli {
namespace {

// Noise options that the rollout switches off unless the user sets them.
const char* const kNoiseOptions[] = {"sensor_noise_deg", "sensor_noise_std",
                                     "actuator_noise_power"};

// True if `value` holds a non-zero number.
bool IsNonZero(const OptionValue& value) {
  if (const double* number = std::get_if<double>(&value)) return *number != 0.0;
  if (const auto* list = std::get_if<std::vector<double>>(&value)) {
    for (double x : *list) {
      if (x != 0.0) return true;
    }
  }
  return false;
}

// The same kind of value as `value`, with every number zero.
OptionValue ZeroLike(const OptionValue& value) {
  if (std::holds_alternative<double>(value)) return 0.0;
  if (const auto* list = std::get_if<std::vector<double>>(&value)) {
    return std::vector<double>(list->size(), 0.0);
  }
  return value;
}

// Reads one action row per line (act_dim comma-separated columns). A first
// line that is not numeric is taken as a header; blank and '#' lines are
// skipped.
Eigen::MatrixXd ReadActionsCsv(const std::string& path, int act_dim) {
  std::ifstream file(path);
  if (!file) {
    throw CliError("cannot read --actions file '" + path + "'; give a CSV file with one row of " +
                   std::to_string(act_dim) + " action value(s) per step");
  }
  std::vector<std::vector<double>> rows;
  std::string line;
  int line_number = 0;
  bool first = true;
  while (std::getline(file, line)) {
    ++line_number;
    const std::size_t start = line.find_first_not_of(" \t\r");
    if (start == std::string::npos || line[start] == '#') continue;
    std::vector<double> row;
    try {
      row = ParseDoubleList(line, path + " line " + std::to_string(line_number));
    } catch (const UsageError& e) {
      if (first) {
        first = false;
        continue;  // a header
      }
      throw CliError(e.what());
    }
    first = false;
    if (static_cast<int>(row.size()) != act_dim) {
      throw CliError(path + " line " + std::to_string(line_number) + " has " +
                     std::to_string(row.size()) + " column(s), the env's " + "action has " +
                     std::to_string(act_dim));
    }
    rows.push_back(std::move(row));
  }
  Eigen::MatrixXd actions(rows.size(), act_dim);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    for (int c = 0; c < act_dim; ++c) actions(r, c) = rows[r][c];
  }
  return actions;
}

std::string Cell(double value) {
  std::ostringstream out;
  out << " " << std::setw(11) << std::setprecision(5) << value;
  return out.str();
}

std::string Cell(const std::string& text) {
  std::ostringstream out;
  out << " " << std::setw(11) << text.substr(0, 11);
  return out.str();
}

}  // namespace

extern const char kRolloutUsage[] =
    "usage: demogym rollout ENV [--initial-state v1,v2,...]\n"
    "           [--constant-action A[,A2...] | --actions FILE.csv]\n"
    "           [--steps N] [--seed S] [--option name=value ...]\n"
    "           [--sensor-noise-deg X] [--actuator-noise-power P] [common flags]\n"
    "\n"
    "Runs one episode; stops early when it terminates or is truncated.\n"
    "  --initial-state    full initial state, state_dim values (default: the\n"
    "                     env's reset start for --seed)\n"
    "  --constant-action  the action of every step (default 0)\n"
    "  --actions FILE     CSV, one row of act_dim values per step (default: none,\n"
    "                     --constant-action)\n"
    "  --steps N          number of steps (default 200)\n"
    "  --seed S           episode seed (default 0)\n"
    "  --option           env option: number, v1,v2 list, true/false or text\n"
    "                     (repeatable; default: the env's, with noise off)\n"
    "  --sensor-noise-deg X, --actuator-noise-power P\n"
    "                     the noise options of those names (default 0: off)\n"
    "  --json             one JSON object: observations (T+1), actions,\n"
    "                     rewards, terminated, truncated (T), final_info\n"
    "                     (default: a table of every 10th step)\n"
    "Common flags (--endpoint, --threads, --timeout, --tries, --curve-*, --json):\n"
    "demogym --help.\n";

int RunRollout(const std::vector<std::string>& argv) {
  std::vector<FlagSpec> flags = SessionFlags();
  flags.push_back({"initial-state", true, false});
  flags.push_back({"constant-action", true, false});
  flags.push_back({"actions", true, false});
  flags.push_back({"steps", true, false});
  flags.push_back({"seed", true, false});
  flags.push_back({"option", true, true});
  flags.push_back({"sensor-noise-deg", true, false});
  flags.push_back({"actuator-noise-power", true, false});
  const Args args(argv, flags);

  // parse and check everything that needs no server
  if (args.positional().empty()) throw UsageError("missing ENV");
  if (args.positional().size() > 1) {
    throw UsageError("unexpected argument '" + args.positional()[1] + "'");
  }
  const std::string env_id = args.positional()[0];
  if (args.Has("constant-action") && args.Has("actions")) {
    throw UsageError("give --constant-action or --actions, not both");
  }
  const int64_t steps = args.GetInt("steps", 200);
  if (steps < 1) throw UsageError("--steps: must be >= 1");
  const uint64_t seed = args.GetUint64("seed", 0);
  const std::vector<double> initial_state = args.GetDoubleList("initial-state");
  const std::vector<double> constant_action = args.Has("constant-action")
                                                  ? args.GetDoubleList("constant-action")
                                                  : std::vector<double>{0.0};
  Options options;
  for (const std::string& assignment : args.GetAll("option")) {
    std::pair<std::string, OptionValue> option = ParseOptionAssignment(assignment);
    options[option.first] = option.second;
  }
  for (const char* shortcut : {"sensor-noise-deg", "actuator-noise-power"}) {
    if (!args.Has(shortcut)) continue;
    std::string name = shortcut;
    for (char& c : name) c = c == '-' ? '_' : c;
    if (options.count(name) > 0) {
      throw UsageError("--" + std::string(shortcut) + " and --option " + name + "=... both given");
    }
    options[name] = args.GetDouble(shortcut, 0.0);
  }

  // noise off unless asked: zero a noise option whose default is not zero,
  // unless the user set any noise option of the same source
  Session session(args);
  Client& client = session.client();
  const EnvList list = client.ListEnvs();
  const bool sensor_set =
      options.count("sensor_noise_deg") > 0 || options.count("sensor_noise_std") > 0;
  for (const EnvSpec& spec : list.envs) {
    if (spec.id != env_id) continue;
    for (const OptionSpec& option : spec.options) {
      for (const char* noise : kNoiseOptions) {
        const bool sensor = option.name.rfind("sensor_", 0) == 0;
        if (option.name == noise && options.count(option.name) == 0 && !(sensor && sensor_set) &&
            IsNonZero(option.default_value)) {
          options[option.name] = ZeroLike(option.default_value);
        }
      }
    }
  }
  RemoteEnv env(&client, env_id, options, seed);
  const int act_dim = env.act_dim();
  const int obs_dim = env.obs_dim();

  // the action schedule, one row per step
  Eigen::MatrixXd actions(steps, act_dim);
  if (args.Has("actions")) {
    const std::string path = *args.Get("actions");
    const Eigen::MatrixXd rows = ReadActionsCsv(path, act_dim);
    if (rows.rows() < steps) {
      throw CliError(path + " has " + std::to_string(rows.rows()) +
                     " action row(s) but --steps is " + std::to_string(steps) + "; give --steps " +
                     std::to_string(rows.rows()) + " or more rows");
    }
    actions = rows.topRows(steps);
  } else if (static_cast<int>(constant_action.size()) == 1) {
    actions.setConstant(constant_action[0]);
  } else if (static_cast<int>(constant_action.size()) == act_dim) {
    for (int64_t t = 0; t < steps; ++t) {
      for (int j = 0; j < act_dim; ++j) actions(t, j) = constant_action[j];
    }
  } else {
    throw UsageError("--constant-action: " + std::to_string(constant_action.size()) + " values, " +
                     env_id + " has act_dim " + std::to_string(act_dim));
  }
  std::optional<Eigen::VectorXd> start;
  if (!initial_state.empty()) {
    if (static_cast<int>(initial_state.size()) != env.spec().state_dim) {
      std::string names;
      for (const std::string& name : env.spec().state_names) {
        names += (names.empty() ? "" : ", ") + name;
      }
      throw UsageError("--initial-state: " + std::to_string(initial_state.size()) + " values, " +
                       env_id + " has state_dim " + std::to_string(env.spec().state_dim) + " (" +
                       names + ")");
    }
    start = Eigen::Map<const Eigen::VectorXd>(initial_state.data(), initial_state.size());
  }

  // the episode
  RemoteEnv::ResetResult first = env.Reset(seed, start);
  Eigen::MatrixXd observations(steps + 1, obs_dim);
  observations.row(0) = first.obs.transpose();
  std::vector<double> rewards;
  std::vector<bool> terminated;
  std::vector<bool> truncated;
  StepInfo final_info = first.info;
  int64_t taken = 0;
  while (taken < steps) {
    const Eigen::VectorXd action = actions.row(taken).transpose();
    RemoteEnv::StepResult result = env.Step(action);
    ++taken;
    observations.row(taken) = result.obs.transpose();
    rewards.push_back(result.reward);
    terminated.push_back(result.terminated);
    truncated.push_back(result.truncated);
    final_info = result.info;
    if (result.terminated || result.truncated) break;
  }
  env.Close();

  if (args.Has("json")) {
    nlohmann::json obs_json = nlohmann::json::array();
    for (int64_t t = 0; t <= taken; ++t) {
      obs_json.push_back(VectorToJson(observations.row(t).transpose()));
    }
    nlohmann::json act_json = nlohmann::json::array();
    for (int64_t t = 0; t < taken; ++t) {
      act_json.push_back(VectorToJson(actions.row(t).transpose()));
    }
    nlohmann::json rewards_json = nlohmann::json::array();
    for (double reward : rewards) rewards_json.push_back(NumberToJson(reward));
    const nlohmann::json out = {
        {"env_id", env_id},
        {"seed", seed},
        {"steps", taken},
        {"observations", obs_json},
        {"actions", act_json},
        {"rewards", rewards_json},
        {"terminated", terminated},
        {"truncated", truncated},
        {"final_info", StepInfoToJson(final_info)},
    };
    std::cout << out.dump() << std::endl;
    return 0;
  }

  // human output: every 10th step and the last one, then a summary
  const BoxSpace& obs_space = env.spec().observation_space;
  const BoxSpace& act_space = env.spec().action_space;
  std::cout << "rollout " << env_id << ", seed " << seed << ", "
            << (session.embedded() ? "embedded server" : session.endpoint()) << "\n";
  std::cout << Cell("step");
  for (int i = 0; i < obs_dim; ++i) {
    std::cout << Cell(i < static_cast<int>(obs_space.names.size()) ? obs_space.names[i]
                                                                   : "obs" + std::to_string(i));
  }
  for (int j = 0; j < act_dim; ++j) {
    std::cout << Cell(j < static_cast<int>(act_space.names.size()) ? act_space.names[j]
                                                                   : "act" + std::to_string(j));
  }
  std::cout << Cell("reward") << "\n";
  for (int64_t t = 0; t <= taken; ++t) {
    if (t % 10 != 0 && t != taken) continue;
    std::cout << Cell(std::to_string(t));
    for (int i = 0; i < obs_dim; ++i) std::cout << Cell(observations(t, i));
    // the action and reward that led to observation t
    for (int j = 0; j < act_dim; ++j) {
      std::cout << (t == 0 ? Cell("") : Cell(actions(t - 1, j)));
    }
    std::cout << (t == 0 ? Cell("") : Cell(rewards[t - 1])) << "\n";
  }
  double total = 0.0;
  for (double reward : rewards) total += reward;
  std::cout << taken << " steps (" << FormatNumber(taken * env.spec().dt) << " s), return "
            << FormatNumber(total) << ", terminated " << (terminated.back() ? "yes" : "no")
            << ", truncated " << (truncated.back() ? "yes" : "no") << ", success "
            << (final_info.has_success ? (final_info.success ? "yes" : "no")
                                       : "n/a (episode not over)")
            << "\n";
  return 0;
}

}  // namespace cli
}  // namespace demogym
