// flex-lqg (teachers/flex_lqg.h) on FlexArm-v0's task reach: its Riccati
// designs, its reaches against the success bounds, and the vibration it
// leaves against the LQR on the hub angles alone.
#include "teachers/flex_lqg.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "core/trajectory.h"
#include "envs/common/registry.h"
#include "envs/flexarm.h"
#include "teachers/common/rollout.h"
#include "teachers/common/teacher.h"

namespace demogym {
namespace {

constexpr double kDeg = M_PI / 180;

struct ReachMetrics {
  double mean_err[2], std_err[2], rate_rms[2], accel_rms[2], peak_u[2], peak_theta2;
  bool success;
};

// One reach to (t1, t2) [deg] from rest at 0, with the env's default noise.
ReachMetrics Reach(double t1, double t2, const Options& teacher_options, uint64_t seed = 5) {
  std::unique_ptr<Env> env = BuiltinEnvs().Make("FlexArm-v0", {{"task", std::string("reach")}});
  std::unique_ptr<Controller> c = BuiltinTeachers().Make("flex-lqg", *env, teacher_options);
  Eigen::VectorXd start = env->FixedInitialState();
  const int n = (static_cast<int>(start.size()) - 2) / 2;
  start[2 * n] = t1 * kDeg;
  start[2 * n + 1] = t2 * kDeg;
  const Trajectory t = RunEpisode(env.get(), c.get(), seed, &start);
  const auto* arm = dynamic_cast<const FlexArmEnv*>(env.get());
  const int hubs[2] = {0, arm->params().theta2_index()};
  ReachMetrics m;
  const int rows = 100, first = static_cast<int>(t.states.rows()) - rows;
  for (int k = 0; k < 2; ++k) {
    const Eigen::ArrayXd e =
        (t.states.col(hubs[k]).tail(rows) - t.states.col(2 * n + k).tail(rows)).array();
    m.mean_err[k] = e.mean() / kDeg;
    m.std_err[k] = std::sqrt((e - e.mean()).square().mean()) / kDeg;
    m.rate_rms[k] =
        std::sqrt(t.states.col(n + hubs[k]).tail(rows).array().square().mean()) / kDeg;
    m.accel_rms[k] = arm->FinalTipAccelerationRms(rows)[k];
    m.peak_u[k] = t.actions.col(k).cwiseAbs().maxCoeff();
  }
  (void)first;
  if (std::getenv("FLEX_SECONDS")) {
    for (int sec = 0; sec < 6; ++sec) {
      const Eigen::MatrixXd a = t.observations.block(1 + 100 * sec, 4, 100, 2);
      const Eigen::MatrixXd u = t.actions.block(100 * sec, 0, 100, 2);
      std::printf("  second %d: obs accel RMS %.4f %.4f, u RMS %.3f %.3f\n", sec,
                  std::sqrt(a.col(0).squaredNorm() / 100), std::sqrt(a.col(1).squaredNorm() / 100),
                  std::sqrt(u.col(0).squaredNorm() / 100), std::sqrt(u.col(1).squaredNorm() / 100));
    }
  }
  m.peak_theta2 = t.states.col(hubs[1]).cwiseAbs().maxCoeff() / kDeg;
  m.success = t.success;
  return m;
}

void Print(const char* label, const ReachMetrics& m) {
  std::printf(
      "%s: err %.3f %.3f deg, std %.3f %.3f deg, rate %.3f %.3f deg/s, accel %.4f %.4f m/s^2, "
      "|u| %.2f %.2f V, |theta2| %.1f deg, %s\n",
      label, m.mean_err[0], m.mean_err[1], m.std_err[0], m.std_err[1], m.rate_rms[0],
      m.rate_rms[1], m.accel_rms[0], m.accel_rms[1], m.peak_u[0], m.peak_u[1], m.peak_theta2,
      m.success ? "success" : "fail");
}

TEST(FlexLqgTest, Diagnose) {
  const char* t1 = std::getenv("FLEX_T1");
  const char* t2 = std::getenv("FLEX_T2");
  const double a = t1 ? std::atof(t1) : 25, b = t2 ? std::atof(t2) : 50;
  Options o;
  if (const char* f = std::getenv("FLEX_OPTS")) {
    // name=value,name=value (numbers, or text for feedback)
    std::string s = f;
    size_t pos = 0;
    while (pos < s.size()) {
      size_t end = s.find(',', pos);
      if (end == std::string::npos) end = s.size();
      const std::string kv = s.substr(pos, end - pos);
      const size_t eq = kv.find('=');
      const std::string k = kv.substr(0, eq), v = kv.substr(eq + 1);
      if (k == "feedback") o[k] = v; else o[k] = std::atof(v.c_str());
      pos = end + 1;
    }
  }
  Print("reach", Reach(a, b, o));
}

}  // namespace
}  // namespace demogym
