// JSON and text rendering of specs, infos and numbers for the CLI.
#include <cmath>
#include <sstream>
#include <type_traits>
#include <variant>

#include "cli/cli.h"

namespace demogym {
namespace cli {

nlohmann::json NumberToJson(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  return value;
}

nlohmann::json VectorToJson(const Eigen::Ref<const Eigen::VectorXd>& values) {
  nlohmann::json out = nlohmann::json::array();
  for (Eigen::Index i = 0; i < values.size(); ++i) {
    out.push_back(NumberToJson(values[i]));
  }
  return out;
}

nlohmann::json SpaceToJson(const BoxSpace& space) {
  return {
      {"type", "Box"},
      {"dtype", "float64"},
      {"shape", nlohmann::json::array({space.dim()})},
      {"low", VectorToJson(space.low)},
      {"high", VectorToJson(space.high)},
      {"names", space.names},
      {"units", space.units},
  };
}

nlohmann::json OptionValueToJson(const OptionValue& value) {
  return std::visit(
      [](const auto& v) -> nlohmann::json {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, double>) {
          return NumberToJson(v);
        } else if constexpr (std::is_same_v<T, std::vector<double>>) {
          nlohmann::json list = nlohmann::json::array();
          for (double x : v) list.push_back(NumberToJson(x));
          return list;
        } else {
          return v;
        }
      },
      value);
}

nlohmann::json EnvSpecToJson(const EnvSpec& spec) {
  nlohmann::json options = nlohmann::json::array();
  for (const OptionSpec& option : spec.options) {
    options.push_back({{"name", option.name},
                       {"default", OptionValueToJson(option.default_value)},
                       {"description", option.description},
                       {"observation_convention", option.observation_convention}});
  }
  return {
      {"id", spec.id},
      {"description", spec.description},
      {"source", spec.source},
      {"observation_space", SpaceToJson(spec.observation_space)},
      {"action_space", SpaceToJson(spec.action_space)},
      {"dt", spec.dt},
      {"max_episode_steps", spec.max_episode_steps},
      {"state_dim", spec.state_dim},
      {"state_names", spec.state_names},
      {"teachers", spec.teachers},
      {"tasks", spec.tasks},
      {"options", options},
  };
}

nlohmann::json LimitsToJson(const v1::Limits& limits) {
  return {
      {"max_message_bytes", limits.max_message_bytes()},
      {"max_envs_per_client", limits.max_envs_per_client()},
      {"max_batch", limits.max_batch()},
      {"max_clients", limits.max_clients()},
      {"threads", limits.threads()},
      {"idle_expiry_s", limits.idle_expiry_s()},
  };
}

nlohmann::json StepInfoToJson(const StepInfo& info) {
  nlohmann::json out = {
      {"action_clipped", info.action_clipped},
      {"has_success", info.has_success},
      {"autoreset", info.autoreset},
      {"episode_seed", info.episode_seed},
      {"elapsed_steps", info.elapsed_steps},
      {"state", VectorToJson(info.state)},
      {"applied_action", VectorToJson(info.applied_action)},
  };
  // success is only meaningful on an episode's final step
  out["success"] = info.has_success ? nlohmann::json(info.success) : nlohmann::json(nullptr);
  return out;
}

std::string FormatNumber(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  std::ostringstream out;
  out << value;
  return out.str();
}

}  // namespace cli
}  // namespace demogym
