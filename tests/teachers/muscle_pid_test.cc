#include "teachers/muscle_pid.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/status.h"
#include "envs/common/registry.h"
#include "teachers/common/rollout.h"
#include "tests/envs/env_testing.h"

namespace demogym {
namespace {

constexpr double kDeg = M_PI / 180.0;

double Act(Controller* c, double theta, double theta_dot, double theta_ref) {
  Eigen::VectorXd obs(5), action(1);
  obs << theta, theta_dot, 3.0, 3.0, theta_ref;
  c->Act(obs, action);
  return action[0];
}

TEST(MusclePidTest, HandComputedActionsAndAntiWindup) {
  std::unique_ptr<Env> env = BuiltinEnvs().Make("MuscleArmReach-v0", {});
  // kp = 1, ki = 0.5, kd = 0.5, dt = 0.1
  std::unique_ptr<Controller> t = BuiltinTeachers().Make("muscle-pid", *env, {});
  t->Reset(0);
  EXPECT_NEAR(Act(t.get(), 0.1, 0.2, 0.3), 0.2 - 0.1, 1e-12);  // I was 0
  // I = 0.5 * 0.2 * 0.1 = 0.01 now
  EXPECT_NEAR(Act(t.get(), 0.1, 0.0, 0.3), 0.2 + 0.01, 1e-12);
  t->Reset(0);
  EXPECT_NEAR(Act(t.get(), 0.1, 0.0, 0.3), 0.2, 1e-12);  // reset cleared I

  // clamping: a saturated output with the error pushing further does not
  // integrate, so the output leaves saturation as soon as the error flips
  const Options big = {{"kp", 10.0}, {"ki", 5.0}, {"kd", 0.0}};
  std::unique_ptr<Controller> c = BuiltinTeachers().Make("muscle-pid", *env, big);
  c->Reset(0);
  for (int i = 0; i < 50; ++i) EXPECT_EQ(Act(c.get(), 0.0, 0.0, 0.5), 1.0);
  EXPECT_NEAR(Act(c.get(), 0.51, 0.0, 0.5), -0.1, 1e-12);  // I stayed 0

  // back-calculation: I tracks the saturation, bounded by (u - v) / T_t
  Options back = big;
  back["anti_windup"] = std::string("back_calculation");
  back["tracking_time"] = 0.1;
  std::unique_ptr<Controller> b = BuiltinTeachers().Make("muscle-pid", *env, back);
  b->Reset(0);
  for (int i = 0; i < 50; ++i) Act(b.get(), 0.0, 0.0, 0.5);
  // fixed point of I += (ki e + (1 - kp e - I) / T_t) dt: I = 1 - kp e + ki e T_t
  const double v = Act(b.get(), 0.51, 0.0, 0.5);
  EXPECT_NEAR(v, std::max(-1.0, 10 * -0.01 + (1 - 10 * 0.5 + 5 * 0.5 * 0.1)), 1e-6);
  // without anti-windup (plain integration) it would be stuck at +1
  EXPECT_LT(v, 0.0);

  ExpectError(
      [&] {
        BuiltinTeachers().Make("muscle-pid", *env, {{"anti_windup", std::string("none")}});
      },
      ErrorCode::kInvalidArgument, "anti_windup");
}

TEST(MusclePidTest, ReachesAndHoldsPlusMinusThirtyDegrees) {
  for (double noise : {0.0, 0.5}) {
    for (double target : {30.0, -30.0}) {
      SCOPED_TRACE(noise);
      SCOPED_TRACE(target);
      std::unique_ptr<Env> env =
          BuiltinEnvs().Make("MuscleArmReach-v0", {{"sensor_noise_deg", noise}});
      std::unique_ptr<Controller> t = BuiltinTeachers().Make("muscle-pid", *env, {});
      Eigen::VectorXd start = env->FixedInitialState();
      start[4] = target * kDeg;
      const Trajectory traj = RunEpisode(env.get(), t.get(), 7, &start);
      EXPECT_TRUE(traj.success);
      // settles: inside 2 deg for good after at most 6 s
      int settled = traj.steps();
      while (settled > 0 && std::abs(traj.states(settled - 1, 0) - target * kDeg) <= 2 * kDeg) {
        --settled;
      }
      EXPECT_LE(settled, 60);
      double peak = 0;
      for (int k = 0; k <= traj.steps(); ++k) {
        peak = std::max(peak, traj.states(k, 0) / (target * kDeg));
      }
      std::printf("target %+.0f deg, noise %.1f deg: inside 2 deg from %.1f s, peak %.1f %%\n",
                  target, noise, 0.1 * settled, 100 * peak);
    }
  }
}

}  // namespace
}  // namespace demogym
