// Policy files (docs/design.md §7): a trained Mlp with the env it controls, as JSON
//   {"format": "demogym-mlp-policy", "version": 1,
//    "env_id": "CartPoleSwingUp-v0",
//    "observation_layout": ["x", "xdot", ...],   // one name per network input
//    "action_layout": ["force"],                 // one name per network output
//    "layer_sizes": [4, 5, 1],
//    "activations": ["tansig", "purelin"],
//    "weights": [...],       // flat, layout as documented in learners/mlp.h
//    "input_scaling":  {"kind": "mapminmax", "offset": [...], "scale": [...]},
//    "output_scaling": {"kind": "mapminmax", "offset": [...], "scale": [...]},
//    "observation_options": {"angle_wrap": "pi"},  // optional, see below
//    "history_steps": 3,     // version 2 only, see below
//    "training": {...}}      // free-form provenance object
// observation_options is the observation convention of the training data:
// the env options that change what the observation means (those the env's
// spec marks observation_convention) with their values; absent in files of
// older builds (no record).
// An input k steps back ("theta1[-2]", learners/features.h) makes the policy
// read its episode's past observations: such a file is version 2 and names
// history_steps = 1 + the largest lag (older builds, reading version 1 only,
// refuse it); every other file stays version 1.
// Scalings are y = (x − offset) ⊙ scale (see Scaling). Doubles are written in
// nlohmann's shortest round-trip form, so a saved policy loads bit-exactly.
#ifndef DEMOGYM_LEARNERS_POLICY_FILE_H_
#define DEMOGYM_LEARNERS_POLICY_FILE_H_

#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "core/options.h"
#include "learners/mlp.h"

namespace demogym {

struct Policy {
  explicit Policy(Mlp net_in) : net(std::move(net_in)) {}

  Mlp net;
  std::string env_id;
  std::vector<std::string> observation_layout;  // size net.num_inputs()
  std::vector<std::string> action_layout;       // size net.num_outputs()
  // the observation convention it was trained under; empty: no record
  Options observation_options;
  nlohmann::json training = nlohmann::json::object();
};

// `options` with the recorded observation convention `recorded` applied
// (docs/design.md §7.4): an option of the record that `options` does not set
// is added, one set to the same value is kept, and one set to another value
// throws InvalidArgument naming the option, both values and `source` (e.g.
// "policy file 'p.json'", "the dataset DIR"). An empty record leaves `options` as they are.
Options WithObservationConvention(const Options& recorded, const Options& options,
                                  const std::string& source);

// Env options as JSON ({"name": number | text | [numbers] | flag}) and back;
// OptionsFromJson throws InvalidArgument naming `source` and the option.
nlohmann::json OptionsToJson(const Options& options);
Options OptionsFromJson(const nlohmann::json& json, const std::string& source);

// The policy as a JSON document; throws InvalidArgument when the layouts do
// not match the network's sizes or env_id is empty.
nlohmann::json PolicyToJson(const Policy& policy);
// Parses a policy document; throws InvalidArgument naming the bad field.
// `source` (e.g. the path) prefixes error messages.
Policy PolicyFromJson(const nlohmann::json& json, const std::string& source = "policy");

// Writes the policy to `path` atomically (a sibling temp file, then rename).
// Throws InvalidArgument when the file cannot be written (message names the
// path) or the policy is inconsistent.
void SavePolicy(const std::string& path, const Policy& policy);
// Reads a policy file. Throws NotFound for a missing file, InvalidArgument for
// bad JSON, missing fields, wrong sizes or non-finite numbers.
Policy LoadPolicy(const std::string& path);

}  // namespace demogym

#endif  // DEMOGYM_LEARNERS_POLICY_FILE_H_
