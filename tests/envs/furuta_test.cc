// The Bullet Furuta pendulum against the seed 000 Lagrangian model
// (furuta_reference.h), and what is specific to FurutaSwingUp-v0 (spec
// values, T_max, the wrapping of beta, the success predicate, the grid and
// start distribution); the env contract shared by every env is in
// env_contract_test.cc.
#include "envs/furuta.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "core/angles.h"
#include "envs/common/registry.h"
#include "envs/furuta_reference.h"
#include "tests/envs/env_testing.h"

namespace demogym {
namespace {

struct Case {
  const char* name;
  Eigen::Vector4d start;  // [alpha, alphadot, beta, betadot]
  double torque;
};

std::vector<Case> PhysicsCases() {
  return {
      {"spinning arm", Eigen::Vector4d(0, 6.0, M_PI - 0.3, 0), 0.0},
      {"large pendulum velocity", Eigen::Vector4d(0, 0, M_PI, 12.0), 0.0},
      {"hanging with a push", Eigen::Vector4d(0, 1.0, M_PI, 3.0), 0.0},
      {"near upright", Eigen::Vector4d(0, 0, 0.1, 0), 0.0},
      {"constant +0.05 N m", Eigen::Vector4d(0, 0, M_PI, 0), 0.05},
      {"constant -0.05 N m", Eigen::Vector4d(0.5, -1.0, 2.0, -1.0), -0.05},
  };
}

Eigen::Vector4d RunBullet(const Case& c, double physics_dt, double seconds,
                          const Options& extra = {}) {
  Options options = extra;
  options["physics_dt"] = physics_dt;
  FurutaEnv env(options);
  Eigen::VectorXd obs(4), start = c.start;
  StepInfo info;
  env.Reset(0, &start, obs, &info);
  double reward;
  bool terminated, truncated;
  const Eigen::VectorXd action = Eigen::VectorXd::Constant(1, c.torque);
  const int steps = static_cast<int>(std::lround(seconds / env.spec().dt));
  for (int i = 0; i < steps; ++i) env.Step(action, obs, &reward, &terminated, &truncated, &info);
  return env.state();  // true state, beta unwrapped
}

Eigen::Vector4d RunReference(const Case& c, double seconds, const FurutaParams& p = {}) {
  Eigen::Vector4d s = c.start;
  const double h = 1e-4;
  const int steps = static_cast<int>(std::lround(seconds / h));
  for (int i = 0; i < steps; ++i) s = FurutaRk4Step(p, s, c.torque, h);
  return s;
}

TEST(FurutaPhysicsTest, ConstantsOfEquations22To25) {
  const FurutaParams p;
  EXPECT_NEAR(p.a(), 9.6725e-3, 1e-9);
  EXPECT_NEAR(p.b(), 3.46112e-3, 1e-9);
  EXPECT_NEAR(p.c(), 4.0508e-3, 1e-9);
  EXPECT_NEAR(p.d(), 0.1938456, 1e-9);
}

// With Bullet's own first-order step and one internal step as long as the
// control period, the velocity change over that step is h times Bullet's
// forward-dynamics acceleration at the start state, so the mass matrix, Coriolis/centrifugal,
// gravity and friction terms of the two models can be compared directly.
TEST(FurutaPhysicsTest, BulletAccelerationsEqualTheLagrangianModel) {
  const FurutaParams p;
  const double h = 0.02;
  for (const Case& c : PhysicsCases()) {
    SCOPED_TRACE(c.name);
    const Eigen::Vector4d bullet =
        RunBullet(c, h, h, {{"integrator", std::string("semi_implicit_euler")}});
    const Eigen::Vector4d ref = FurutaDerivative(p, c.start, c.torque);
    const double alpha_ddot = (bullet[1] - c.start[1]) / h;
    const double beta_ddot = (bullet[3] - c.start[3]) / h;
    EXPECT_NEAR(alpha_ddot, ref[1], 1e-8 * (1 + std::abs(ref[1])));
    EXPECT_NEAR(beta_ddot, ref[3], 1e-8 * (1 + std::abs(ref[3])));
  }
}

TEST(FurutaPhysicsTest, BulletAgreesWithTheReferenceAndConvergesFirstOrder) {
  for (const Case& c : PhysicsCases()) {
    SCOPED_TRACE(c.name);
    const Eigen::Vector4d ref = RunReference(c, 2.0);
    const Eigen::Vector4d coarse = RunBullet(c, 1e-3, 2.0);
    const Eigen::Vector4d fine = RunBullet(c, 5e-4, 2.0);
    const double err_alpha = std::abs(coarse[0] - ref[0]);
    const double err_beta = std::abs(coarse[2] - ref[2]);
    EXPECT_LE(err_alpha, 0.03) << "alpha: bullet " << coarse[0] << " reference " << ref[0];
    EXPECT_LE(err_beta, 0.03) << "beta: bullet " << coarse[2] << " reference " << ref[2];
    // the integrator converges to the same equations: the error shrinks at
    // least 1.8x when the step halves (Heun: about 4x; checked down to 1e-6,
    // well above rounding, although the target only asks it above 1e-4)
    for (int k : {0, 2}) {
      const double e1 = std::abs(coarse[k] - ref[k]);
      const double e2 = std::abs(fine[k] - ref[k]);
      if (e1 > 1e-6) {
        EXPECT_GE(e1 / e2, 1.8) << "component " << k << ": " << e1 << " -> " << e2;
      }
    }
    std::printf("%-24s |dalpha| %.2e  |dbeta| %.2e  (halved dt: %.2e, %.2e)\n", c.name, err_alpha,
                err_beta, std::abs(fine[0] - ref[0]), std::abs(fine[2] - ref[2]));
  }
}

// The physical options (robustness axes, docs/design.md §3.3) reach Bullet and
// the reference alike: Bullet's accelerations equal the Lagrangian model's at
// other masses and inertias, Heun's trajectory still agrees with it, and a
// heavier tip changes the hanging pendulum's period as the linearisation
// omega^2 = d / (b - c^2 / a) says (shorter: d grows faster than b - c^2 / a).
TEST(FurutaPhysicsTest, PhysicalOptionsReachBulletAndTheReferenceAlike) {
  const Options other = {
      {"tip_mass", 0.1}, {"pendulum_mass", 0.12}, {"arm_mass", 0.35}, {"motor_inertia", 2e-5}};
  FurutaParams p;
  p.tip_mass = 0.1;
  p.pendulum_mass = 0.12;
  p.arm_mass = 0.35;
  p.motor_inertia = 2e-5;
  Options euler = other;
  euler["integrator"] = std::string("semi_implicit_euler");
  for (const Case& c : PhysicsCases()) {
    SCOPED_TRACE(c.name);
    const Eigen::Vector4d bullet = RunBullet(c, 0.02, 0.02, euler);
    const Eigen::Vector4d ref = FurutaDerivative(p, c.start, c.torque);
    EXPECT_NEAR((bullet[1] - c.start[1]) / 0.02, ref[1], 1e-8 * (1 + std::abs(ref[1])));
    EXPECT_NEAR((bullet[3] - c.start[3]) / 0.02, ref[3], 1e-8 * (1 + std::abs(ref[3])));
    const Eigen::Vector4d nominal = FurutaDerivative(FurutaParams(), c.start, c.torque);
    EXPECT_GT(std::abs(nominal[1] - ref[1]) + std::abs(nominal[3] - ref[3]), 1e-3);
    const Eigen::Vector4d traj = RunBullet(c, 1e-3, 2.0, other);
    const Eigen::Vector4d traj_ref = RunReference(c, 2.0, p);
    EXPECT_LE(std::abs(traj[0] - traj_ref[0]), 0.03);
    EXPECT_LE(std::abs(traj[2] - traj_ref[2]), 0.03);
  }
  auto period = [](const Options& o) {
    // zero crossings of beta - pi over 10 s from a 0.02 rad tilt, no friction
    Options frictionless = o;
    frictionless["arm_friction"] = 0.0;
    frictionless["pendulum_friction"] = 0.0;
    FurutaEnv env(frictionless);
    Eigen::VectorXd obs(4), start = Eigen::Vector4d(0, 0, M_PI + 0.02, 0);
    StepInfo info;
    env.Reset(0, &start, obs, &info);
    double reward, first = -1, last = -1, previous = 0.02;
    int crossings = 0;
    bool terminated, truncated;
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(1);
    for (int i = 1; i <= 500; ++i) {
      env.Step(zero, obs, &reward, &terminated, &truncated, &info);
      const double now = env.state()[2] - M_PI;
      if ((now < 0) != (previous < 0)) {
        const double t = 0.02 * (i - 1 + previous / (previous - now));
        if (first < 0) first = t;
        last = t;
        ++crossings;
      }
      previous = now;
    }
    return 2 * (last - first) / (crossings - 1);
  };
  // linearised at hanging with the arm free: the arm row gives
  // a alphaddot = -c betaddot', so omega^2 = d / (b - c^2 / a)
  auto linearised = [](const FurutaParams& q) {
    return 2 * M_PI / std::sqrt(q.d() / (q.b() - q.c() * q.c() / q.a()));
  };
  FurutaParams heavy_tip;
  heavy_tip.tip_mass = 0.2;
  const double t0 = period({}), t_heavy = period({{"tip_mass", 0.2}});
  std::printf("hanging period: nominal %.4f s (linearised %.4f), tip 0.2 kg %.4f s (%.4f)\n", t0,
              linearised(FurutaParams()), t_heavy, linearised(heavy_tip));
  EXPECT_NEAR(t0, linearised(FurutaParams()), 0.005 * t0);
  EXPECT_NEAR(t_heavy, linearised(heavy_tip), 0.005 * t_heavy);
  EXPECT_LT(linearised(heavy_tip), 0.95 * linearised(FurutaParams()));
  EXPECT_LT(t_heavy, 0.95 * t0);
}

// Bullet's own semi-implicit Euler step, for the record (no target): first
// order, and too coarse at 1 ms for this fast pendulum; see furuta.h.
TEST(FurutaPhysicsTest, BulletsOwnStepForTheRecord) {
  const Options native = {{"integrator", std::string("semi_implicit_euler")}};
  for (const Case& c : PhysicsCases()) {
    const Eigen::Vector4d ref = RunReference(c, 2.0);
    const Eigen::Vector4d coarse = RunBullet(c, 1e-3, 2.0, native);
    const Eigen::Vector4d fine = RunBullet(c, 5e-4, 2.0, native);
    for (int k : {0, 2}) {
      const double e1 = std::abs(coarse[k] - ref[k]);
      if (e1 > 1e-4) {
        EXPECT_GE(e1 / std::abs(fine[k] - ref[k]), 1.8) << c.name << " " << k;
      }
    }
    std::printf("semi-implicit Euler %-24s |dalpha| %.2e  |dbeta| %.2e  (halved dt: %.2e, %.2e)\n",
                c.name, std::abs(coarse[0] - ref[0]), std::abs(coarse[2] - ref[2]),
                std::abs(fine[0] - ref[0]), std::abs(fine[2] - ref[2]));
  }
}

TEST(FurutaPhysicsTest, EnergyIsConservedWithoutTorqueAndFriction) {
  const Options frictionless = {{"arm_friction", 0.0}, {"pendulum_friction", 0.0}};
  FurutaEnv env(frictionless);
  FurutaParams p;
  p.arm_friction = p.pendulum_friction = 0;
  const double hanging = p.d();  // shifts E to 0 at rest hanging
  Eigen::VectorXd obs(4), start = Eigen::Vector4d(0, 2.0, M_PI - 1.2, 1.0);
  StepInfo info;
  env.Reset(0, &start, obs, &info);
  const double e0 = FurutaEnergy(p, env.state()) + hanging;
  double worst = 0, reward;
  bool terminated, truncated;
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(1);
  for (int i = 0; i < 500; ++i) {
    env.Step(zero, obs, &reward, &terminated, &truncated, &info);
    worst = std::max(worst, std::abs(FurutaEnergy(p, env.state()) + hanging - e0));
  }
  EXPECT_GT(e0, 0.1);
  EXPECT_LE(worst / e0, 0.02) << "energy " << e0 << " J drifted by " << worst << " J";
  std::printf("energy %.4f J, drift over 10 s: %.3f %%\n", e0, 100 * worst / e0);

  // with friction the energy only falls
  FurutaEnv damped(Options{});
  damped.Reset(0, &start, obs, &info);
  double last = FurutaEnergy(FurutaParams(), damped.state());
  for (int i = 0; i < 100; ++i) {
    damped.Step(zero, obs, &reward, &terminated, &truncated, &info);
    const double e = FurutaEnergy(FurutaParams(), damped.state());
    EXPECT_LE(e, last + 1e-4);
    last = e;
  }
}

TEST(FurutaEnvTest, SpacesAndOptions) {
  const EnvSpec* spec = BuiltinEnvs().FindSpec("FurutaSwingUp-v0");
  ASSERT_NE(spec, nullptr);
  EXPECT_EQ(spec->observation_space.dim(), 4);
  EXPECT_EQ(spec->action_space.dim(), 1);
  EXPECT_DOUBLE_EQ(spec->action_space.high[0], 0.3);  // default T_max (furuta.h)
  EXPECT_DOUBLE_EQ(spec->action_space.low[0], -0.3);
  EXPECT_DOUBLE_EQ(spec->observation_space.low[2], -M_PI);
  EXPECT_DOUBLE_EQ(spec->observation_space.high[2], M_PI);
  EXPECT_TRUE(std::isinf(spec->observation_space.high[0]));  // alpha is not wrapped
  EXPECT_DOUBLE_EQ(spec->dt, 0.02);
  EXPECT_EQ(spec->max_episode_steps, 1000);

  std::unique_ptr<Env> env = BuiltinEnvs().Make("FurutaSwingUp-v0", {{"T_max", 0.1}});
  EXPECT_DOUBLE_EQ(env->spec().action_space.high[0], 0.1);
  EXPECT_DOUBLE_EQ(env->spec().action_space.low[0], -0.1);
  EXPECT_DOUBLE_EQ(static_cast<FurutaEnv*>(env.get())->torque_limit(), 0.1);
  EXPECT_DOUBLE_EQ(
      static_cast<FurutaEnv*>(BuiltinEnvs().Make("FurutaSwingUp-v0", {}).get())->torque_limit(),
      0.3);
  EXPECT_EQ(env->success_window_steps(), 250);  // 5 s

  const std::string id = "FurutaSwingUp-v0";
  ExpectInvalidOptions(id, {{"T_max", -0.1}}, "option 'T_max'");
  ExpectInvalidOptions(id, {{"T_max", -0.1}}, "must be a positive torque limit");
  ExpectInvalidOptions(id, {{"T_max", 0.0}}, "option 'T_max'");
  ExpectInvalidOptions(id, {{"arm_friction", -1.0}}, "option 'arm_friction'");
}

TEST(FurutaEnvTest, BetaIsWrappedAlphaIsNot) {
  EXPECT_NEAR(WrapPi(1.5 * M_PI), -0.5 * M_PI, 1e-12);
  EXPECT_NEAR(WrapPi(-1.5 * M_PI), 0.5 * M_PI, 1e-12);
  EXPECT_DOUBLE_EQ(WrapPi(M_PI), M_PI);
  EXPECT_DOUBLE_EQ(WrapPi(-M_PI), M_PI);
  EXPECT_NEAR(WrapPi(4 * M_PI + 0.25), 0.25, 1e-12);

  std::unique_ptr<Env> env = BuiltinEnvs().Make("FurutaSwingUp-v0", {});
  Eigen::VectorXd obs(4), start = Eigen::Vector4d(7.0, 0, 1.5 * M_PI, 0);
  env->Reset(0, &start, obs, nullptr);
  EXPECT_NEAR(obs[2], -0.5 * M_PI, 1e-12);
  EXPECT_DOUBLE_EQ(obs[0], 7.0);
  EXPECT_TRUE(env->spec().observation_space.Contains(obs));

  // a spinning pendulum stays inside (-pi, pi] while its true angle grows
  start << 0, 0, M_PI, 25.0;
  env->Reset(0, &start, obs, nullptr);
  double reward;
  bool terminated, truncated;
  StepInfo info;
  for (int i = 0; i < 50; ++i) {
    env->Step(Eigen::VectorXd::Zero(1), obs, &reward, &terminated, &truncated, &info);
    EXPECT_TRUE(obs[2] > -M_PI && obs[2] <= M_PI) << obs[2];
    EXPECT_FALSE(terminated);
    EXPECT_NEAR(reward, std::cos(obs[2]), 1e-12);
  }
  EXPECT_GT(env->state()[2], 3 * M_PI);
}

// Clipping at T_max, whatever the option says (clipping at the default
// limit: env_contract_test.cc).
TEST(FurutaEnvTest, OverLimitTorqueIsClipped) {
  Eigen::VectorXd obs(4), start = Eigen::Vector4d(0, 0, M_PI, 0);
  StepInfo info;
  double reward;
  bool terminated, truncated;
  // the arm turns the way it is pushed
  std::unique_ptr<Env> env = BuiltinEnvs().Make("FurutaSwingUp-v0", {});
  env->Reset(0, &start, obs, &info);
  env->Step(Eigen::VectorXd::Constant(1, -0.3), obs, &reward, &terminated, &truncated, &info);
  EXPECT_LT(obs[1], 0);

  // a larger limit clips at its own value
  std::unique_ptr<Env> strong = BuiltinEnvs().Make("FurutaSwingUp-v0", {{"T_max", 0.5}});
  strong->Reset(0, &start, obs, &info);
  strong->Step(Eigen::VectorXd::Constant(1, -0.4), obs, &reward, &terminated, &truncated, &info);
  EXPECT_FALSE(info.action_clipped);
  strong->Step(Eigen::VectorXd::Constant(1, -3.0), obs, &reward, &terminated, &truncated, &info);
  EXPECT_TRUE(info.action_clipped);
  EXPECT_DOUBLE_EQ(info.applied_action[0], -0.5);
}

// Exposes the success predicate to hand-made windows.
class FurutaProbe : public FurutaEnv {
 public:
  using FurutaEnv::FurutaEnv;
  using FurutaEnv::IsSuccess;
};

TEST(FurutaEnvTest, SuccessPredicateOnHandMadeWindows) {
  FurutaProbe env(Options{});
  Eigen::MatrixXd window = Eigen::MatrixXd::Zero(250, 4);  // [alpha, alphadot, beta, betadot]
  // balanced upright (true angle 2 pi, one turn over) while the arm spins
  for (int i = 0; i < 250; ++i) {
    window(i, 0) = 0.1 * i;
    window(i, 1) = 5.0;
    window(i, 2) = 2 * M_PI + 0.05 * std::sin(0.2 * i);
    window(i, 3) = 0.5 * std::cos(0.2 * i);
  }
  EXPECT_TRUE(env.IsSuccess(window));
  // hanging at rest
  window.col(2).setConstant(M_PI);
  window.col(3).setZero();
  EXPECT_FALSE(env.IsSuccess(window));
  // leaning 0.15 rad
  window.col(2).setConstant(0.15);
  EXPECT_FALSE(env.IsSuccess(window));
  // upright but drifting over: |mean betadot| > 0.2
  window.col(2).setConstant(0.02);
  window.col(3).setConstant(0.3);
  EXPECT_FALSE(env.IsSuccess(window));
}

TEST(FurutaEnvTest, GridFixedAndRandomStarts) {
  std::unique_ptr<Env> env = BuiltinEnvs().Make("FurutaSwingUp-v0", {});
  EXPECT_EQ(env->FixedInitialState(), Eigen::Vector4d(0, 0, M_PI, 0));
  const std::vector<Eigen::VectorXd> grid = env->ExecutionGrid();
  ASSERT_EQ(grid.size(), 36u);
  for (int k = 0; k < 36; ++k) {
    EXPECT_NEAR(grid[k][2], k * 10.0 * M_PI / 180.0, 1e-12) << k;
    EXPECT_EQ(grid[k][0], 0.0);
    EXPECT_EQ(grid[k][1], 0.0);
    EXPECT_EQ(grid[k][3], 0.0);
  }

  // random starts [0, r1, U(-pi, pi), r2], r ~ N(0, 0.1^2)
  Eigen::VectorXd obs(4);
  double sum_beta = 0, sum_beta_sq = 0, sum_w = 0, sum_w_sq = 0;
  const int n = 2000;
  for (int i = 0; i < n; ++i) {
    env->Reset(i, nullptr, obs, nullptr);
    EXPECT_EQ(obs[0], 0.0);
    EXPECT_TRUE(obs[2] > -M_PI && obs[2] <= M_PI);
    sum_beta += obs[2];
    sum_beta_sq += obs[2] * obs[2];
    sum_w += obs[1] + obs[3];
    sum_w_sq += obs[1] * obs[1] + obs[3] * obs[3];
  }
  EXPECT_NEAR(sum_beta / n, 0.0, 0.15);
  EXPECT_NEAR(sum_beta_sq / n, M_PI * M_PI / 3, 0.2);  // variance of U(-pi, pi)
  EXPECT_NEAR(sum_w / (2 * n), 0.0, 0.01);
  EXPECT_NEAR(sum_w_sq / (2 * n), 0.01, 0.002);
}

}  // namespace
}  // namespace demogym
