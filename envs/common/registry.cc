#include "envs/common/registry.h"

#include "core/status.h"

namespace demogym {

void EnvRegistry::Add(const std::string& id, EnvFactory factory) {
  if (FindSpec(id) != nullptr) throw Internal("env '" + id + "' registered twice");
  std::unique_ptr<Env> env = factory(Options());
  env->PublishExecutionGrid();
  if (env->spec().id != id) throw Internal("env '" + id + "' reports id " + env->spec().id);
  ids_.push_back(id);
  specs_.push_back(env->spec());
  factories_.push_back(std::move(factory));
}

const EnvSpec* EnvRegistry::FindSpec(const std::string& id) const {
  for (size_t i = 0; i < ids_.size(); ++i) {
    if (ids_[i] == id) return &specs_[i];
  }
  return nullptr;
}

std::unique_ptr<Env> EnvRegistry::Make(const std::string& id, const Options& options) const {
  for (size_t i = 0; i < ids_.size(); ++i) {
    if (ids_[i] == id) {
      std::unique_ptr<Env> env = factories_[i](options);
      env->PublishExecutionGrid();
      return env;
    }
  }
  std::string known;
  for (const std::string& k : ids_) known += (known.empty() ? "" : ", ") + k;
  throw NotFound("unknown env id '" + id + "'; known envs: " + known +
                 " (demogym envs lists them)");
}

}  // namespace demogym
