// `demogym envs`: the envs the server offers, with spaces, options,
// teachers, tasks and the server limits.
#include <algorithm>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "cli/cli.h"

namespace demogym {
namespace cli {
namespace {

std::string JoinOrNone(const std::vector<std::string>& items) {
  if (items.empty()) return "(none)";
  std::string out;
  for (const std::string& item : items) out += (out.empty() ? "" : ", ") + item;
  return out;
}

void PrintSpace(const char* title, const BoxSpace& space, std::ostream& out) {
  out << "  " << title << " (" << space.dim() << "):\n";
  for (int i = 0; i < space.dim(); ++i) {
    const std::string name = i < static_cast<int>(space.names.size()) ? space.names[i] : "?";
    const std::string unit = i < static_cast<int>(space.units.size()) ? space.units[i] : "";
    out << "    " << std::left << std::setw(12) << name << std::setw(10) << ("[" + unit + "]")
        << "[" << FormatNumber(space.low[i]) << ", " << FormatNumber(space.high[i]) << "]\n";
  }
}

void PrintEnv(const EnvSpec& spec, std::ostream& out) {
  out << spec.id;
  if (!spec.description.empty()) out << " - " << spec.description;
  out << "\n";
  if (!spec.source.empty()) out << "  source: " << spec.source << "\n";
  out << "  dt " << FormatNumber(spec.dt) << " s, max_episode_steps " << spec.max_episode_steps
      << ", state_dim " << spec.state_dim;
  if (!spec.state_names.empty()) out << " (" << JoinOrNone(spec.state_names) << ")";
  out << "\n";
  PrintSpace("observation", spec.observation_space, out);
  PrintSpace("action", spec.action_space, out);
  out << "  teachers: " << JoinOrNone(spec.teachers) << "\n";
  out << "  tasks: " << JoinOrNone(spec.tasks) << "\n";
  out << "  options (--option name=value):\n";
  std::size_t width = 0;
  for (const OptionSpec& option : spec.options) {
    width = std::max(width, option.name.size());
  }
  for (const OptionSpec& option : spec.options) {
    std::string line = "    " + option.name + std::string(width - option.name.size(), ' ') + " = " +
                       FormatOptionValue(option.default_value);
    if (!option.description.empty()) {
      line += std::string(line.size() < 40 ? 40 - line.size() : 1, ' ') + option.description;
    }
    out << line << "\n";
  }
  // docs/design.md §7.4: a policy records these and evaluate applies them
  std::vector<std::string> convention;
  for (const OptionSpec& option : spec.options) {
    if (option.observation_convention) convention.push_back(option.name);
  }
  out << "  observation convention (a trained policy records these options and runs under "
         "them): "
      << JoinOrNone(convention) << "\n";
}

}  // namespace

extern const char kEnvsUsage[] =
    "usage: demogym envs [common flags]\n"
    "\n"
    "Lists the environments: spaces (names, units, bounds), dt,\n"
    "max_episode_steps, options with defaults, teachers and tasks, and the\n"
    "server's limits.\n"
    "  --json       one JSON object {\"envs\": [...], \"limits\": {...}} (default:\n"
    "               text)\n"
    "Common flags (--endpoint, --threads, --timeout, --tries, --curve-*, --json):\n"
    "demogym --help.\n";

int RunEnvs(const std::vector<std::string>& argv) {
  const Args args(argv, SessionFlags());
  if (!args.positional().empty()) {
    throw UsageError("unexpected argument '" + args.positional().front() + "'");
  }
  Session session(args);
  const EnvList list = session.client().ListEnvs();

  if (args.Has("json")) {
    nlohmann::json envs = nlohmann::json::array();
    for (const EnvSpec& spec : list.envs) envs.push_back(EnvSpecToJson(spec));
    const nlohmann::json out = {{"envs", envs}, {"limits", LimitsToJson(list.limits)}};
    std::cout << out.dump(2) << std::endl;
    return 0;
  }

  for (const EnvSpec& spec : list.envs) {
    PrintEnv(spec, std::cout);
    std::cout << "\n";
  }
  const v1::Limits& limits = list.limits;
  std::cout << list.envs.size() << " envs on "
            << (session.embedded() ? "an embedded server" : session.endpoint())
            << "; limits: max_message_bytes " << limits.max_message_bytes()
            << ", max_envs_per_client " << limits.max_envs_per_client() << ", max_batch "
            << limits.max_batch() << ", max_clients " << limits.max_clients() << ", threads "
            << limits.threads() << ", idle_expiry_s " << FormatNumber(limits.idle_expiry_s())
            << "\n";
  return 0;
}

}  // namespace cli
}  // namespace demogym
