// The built-in experiments, each defined in its own file (a family sharing
// one recipe in one file); experiments/register_experiments.cc registers
// them one line each.
#ifndef DEMOGYM_EXPERIMENTS_BUILTIN_EXPERIMENTS_H_
#define DEMOGYM_EXPERIMENTS_BUILTIN_EXPERIMENTS_H_

#include <string>
#include <vector>

#include "experiments/experiment.h"

namespace demogym {

// experiments/cartpole.cc: seed 001's tables 5.2 and 5.3
Experiment CartPoleT1E1();
Experiment CartPoleT1E2();
Experiment CartPoleT1E3();
Experiment CartPoleT2Fixed5();
Experiment CartPoleT2Rand5();
Experiment CartPoleT2Rand10();
Experiment CartPoleT2Rand10Ts01();   // the disturbance's sample time 0.1 s
Experiment CartPoleT2Rand10Ts002();  // and 0.02 s (docs/design.md §8)
// experiments/furuta_bc.cc: imitation on the Furuta pendulum
Experiment FurutaBc();
// experiments/muscle_bc.cc: imitation on the muscle arm
Experiment MuscleBc();
// experiments/sysid_furuta_nnarmax.cc, sysid_muscle.cc: identification; sysid_flexarm.cc: the
// flexible arm's models
Experiment SysidFurutaNnarmax();
Experiment SysidMuscle();
Experiment SysidFlexArm();
// experiments/cartpole_dagger.cc, furuta_dagger.cc: DAgger
Experiment CartPoleT2Dagger();
Experiment FurutaDagger();
// experiments/flexarm_imitation.cc: imitation of flex-lqg on FlexArm-v0's task reach
Experiment FlexArmBc();
Experiment FlexArmDagger();
// their inputs: the env's filter estimate (option observe_estimate) and the targets
std::vector<std::string> FlexArmEstimateInputs();

}  // namespace demogym

#endif  // DEMOGYM_EXPERIMENTS_BUILTIN_EXPERIMENTS_H_
