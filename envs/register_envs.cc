// The built-in envs: one registration line each.
#include "envs/cartpole.h"
#include "envs/common/registry.h"
#include "envs/flexarm.h"
#include "envs/furuta.h"
#include "envs/muscle_arm.h"

namespace demogym {

const EnvRegistry& BuiltinEnvs() {
  static const EnvRegistry* registry = [] {
    auto* r = new EnvRegistry();
    r->Add("CartPoleSwingUp-v0", &MakeCartPoleSwingUp);
    r->Add("CartPoleSwingUpHome-v0", &MakeCartPoleSwingUpHome);
    r->Add("FurutaSwingUp-v0", &MakeFurutaSwingUp);
    r->Add("MuscleArmReach-v0", &MakeMuscleArmReach);
    r->Add("FlexArm-v0", &MakeFlexArm);
    return r;
  }();
  return *registry;
}

}  // namespace demogym
