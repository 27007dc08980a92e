// The env registry: id -> factory. Built-in envs are added by one line each
// in envs/register_envs.cc.
#ifndef DEMOGYM_ENVS_COMMON_REGISTRY_H_
#define DEMOGYM_ENVS_COMMON_REGISTRY_H_

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/options.h"
#include "envs/common/env.h"

namespace demogym {

using EnvFactory = std::function<std::unique_ptr<Env>(const Options&)>;

class EnvRegistry {
 public:
  // Registers `id`; its default spec is taken from an env made with no
  // options. Throws Internal on a duplicate id.
  void Add(const std::string& id, EnvFactory factory);

  // Makes an env; NotFound for an unknown id (the message lists known ids),
  // InvalidArgument for bad options.
  std::unique_ptr<Env> Make(const std::string& id, const Options& options) const;

  const EnvSpec* FindSpec(const std::string& id) const;
  const std::vector<EnvSpec>& specs() const { return specs_; }

 private:
  std::vector<std::string> ids_;
  std::vector<EnvFactory> factories_;
  std::vector<EnvSpec> specs_;
};

// All built-in envs (defined in envs/register_envs.cc).
const EnvRegistry& BuiltinEnvs();

}  // namespace demogym

#endif  // DEMOGYM_ENVS_COMMON_REGISTRY_H_
