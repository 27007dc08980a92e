// flex-lqg (teachers/flex_lqg.h) on FlexArm-v0's task reach: its Riccati
// designs, its reaches against the success bounds, and the vibration it
// leaves against the LQR on the hub angles alone.
#include "teachers/flex_lqg.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/trajectory.h"
#include "envs/common/registry.h"
#include "envs/flexarm.h"
#include "teachers/common/rollout.h"
#include "teachers/common/teacher.h"
#include "tests/envs/env_testing.h"

namespace demogym {
namespace {

constexpr double kDeg = M_PI / 180;

struct ReachMetrics {
  double mean_err[2], std_err[2], rate_rms[2], accel_rms[2], peak_u[2], peak_theta2;
  bool success;
};

// One reach to (t1, t2) [deg] from rest at 0, with the env's default noise.
ReachMetrics Reach(double t1, double t2, const Options& teacher_options, uint64_t seed = 5,
                   Options env_options = {}) {
  env_options["task"] = std::string("reach");
  std::unique_ptr<Env> env = BuiltinEnvs().Make("FlexArm-v0", env_options);
  std::unique_ptr<Controller> c = BuiltinTeachers().Make("flex-lqg", *env, teacher_options);
  Eigen::VectorXd start = env->FixedInitialState();
  const int n = (static_cast<int>(start.size()) - 2) / 2;
  start[2 * n] = t1 * kDeg;
  start[2 * n + 1] = t2 * kDeg;
  const Trajectory t = RunEpisode(env.get(), c.get(), seed, &start);
  const auto* arm = dynamic_cast<const FlexArmEnv*>(env.get());
  const int hubs[2] = {0, arm->params().theta2_index()};
  ReachMetrics m;
  const int rows = 100;
  for (int k = 0; k < 2; ++k) {
    const Eigen::ArrayXd e =
        (t.states.col(hubs[k]).tail(rows) - t.states.col(2 * n + k).tail(rows)).array();
    m.mean_err[k] = e.mean() / kDeg;
    m.std_err[k] = std::sqrt((e - e.mean()).square().mean()) / kDeg;
    m.rate_rms[k] = std::sqrt(t.states.col(n + hubs[k]).tail(rows).array().square().mean()) / kDeg;
    m.accel_rms[k] = arm->FinalTipAccelerationRms(rows)[k];
    m.peak_u[k] = t.actions.col(k).cwiseAbs().maxCoeff();
  }
  m.peak_theta2 = t.states.col(hubs[1]).cwiseAbs().maxCoeff() / kDeg;
  m.success = t.success;
  return m;
}

void Print(const char* label, const ReachMetrics& m) {
  std::printf(
      "%s: err %.3f %.3f deg, std %.3f %.3f deg, rate %.3f %.3f deg/s, accel %.4f %.4f m/s^2, "
      "|u| %.2f %.2f V, |theta2| %.1f deg, %s\n",
      label, m.mean_err[0], m.mean_err[1], m.std_err[0], m.std_err[1], m.rate_rms[0], m.rate_rms[1],
      m.accel_rms[0], m.accel_rms[1], m.peak_u[0], m.peak_u[1], m.peak_theta2,
      m.success ? "success" : "fail");
}

const Options kLqg = {};
const Options kHub = {{"feedback", std::string("hub")}};

// The env's success bounds (envs/flexarm.h, task reach) with a margin of 2:
// the teacher solves the corners and an inner target of grid36 with half of
// each bound to spare, under the env's encoder and accelerometer noise.
TEST(FlexLqgTest, ReachesGridCornersWithinHalfTheSuccessBounds) {
  for (const auto& [t1, t2] : std::vector<std::pair<double, double>>{
           {25, 50}, {25, -50}, {-25, 50}, {-25, -50}, {5, -10}}) {
    SCOPED_TRACE(std::to_string(t1) + ", " + std::to_string(t2));
    const ReachMetrics m = Reach(t1, t2, kLqg);
    Print("flex-lqg", m);
    EXPECT_TRUE(m.success);
    for (int k = 0; k < 2; ++k) {
      EXPECT_LE(std::abs(m.mean_err[k]), 0.5);  // bound 1 deg
      EXPECT_LE(m.std_err[k], 0.25);            // bound 0.5 deg
      EXPECT_LE(m.rate_rms[k], 1.0);            // bound 2 deg/s
      EXPECT_LE(m.accel_rms[k], 0.1);           // bound 0.2 m/s^2
      EXPECT_LE(m.peak_u[k], 5.0);
    }
    // the stop (90 deg) is never approached
    EXPECT_LE(m.peak_theta2, std::abs(t2) + 10);
  }
}

// True tip acceleration RMS [m/s^2] over [t0, t0 + 1 s] of a reach to (25, 50) deg:
// the episode is cut at t0 + 1 s so that the env's last-second RMS is that window.
Eigen::Vector2d TipRmsInSecond(const Options& teacher_options, int t0) {
  std::unique_ptr<Env> env = BuiltinEnvs().Make(
      "FlexArm-v0", {{"task", std::string("reach")}, {"max_episode_steps", 100.0 * (t0 + 1)}});
  std::unique_ptr<Controller> c = BuiltinTeachers().Make("flex-lqg", *env, teacher_options);
  Eigen::VectorXd start = env->FixedInitialState();
  const int n = (static_cast<int>(start.size()) - 2) / 2;
  start[2 * n] = 25 * kDeg;
  start[2 * n + 1] = 50 * kDeg;
  RunEpisode(env.get(), c.get(), 5, &start);
  return dynamic_cast<const FlexArmEnv*>(env.get())->FinalTipAccelerationRms(100);
}

// The accelerometers and the tip terms of the cost damp the links: a second
// after the move starts the tips are far quieter than under the LQR on the
// hub angles alone (feedback = hub).
TEST(FlexLqgTest, QuieterTipsThanTheLqrOnTheHubAnglesAlone) {
  for (int t0 : {1, 2}) {
    const Eigen::Vector2d lqg = TipRmsInSecond(kLqg, t0), hub = TipRmsInSecond(kHub, t0);
    std::printf("tip RMS over [%d, %d] s: flex-lqg %.4f %.4f, hub %.4f %.4f m/s^2\n", t0, t0 + 1,
                lqg[0], lqg[1], hub[0], hub[1]);
    EXPECT_LT(lqg.maxCoeff(), 0.3 * hub.maxCoeff()) << t0;
  }
}

// The final second (the success window) is set by the sensor noise fed back,
// mostly the encoder's quantisation (docs/decisions.md "FlexArm reach:
// vibration in the settled phase"); flex-lqg's settled phase, a filter of
// lower bandwidth once the hubs are near their targets, makes it at least 3x
// quieter than the one-phase LQR on the hub angles alone, summed over a few
// grid36 targets, and quieter on each. Without the settled phase
// (settle_error_deg = 0) it is not (0.8-2.5x on these targets).
TEST(FlexLqgTest, SettledPhaseQuietsTheFinalSecondThreeFoldBelowTheHubLqr) {
  const std::vector<std::pair<double, double>> targets = {
      {25, 50}, {-25, -10}, {5, -10}, {-15, 30}};
  const Options one_phase = {{"settle_error_deg", 0.0}};
  Eigen::Vector2d lqg_sum = Eigen::Vector2d::Zero(), hub_sum = lqg_sum, one_sum = lqg_sum;
  for (const auto& [t1, t2] : targets) {
    SCOPED_TRACE(std::to_string(t1) + ", " + std::to_string(t2));
    const ReachMetrics lqg = Reach(t1, t2, kLqg), hub = Reach(t1, t2, kHub),
                       one = Reach(t1, t2, one_phase);
    std::printf(
        "(%g, %g) deg: final-second tip RMS flex-lqg %.4f %.4f, one phase %.4f %.4f, "
        "hub %.4f %.4f m/s^2\n",
        t1, t2, lqg.accel_rms[0], lqg.accel_rms[1], one.accel_rms[0], one.accel_rms[1],
        hub.accel_rms[0], hub.accel_rms[1]);
    EXPECT_TRUE(lqg.success);
    for (int k = 0; k < 2; ++k) {
      EXPECT_LT(lqg.accel_rms[k], 0.5 * hub.accel_rms[k]) << "a" << k + 1;
      lqg_sum[k] += lqg.accel_rms[k];
      hub_sum[k] += hub.accel_rms[k];
      one_sum[k] += one.accel_rms[k];
    }
  }
  for (int k = 0; k < 2; ++k) {
    EXPECT_LT(3 * lqg_sum[k], hub_sum[k]) << "a" << k + 1;
    // the settled phase is what does it: one phase is not 3x below the hub LQR
    EXPECT_GT(3 * one_sum[k], hub_sum[k]) << "a" << k + 1;
  }
}

// feedback = zv, the input-shaped PD: the ZV-shaped minimum-jerk move, the
// rigid-arm feedforward and a low-gain PD on filtered hub rates reach and hold
// with quiet tips; with the rate low-passes at 10 Hz instead of 3 the sampled
// hub-1 rotor mode is no longer attenuated and the loop goes unstable
// (docs/decisions.md "FlexArm reach: vibration in the settled phase").
TEST(FlexLqgTest, InputShapedPdReachesQuietlyAndNeedsItsRateFilter) {
  const Options zv = {{"feedback", std::string("zv")}};
  for (const auto& [t1, t2] : std::vector<std::pair<double, double>>{{25, 50}, {-5, 10}}) {
    SCOPED_TRACE(std::to_string(t1) + ", " + std::to_string(t2));
    const ReachMetrics m = Reach(t1, t2, zv);
    Print("flex-lqg feedback=zv", m);
    EXPECT_TRUE(m.success);
    EXPECT_LE(std::abs(m.mean_err[0]), 0.5);
    EXPECT_LE(std::abs(m.mean_err[1]), 0.5);
    EXPECT_LT(m.accel_rms[0], 0.02);
    EXPECT_LT(m.accel_rms[1], 0.02);
  }
  const ReachMetrics fast =
      Reach(25, 50, {{"feedback", std::string("zv")}, {"zv_rate_filter_hz", 10.0}});
  Print("zv, rate filter 10 Hz", fast);
  EXPECT_FALSE(fast.success);
  EXPECT_GT(fast.rate_rms[0], 10.0);
}

TEST(FlexLqgTest, RefusesTheExciteTaskAndBadOptions) {
  std::unique_ptr<Env> excite = BuiltinEnvs().Make("FlexArm-v0", {});
  ExpectError([&] { BuiltinTeachers().Make("flex-lqg", *excite, {}); }, ErrorCode::kInvalidArgument,
              "option task=reach");
  std::unique_ptr<Env> reach = BuiltinEnvs().Make("FlexArm-v0", {{"task", std::string("reach")}});
  ExpectError(
      [&] {
        BuiltinTeachers().Make("flex-lqg", *reach, {{"feedback", std::string("pd")}});
      },
      ErrorCode::kInvalidArgument, "feedback");
  ExpectError(
      [&] {
        BuiltinTeachers().Make("flex-lqg", *reach, {{"angle_tol_deg", 0.0}});
      },
      ErrorCode::kInvalidArgument, "angle_tol_deg");
}

// Without scheduling (one design at theta2 = 0) the reach to 50 deg lands as
// well as the scheduled one: the linearisation hardly drifts over the task's
// range (docs/decisions.md "FlexArm reach").
TEST(FlexLqgTest, ScheduledAndUnscheduledBothLandAt50Degrees) {
  const ReachMetrics one = Reach(25, 50, {{"schedule_step_deg", 0.0}});
  const ReachMetrics scheduled = Reach(25, 50, kLqg);
  Print("one design", one);
  Print("scheduled", scheduled);
  EXPECT_TRUE(one.success);
  EXPECT_TRUE(scheduled.success);
  EXPECT_LE(std::abs(one.mean_err[1]), 0.5);
  EXPECT_LE(std::abs(scheduled.mean_err[1]), 0.5);
}

}  // namespace
}  // namespace demogym
