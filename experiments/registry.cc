#include "experiments/registry.h"

#include "core/status.h"

namespace demogym {

void ExperimentRegistry::Add(Experiment experiment) {
  const std::string& name = experiment.name;
  if (name.empty()) throw Internal("an experiment without a name");
  if (FindOrNull(name) != nullptr) throw Internal("experiment '" + name + "' registered twice");
  if (experiment.source.empty() || experiment.steps.empty() || !experiment.pipeline) {
    throw Internal("experiment '" + name + "' needs a source, its steps and a pipeline");
  }
  experiments_.push_back(std::move(experiment));
}

const Experiment* ExperimentRegistry::FindOrNull(const std::string& name) const {
  for (const Experiment& e : experiments_) {
    if (e.name == name) return &e;
  }
  return nullptr;
}

const Experiment& ExperimentRegistry::Find(const std::string& name) const {
  if (const Experiment* e = FindOrNull(name)) return *e;
  std::string known;
  for (const Experiment& e : experiments_) known += (known.empty() ? "" : ", ") + e.name;
  throw NotFound("unknown experiment '" + name + "'; experiments: " + known);
}

}  // namespace demogym
