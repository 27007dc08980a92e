// Gymnasium's EnvSpec of a demogym env as Minari's metadata.json holds it
// (docs/design.md §6): the string gymnasium.envs.registration.EnvSpec.to_json()
// gives for demogym/<EnvId> made with the env options, field for field and
// byte for byte, so that Minari's recover_environment() can do
// gymnasium.make(EnvSpec.from_json(...)) after `import demogym`.
#ifndef DEMOGYM_LEARNERS_GYMNASIUM_SPEC_H_
#define DEMOGYM_LEARNERS_GYMNASIUM_SPEC_H_

#include <nlohmann/json.hpp>
#include <string>

namespace demogym {

// The entry points `import demogym` registers (clients/python/demogym/registration.py).
inline constexpr const char* kGymnasiumEntryPoint = "demogym.envs:RemoteEnv";
inline constexpr const char* kGymnasiumVectorEntryPoint = "demogym.envs:RemoteVectorEnv";

// EnvSpec.to_json() of id "demogym/<env_id>" with kwargs {"env_id": env_id,
// options...} (options: a JSON object of the env options, in its order) and
// max_episode_steps (null when <= 0): Python's json.dumps layout (", " and
// ": " separators, ASCII only). Throws InvalidArgument when options is not
// an object or holds a number JSON cannot carry (NaN, infinity).
std::string GymnasiumEnvSpecJson(const std::string& env_id, const nlohmann::json& options,
                                 int max_episode_steps);

// The same layout for any JSON value (what Python's json.dumps prints).
std::string PythonJsonDumps(const nlohmann::ordered_json& value);

}  // namespace demogym

#endif  // DEMOGYM_LEARNERS_GYMNASIUM_SPEC_H_
