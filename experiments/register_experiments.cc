// The built-in experiments: one registration line each, in the order of
// `demogym experiment --list`.
#include "experiments/builtin_experiments.h"
#include "experiments/registry.h"

namespace demogym {

const ExperimentRegistry& BuiltinExperiments() {
  static const ExperimentRegistry* registry = [] {
    auto* r = new ExperimentRegistry();
    r->Add(CartPoleT1E1());
    r->Add(CartPoleT1E2());
    r->Add(CartPoleT1E3());
    r->Add(CartPoleT2Fixed5());
    r->Add(CartPoleT2Rand5());
    r->Add(CartPoleT2Rand10());
    r->Add(CartPoleT2Rand10Ts01());
    r->Add(CartPoleT2Rand10Ts002());
    r->Add(FurutaBc());
    r->Add(MuscleBc());
    r->Add(SysidFurutaNnarmax());
    r->Add(SysidMuscle());
    r->Add(SysidFlexArm());
    r->Add(CartPoleT2Dagger());
    r->Add(FurutaDagger());
    r->Add(FlexArmBc());
    r->Add(FlexArmDagger());
    return r;
  }();
  return *registry;
}

}  // namespace demogym
