// The experiment registry: name -> record. The built-in experiments are
// added one line each in experiments/register_experiments.cc.
#ifndef DEMOGYM_EXPERIMENTS_REGISTRY_H_
#define DEMOGYM_EXPERIMENTS_REGISTRY_H_

#include <string>
#include <vector>

#include "experiments/experiment.h"

namespace demogym {

class ExperimentRegistry {
 public:
  // Registers an experiment. Throws Internal on a duplicate name or a record
  // without a name, source, steps or pipeline.
  void Add(Experiment experiment);

  // nullptr for an unknown name.
  const Experiment* FindOrNull(const std::string& name) const;
  // NotFound listing the known names for an unknown one.
  const Experiment& Find(const std::string& name) const;

  // In registration order (the order of `demogym experiment --list`).
  const std::vector<Experiment>& experiments() const { return experiments_; }

 private:
  std::vector<Experiment> experiments_;
};

// All built-in experiments (defined in experiments/register_experiments.cc).
const ExperimentRegistry& BuiltinExperiments();

}  // namespace demogym

#endif  // DEMOGYM_EXPERIMENTS_REGISTRY_H_
