#include "teachers/furuta_energy_lqr.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <string>

#include "envs/common/registry.h"
#include "envs/common/status.h"
#include "envs/furuta.h"
#include "teachers/common/evaluation.h"
#include "teachers/common/lqr.h"
#include "teachers/common/rollout.h"

namespace demogym {
namespace {

double Act(Controller* c, double al, double ald, double be, double bed) {
  Eigen::VectorXd obs = Eigen::Vector4d(al, ald, be, bed), action(1);
  c->Act(obs, action);
  return action[0];
}

TEST(FurutaEnergyLqrTest, CatchGainIsStabilisingAndDocumented) {
  const FurutaParams p;
  Eigen::MatrixXd A, B;
  FurutaLinearUpright(p, &A, &B);
  const Eigen::RowVector4d K = FurutaLqrGain(p, Eigen::Vector4d(0.1, 0, 30, 0), 1.0);
  EXPECT_FALSE(IsHurwitz(A));  // the upright is unstable in open loop
  EXPECT_TRUE(IsHurwitz(A - B * K));
  EXPECT_NEAR(K[0], -0.316228, 1e-4);
  EXPECT_NEAR(K[1], -0.293553, 1e-4);
  EXPECT_NEAR(K[2], 6.84976, 1e-4);
  EXPECT_NEAR(K[3], 0.480532, 1e-4);
  // the teacher's default options give this gain: T = -K s in the catch
  std::unique_ptr<Env> env = BuiltinEnvs().Make("FurutaSwingUp-v0", {});
  std::unique_ptr<Controller> t = BuiltinTeachers().Make("furuta-energy-lqr", *env, {});
  const Eigen::Vector4d s(0.05, -0.1, 0.02, 0.2);
  ASSERT_LT(std::abs(K.dot(s.transpose())), 0.3);  // inside the default T_max
  Eigen::VectorXd action(1);
  t->Act(Eigen::VectorXd(s), action);
  EXPECT_NEAR(action[0], -K.dot(s.transpose()), 1e-9);
  // stable as sampled too: the 20 ms zero-order-hold closed loop
  const double dt = 0.02;
  Eigen::MatrixXd aug = Eigen::MatrixXd::Zero(5, 5);
  aug.topLeftCorner(4, 4) = A;
  aug.topRightCorner(4, 1) = B;
  Eigen::MatrixXd phi = Eigen::MatrixXd::Identity(5, 5), term = phi;
  for (int i = 1; i < 30; ++i) {
    term = term * aug * (dt / i);
    phi += term;
  }
  const Eigen::MatrixXd closed = phi.topLeftCorner(4, 4) - phi.topRightCorner(4, 1) * K;
  EXPECT_LT(closed.eigenvalues().cwiseAbs().maxCoeff(), 0.99);
}

TEST(FurutaEnergyLqrTest, CatchHoldsFromPointTwoRadiansUnderTmax) {
  for (double beta0 : {0.2, -0.2})
    for (double t_max : {0.5, 0.3}) {
      SCOPED_TRACE(beta0);
      SCOPED_TRACE(t_max);
      std::unique_ptr<Env> env = BuiltinEnvs().Make("FurutaSwingUp-v0", {{"T_max", t_max}});
      std::unique_ptr<Controller> t = BuiltinTeachers().Make("furuta-energy-lqr", *env, {});
      const Eigen::VectorXd start = Eigen::Vector4d(0, 0, beta0, 0);
      const Trajectory traj = RunEpisode(env.get(), t.get(), 1, &start);
      EXPECT_LT(traj.states.col(2).cwiseAbs().maxCoeff(), 0.3);  // never left the catch
      EXPECT_LE(traj.actions.cwiseAbs().maxCoeff(), t_max + 1e-12);
      EXPECT_LT(traj.states.col(2).tail(250).cwiseAbs().maxCoeff(), 0.01);
      EXPECT_TRUE(traj.success);
    }
}

TEST(FurutaEnergyLqrTest, HandComputedActions) {
  std::unique_ptr<Env> env = BuiltinEnvs().Make("FurutaSwingUp-v0", {});
  std::unique_ptr<Controller> t = BuiltinTeachers().Make("furuta-energy-lqr", *env, {});
  // catch: T = -K s, K = [-0.316228, -0.293553, 6.84976, 0.480532]
  EXPECT_NEAR(Act(t.get(), 0.1, 0.2, 0.01, 0.02), 0.0316228 + 0.0587106 - 0.0684976 - 0.00961064,
              1e-5);
  // clipped at the default T_max = 0.3
  EXPECT_NEAR(Act(t.get(), 0, 0, 0.3, 0), -0.3, 1e-12);
  // far from upright: swing, u = sat_60(-60 (E - 0.35) betadot cos(beta)
  // - 4 alphadot - 5 alpha), T from the EOM. Hanging at rest: the kick,
  // w = +1, u = 60 (2d + 0.35), T = (a - c^2 / b) u.
  t->Reset(2);
  const FurutaParams p;
  const double a = p.a(), b = p.b(), c = p.c(), d = p.d();
  EXPECT_NEAR(Act(t.get(), 0, 0, M_PI, 0), (a - c * c / b) * 60 * (2 * d + 0.35), 1e-9);
  EXPECT_NEAR(Act(t.get(), 0, 0, M_PI, 0), 0.2187, 1e-3);
  const auto expected = [&](double al, double ald, double beta, double bed) {
    const double sb = std::sin(beta), cb = std::cos(beta);
    const double energy = 0.5 * b * bed * bed + d * (cb - 1);
    const double u = std::clamp(-60 * (energy - 0.35) * bed * cb - 4 * ald - 5 * al, -60.0, 60.0);
    const double bdd =
        (c * cb * u + b * sb * cb * ald * ald + d * sb - p.pendulum_friction * bed) / b;
    const double torque = (a + b * sb * sb) * u - c * cb * bdd + p.arm_friction * ald +
                          2 * b * sb * cb * ald * bed + c * sb * bed * bed;
    return std::clamp(torque, -0.3, 0.3);
  };
  // lower half, unsaturated u: beta = 2.5, alpha = alphadot = 0.1, betadot = 1
  {
    const double sb = std::sin(2.5), cb = std::cos(2.5);
    const double u = -60 * (0.5 * b + d * (cb - 1) - 0.35) * cb - 4 * 0.1 - 5 * 0.1;
    ASSERT_LT(std::abs(u), 60);
    const double torque = (a + b * sb * sb - c * c * cb * cb / b) * u -
                          c * cb * (b * sb * cb * 0.01 + d * sb - p.pendulum_friction) / b +
                          p.arm_friction * 0.1 + 2 * b * sb * cb * 0.1 + c * sb;
    ASSERT_LT(std::abs(torque), 0.3);
    EXPECT_NEAR(Act(t.get(), 0.1, 0.1, 2.5, 1.0), torque, 1e-9);
    EXPECT_NEAR(expected(0.1, 0.1, 2.5, 1.0), torque, 1e-9);
  }
  // horizontal, moving: cos(beta) = 0 -> only the arm spring-damper acts
  EXPECT_NEAR(Act(t.get(), 0.2, 1.0, M_PI / 2, 2.0), expected(0.2, 1.0, M_PI / 2, 2.0), 1e-9);
  // saturated u and torque on the way up
  EXPECT_NEAR(Act(t.get(), -0.3, -2.0, 1.2, 8.0), expected(-0.3, -2.0, 1.2, 8.0), 1e-9);
}

TEST(FurutaEnergyLqrTest, SwingsUpFromHangingAndBalances) {
  std::unique_ptr<Env> env = BuiltinEnvs().Make("FurutaSwingUp-v0", {});
  std::unique_ptr<Controller> t = BuiltinTeachers().Make("furuta-energy-lqr", *env, {});
  const Eigen::VectorXd hanging = Eigen::Vector4d(0, 0, M_PI, 0);
  const Trajectory traj = RunEpisode(env.get(), t.get(), 1, &hanging);
  ASSERT_EQ(traj.steps(), 1000);
  EXPECT_GT(traj.states.col(2).array().cos().tail(500).minCoeff(), 0.995);
  EXPECT_LT(traj.states.col(3).tail(500).cwiseAbs().maxCoeff(), 0.5);
  EXPECT_LT(traj.states.col(1).tail(250).cwiseAbs().maxCoeff(), 0.5);  // arm at rest
  EXPECT_TRUE(traj.success);
}

TEST(FurutaEnergyLqrTest, Grid36WithAndWithoutSensorNoise) {
  // the env's default T_max (0.3, not set here) and SPEC 4.2's upper bound 0.5
  for (double t_max : {0.3, 0.5}) {
    for (double noise : {0.0, 1.0}) {
      SCOPED_TRACE(t_max);
      SCOPED_TRACE(noise);
      const EvaluationResult r = RunExecutionProtocol(
          [&] {
            Options o = {{"sensor_noise_deg", noise}};
            if (t_max != 0.3) o["T_max"] = t_max;
            return BuiltinEnvs().Make("FurutaSwingUp-v0", o);
          },
          [](const Env& env) { return BuiltinTeachers().Make("furuta-energy-lqr", env, {}); },
          ParseExecutionProtocol("grid36"), 1000, 2);
      EXPECT_GE(r.successes, 35);
      std::printf("furuta-energy-lqr grid36, T_max %.2f N m, %.0f deg sensor noise: %d/36\n", t_max,
                  noise, r.successes);
    }
  }
}

TEST(FurutaEnergyLqrTest, RejectsOtherEnvsAndBadOptions) {
  std::unique_ptr<Env> cartpole = BuiltinEnvs().Make("CartPoleSwingUp-v0", {});
  try {
    BuiltinTeachers().Make("furuta-energy-lqr", *cartpole, {});
    ADD_FAILURE() << "teacher for another env accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
  }
  std::unique_ptr<Env> env = BuiltinEnvs().Make("FurutaSwingUp-v0", {});
  const auto expect_error = [&](const Options& o, const std::string& word) {
    try {
      BuiltinTeachers().Make("furuta-energy-lqr", *env, o);
      ADD_FAILURE() << "accepted " << word;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
      EXPECT_NE(std::string(e.what()).find(word), std::string::npos) << e.what();
    }
  };
  expect_error({{"k_v", -1.0}}, "k_v");
  expect_error({{"r", 0.0}}, "r");
  expect_error({{"q", std::vector<double>{1, 1, 1}}}, "q");
  expect_error({{"catch_angle", 1.0}, {"release_angle", 0.5}}, "release_angle");
  expect_error({{"u_max", -1.0}}, "u_max");
  expect_error({{"no_such_option", 1.0}}, "no_such_option");
}

}  // namespace
}  // namespace demogym
