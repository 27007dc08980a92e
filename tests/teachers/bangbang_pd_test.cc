#include "teachers/bangbang_pd.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/status.h"
#include "envs/common/registry.h"
#include "teachers/common/rollout.h"
#include "tests/teachers/teacher_testing.h"

namespace demogym {
namespace {

TEST(BangBangPdTest, HandComputedActionsInEachRegion) {
  std::unique_ptr<Env> env = BuiltinEnvs().Make("CartPoleSwingUp-v0", {});
  std::unique_ptr<Controller> t = BuiltinTeachers().Make("bangbang-pd", *env, {});
  // linear, right of upright: 40 * 0.1 + 10 * 0.5
  EXPECT_DOUBLE_EQ(Act(t.get(), 3, 1, 0.1, 0.5), 9.0);
  // linear, left of upright (phi = 2 pi - 0.1): -40 * 0.1 + 10 * -0.2
  EXPECT_NEAR(Act(t.get(), 0, 0, 2 * M_PI - 0.1, -0.2), -6.0, 1e-12);
  // the same angle unwrapped negative
  EXPECT_NEAR(Act(t.get(), 0, 0, -0.1, -0.2), -6.0, 1e-12);
  // swing: 1 N along thetadot; sign(0) = +1
  EXPECT_DOUBLE_EQ(Act(t.get(), 0, 0, M_PI, 0.3), 1.0);
  EXPECT_DOUBLE_EQ(Act(t.get(), 0, 0, M_PI, -0.3), -1.0);
  EXPECT_DOUBLE_EQ(Act(t.get(), 0, 0, M_PI, 0.0), 1.0);
  // just outside the 20 deg window
  EXPECT_DOUBLE_EQ(Act(t.get(), 0, 0, 21 * M_PI / 180, -2.0), -1.0);
}

TEST(BangBangPdTest, SwingsUpAndBalancesFromHanging) {
  std::unique_ptr<Env> env = BuiltinEnvs().Make("CartPoleSwingUp-v0", {});
  std::unique_ptr<Controller> t = BuiltinTeachers().Make("bangbang-pd", *env, {});
  const Eigen::VectorXd hanging = Eigen::Vector4d(0, 0, M_PI, 0);
  const Trajectory traj = RunEpisode(env.get(), t.get(), 1, &hanging);
  ASSERT_EQ(traj.steps(), 3000);
  // the pendulum passes through the catch window and stays near upright
  const Eigen::ArrayXd cos_theta = traj.states.col(2).array().cos();
  EXPECT_GT(cos_theta.head(2000).maxCoeff(), 0.99);
  EXPECT_GT(cos_theta.tail(1000).minCoeff(), 0.995);
  EXPECT_LT(traj.states.col(3).tail(1000).cwiseAbs().maxCoeff(), 0.2);
  EXPECT_TRUE(traj.success);
}

// (grid36, other envs, unknown teachers, option types:
// teacher_contract_test.cc)
TEST(BangBangPdTest, RejectsANegativeGain) {
  std::unique_ptr<Env> env = BuiltinEnvs().Make("CartPoleSwingUp-v0", {});
  EXPECT_THROW(BuiltinTeachers().Make("bangbang-pd", *env, {{"kp", -1.0}}), Error);
}

}  // namespace
}  // namespace demogym
