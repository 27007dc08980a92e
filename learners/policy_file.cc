#include "learners/policy_file.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <variant>

#include "core/files.h"
#include "core/status.h"
#include "learners/features.h"
#include "learners/json_file.h"

namespace demogym {
namespace {

using nlohmann::json;

constexpr const char* kFormat = "demogym-mlp-policy";
constexpr int kVersion = 1;
// a policy whose inputs read past observations (docs/design.md §7.4): older
// builds read version 1 only, so they refuse it instead of misreading it
constexpr int kHistoryVersion = 2;

void CheckLayouts(const Policy& policy, const std::string& source) {
  if (policy.observation_layout.size() != static_cast<size_t>(policy.net.num_inputs())) {
    throw InvalidArgument(source + ": 'observation_layout' has " +
                          std::to_string(policy.observation_layout.size()) +
                          " names but the network has " + std::to_string(policy.net.num_inputs()) +
                          " inputs; name every input");
  }
  if (policy.action_layout.size() != static_cast<size_t>(policy.net.num_outputs())) {
    throw InvalidArgument(source + ": 'action_layout' has " +
                          std::to_string(policy.action_layout.size()) +
                          " names but the network has " + std::to_string(policy.net.num_outputs()) +
                          " outputs; name every output");
  }
}

// A version-2 file names its history ("history_steps" = 1 + the largest lag
// of its inputs); a version-1 file reads none.
void CheckHistory(const JsonFieldReader& r, const json& j, int version,
                  const std::vector<std::string>& layout) {
  int steps = 1;
  try {
    steps = FeatureHistorySteps(layout);
  } catch (const Error& e) {
    r.Fail("observation_layout", std::string("is invalid: ") + e.what());
  }
  if (version == kVersion) {
    if (steps > 1 || j.contains("history_steps")) {
      r.Fail("observation_layout",
             "reads past observations (inputs NAME[-k]), which only a version " +
                 std::to_string(kHistoryVersion) + " file with 'history_steps' may carry");
    }
    return;
  }
  const json& recorded = r.Field(j, "history_steps", "history_steps");
  if (!recorded.is_number_integer() || recorded.get<int64_t>() != steps || steps < 2) {
    r.Fail("history_steps", "is " + recorded.dump() + " but the inputs read " +
                                std::to_string(steps) +
                                " observations (1 + their largest lag, at least 2 in a version " +
                                std::to_string(kHistoryVersion) + " file)");
  }
}

}  // namespace

json OptionsToJson(const Options& options) {
  json out = json::object();
  for (const auto& [name, value] : options) {
    std::visit([&, n = name](const auto& v) { out[n] = v; }, value);
  }
  return out;
}

Options OptionsFromJson(const json& j, const std::string& source) {
  if (!j.is_object()) {
    throw InvalidArgument(source + " must be an object of env options, got " +
                          std::string(j.type_name()));
  }
  Options out;
  for (const auto& [name, v] : j.items()) {
    if (v.is_boolean()) {
      out[name] = v.get<bool>();
    } else if (v.is_number()) {
      out[name] = v.get<double>();
    } else if (v.is_string()) {
      out[name] = v.get<std::string>();
    } else if (v.is_array() &&
               std::all_of(v.begin(), v.end(), [](const json& x) { return x.is_number(); })) {
      out[name] = v.get<std::vector<double>>();
    } else {
      throw InvalidArgument(source + ": option '" + name +
                            "' must be a number, a text, a list of numbers or a flag, got " +
                            v.dump());
    }
  }
  return out;
}

Options WithObservationConvention(const Options& recorded, const Options& options,
                                  const std::string& source) {
  Options out = options;
  for (const auto& [name, value] : recorded) {
    const auto given = options.find(name);
    if (given == options.end()) {
      out[name] = value;
    } else if (!(given->second == value)) {
      throw InvalidArgument(source + " was made under " + name + " = " + FormatOptionValue(value) +
                            " (an option that changes what the observation means) but " + name +
                            " = " + FormatOptionValue(given->second) +
                            " is given; drop that option (the recorded value applies) or use "
                            "one made under " +
                            name + " = " + FormatOptionValue(given->second));
    }
  }
  return out;
}

json PolicyToJson(const Policy& policy) {
  if (policy.env_id.empty()) throw InvalidArgument("policy: env_id must not be empty");
  CheckLayouts(policy, "policy");
  std::vector<std::string> activations;
  for (Activation a : policy.net.activations()) activations.push_back(ActivationName(a));
  const int history_steps = FeatureHistorySteps(policy.observation_layout);
  json j;
  j["format"] = kFormat;
  j["version"] = history_steps > 1 ? kHistoryVersion : kVersion;
  j["env_id"] = policy.env_id;
  j["observation_layout"] = policy.observation_layout;
  if (history_steps > 1) j["history_steps"] = history_steps;
  j["action_layout"] = policy.action_layout;
  j["layer_sizes"] = policy.net.layer_sizes();
  j["activations"] = activations;
  j["weights"] = NumbersToJson(policy.net.weights());
  j["input_scaling"] = ScalingToJson(policy.net.input_scaling());
  j["output_scaling"] = ScalingToJson(policy.net.output_scaling());
  if (!policy.observation_options.empty()) {
    j["observation_options"] = OptionsToJson(policy.observation_options);
  }
  if (!policy.training.is_null() && !policy.training.is_object()) {
    throw InvalidArgument("policy: training must be a JSON object (provenance), got " +
                          std::string(policy.training.type_name()));
  }
  j["training"] = policy.training.is_null() ? json::object() : policy.training;
  return j;
}

Policy PolicyFromJson(const json& j, const std::string& source) {
  const JsonFieldReader r(source);
  if (!j.is_object()) throw InvalidArgument(source + ": a policy file must hold a JSON object");
  const std::string format = r.String(r.Field(j, "format", "format"), "format");
  if (format != kFormat) {
    r.Fail("format", "is '" + format + "', expected '" + kFormat + "'");
  }
  const json& version = r.Field(j, "version", "version");
  if (!version.is_number_integer() ||
      (version.get<int64_t>() != kVersion && version.get<int64_t>() != kHistoryVersion)) {
    r.Fail("version", "is " + version.dump() + "; this build reads versions " +
                          std::to_string(kVersion) + " and " + std::to_string(kHistoryVersion));
  }
  const std::vector<int> sizes = r.Ints(r.Field(j, "layer_sizes", "layer_sizes"), "layer_sizes");
  std::vector<Activation> activations;
  {
    const std::vector<std::string> names =
        r.Strings(r.Field(j, "activations", "activations"), "activations");
    for (const std::string& n : names) {
      try {
        activations.push_back(ParseActivation(n));
      } catch (const Error& e) {
        r.Fail("activations", std::string("is invalid: ") + e.what());
      }
    }
  }
  std::unique_ptr<Mlp> net;
  try {
    net = std::make_unique<Mlp>(sizes, activations);
  } catch (const Error& e) {
    r.Fail("layer_sizes", std::string("and 'activations' do not make a network: ") + e.what());
  }
  net->set_weights(r.Doubles(r.Field(j, "weights", "weights"), "weights", net->num_weights()));
  net->set_input_scaling(r.ScalingField(j, "input_scaling", net->num_inputs()));
  net->set_output_scaling(r.ScalingField(j, "output_scaling", net->num_outputs()));

  Policy policy(std::move(*net));
  policy.env_id = r.String(r.Field(j, "env_id", "env_id"), "env_id");
  if (policy.env_id.empty()) r.Fail("env_id", "is empty");
  policy.observation_layout =
      r.Strings(r.Field(j, "observation_layout", "observation_layout"), "observation_layout");
  policy.action_layout = r.Strings(r.Field(j, "action_layout", "action_layout"), "action_layout");
  CheckLayouts(policy, source);
  CheckHistory(r, j, version.get<int>(), policy.observation_layout);
  if (j.contains("observation_options")) {
    policy.observation_options =
        OptionsFromJson(j["observation_options"], source + ": field 'observation_options'");
  }
  if (j.contains("training")) {
    if (!j["training"].is_object()) r.Fail("training", "must be an object");
    policy.training = j["training"];
  }
  return policy;
}

void SavePolicy(const std::string& path, const Policy& policy) {
  WriteFileAtomically(path, PolicyToJson(policy).dump(2) + "\n", "policy file");
}

Policy LoadPolicy(const std::string& path) {
  const json j = ReadJsonFile(path, "policy file", "train one with `demogym train`");
  return PolicyFromJson(j, "policy file '" + path + "'");
}

}  // namespace demogym
