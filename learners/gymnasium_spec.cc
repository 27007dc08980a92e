#include "learners/gymnasium_spec.h"

#include <cmath>

#include "core/status.h"

namespace demogym {
namespace {

void AppendPythonJson(const nlohmann::ordered_json& value, std::string* out) {
  if (value.is_object()) {
    *out += '{';
    const char* separator = "";
    for (const auto& [key, item] : value.items()) {
      *out += separator;
      *out += nlohmann::ordered_json(key).dump(-1, ' ', /*ensure_ascii=*/true);
      *out += ": ";
      AppendPythonJson(item, out);
      separator = ", ";
    }
    *out += '}';
  } else if (value.is_array()) {
    *out += '[';
    const char* separator = "";
    for (const auto& item : value) {
      *out += separator;
      AppendPythonJson(item, out);
      separator = ", ";
    }
    *out += ']';
  } else {
    // numbers print as Python's repr does (shortest round trip, 1.0 for a whole double)
    *out += value.dump(-1, ' ', /*ensure_ascii=*/true);
  }
}

void CheckFinite(const nlohmann::json& value, const std::string& name) {
  if (value.is_number_float() && !std::isfinite(value.get<double>())) {
    throw InvalidArgument("env option " + name +
                          " is not a finite number: Gymnasium's EnvSpec JSON cannot hold it");
  }
  if (value.is_array()) {
    for (const auto& item : value) CheckFinite(item, name);
  }
}

}  // namespace

std::string PythonJsonDumps(const nlohmann::ordered_json& value) {
  std::string out;
  AppendPythonJson(value, &out);
  return out;
}

std::string GymnasiumEnvSpecJson(const std::string& env_id, const nlohmann::json& options,
                                 int max_episode_steps) {
  if (!options.is_object()) {
    throw InvalidArgument("the env options of " + env_id + " must be a JSON object, got " +
                          options.dump());
  }
  nlohmann::ordered_json kwargs = {{"env_id", env_id}};
  for (const auto& [name, value] : options.items()) {
    CheckFinite(value, name);
    kwargs[name] = value;
  }
  // EnvSpec's dataclass fields in their order, less namespace, name and version (to_json)
  nlohmann::ordered_json spec;
  spec["id"] = "demogym/" + env_id;
  spec["entry_point"] = kGymnasiumEntryPoint;
  spec["reward_threshold"] = nullptr;
  spec["nondeterministic"] = false;
  spec["max_episode_steps"] = max_episode_steps > 0 ? nlohmann::ordered_json(max_episode_steps)
                                                    : nlohmann::ordered_json(nullptr);
  spec["order_enforce"] = true;
  spec["disable_env_checker"] = false;
  spec["kwargs"] = std::move(kwargs);
  spec["additional_wrappers"] = nlohmann::ordered_json::array();
  spec["vector_entry_point"] = kGymnasiumVectorEntryPoint;
  return PythonJsonDumps(spec);
}

}  // namespace demogym
