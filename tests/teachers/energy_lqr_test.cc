#include "teachers/energy_lqr.h"

#include <gtest/gtest.h>

#include <cmath>

#include "envs/common/registry.h"
#include "teachers/common/rollout.h"
#include "tests/teachers/teacher_testing.h"

namespace demogym {
namespace {

TEST(EnergyLqrTest, HandComputedActionsInEachRegion) {
  std::unique_ptr<Env> env = BuiltinEnvs().Make("CartPoleSwingUpHome-v0", {});
  std::unique_ptr<Controller> t = BuiltinTeachers().Make("energy-lqr", *env, {});
  // swing, saturated amplitude (|E - E_ref| >= b); values worked by hand from
  // the formulas of docs/design.md §5 with M = 1, m = 0.1, L = 1, g = 9.81
  EXPECT_NEAR(Act(t.get(), 0, 0, M_PI, 0), 5.0276250000, 1e-6);
  EXPECT_NEAR(Act(t.get(), 0.2, -0.1, 2.0, 1.5), -9.2757105405, 1e-6);
  // swing, proportional amplitude (|E - E_ref| < b)
  EXPECT_NEAR(Act(t.get(), 0.1, 0.2, 1.2, 2.0), -6.2050416730, 1e-6);
  // energy close enough but more than 20 deg from upright: still swinging
  EXPECT_NEAR(Act(t.get(), 0.5, 0.0, 0.6, -2.5), -9.1432461145, 1e-6);
  // catch: F = -K s, K = [-47.8452, -12.6532, -3.16228, -5.82143]
  EXPECT_NEAR(Act(t.get(), 0.1, 0.05, 0.1, 0.2), 7.92246, 1e-3);
  EXPECT_NEAR(Act(t.get(), -0.2, 0.1, 2 * M_PI - 0.05, -0.3), -6.23853, 1e-3);
}

TEST(EnergyLqrTest, SwingsUpBalancesAndParksTheCart) {
  std::unique_ptr<Env> env = BuiltinEnvs().Make("CartPoleSwingUpHome-v0", {});
  std::unique_ptr<Controller> t = BuiltinTeachers().Make("energy-lqr", *env, {});
  const Eigen::VectorXd hanging = Eigen::Vector4d(0, 0, M_PI, 0);
  const Trajectory traj = RunEpisode(env.get(), t.get(), 1, &hanging);
  ASSERT_EQ(traj.steps(), 4000);
  EXPECT_LT(traj.states.col(0).cwiseAbs().maxCoeff(), 2.4);
  EXPECT_GT(traj.states.col(2).array().cos().tail(1000).minCoeff(), 0.999);
  EXPECT_LT(traj.states.col(0).tail(1000).cwiseAbs().maxCoeff(), 0.05);
  EXPECT_TRUE(traj.success);
}

}  // namespace
}  // namespace demogym
