// The Bullet cart-pole against the analytic model of seed 001 eq. (4.1), and
// what is specific to the two cart-pole tasks (spec values, angle_wrap, the
// track end, the success predicate, the start distribution); the env
// contract shared by every env is in env_contract_test.cc.
#include "envs/cartpole.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "envs/cartpole_reference.h"
#include "envs/common/registry.h"
#include "tests/envs/env_testing.h"

namespace demogym {
namespace {

struct Case {
  const char* name;
  Eigen::Vector4d start;  // [x, xdot, theta, thetadot]
  double force;
};

std::vector<Case> PhysicsCases() {
  return {
      {"hanging with a push", Eigen::Vector4d(0, 0, M_PI, 2.0), 0.0},
      {"small tilt from upright", Eigen::Vector4d(0, 0, 0.2, 0), 0.0},
      {"large angular velocity", Eigen::Vector4d(0, 0, M_PI, 9.0), 0.0},
      {"moving cart", Eigen::Vector4d(0.5, 2.0, M_PI - 0.5, 0), 0.0},
      {"constant +5 N", Eigen::Vector4d(0, 0, M_PI, 0), 5.0},
      {"constant -5 N", Eigen::Vector4d(0, 0, 2.0, -1.0), -5.0},
  };
}

// Runs the Bullet env for `seconds` with a constant force; returns the state.
Eigen::Vector4d RunBullet(const Case& c, double physics_dt, double seconds,
                          const Options& extra = {}) {
  Options options = extra;
  options["physics_dt"] = physics_dt;
  options["angle_wrap"] = std::string("none");
  CartPoleEnv env(CartPoleEnv::Task::kSwingUp, options);
  Eigen::VectorXd obs(4), start = c.start;
  StepInfo info;
  env.Reset(0, &start, obs, &info);
  double reward;
  bool terminated, truncated;
  const Eigen::VectorXd action = Eigen::VectorXd::Constant(1, c.force);
  const int steps = static_cast<int>(std::lround(seconds / env.spec().dt));
  for (int i = 0; i < steps; ++i) env.Step(action, obs, &reward, &terminated, &truncated, &info);
  return env.state();
}

// RK4 on eq. (4.1) with a fine step.
Eigen::Vector4d RunReference(const Case& c, double seconds, const CartPoleParams& p = {}) {
  Eigen::Vector4d s = c.start;
  const double h = 1e-4;
  const int steps = static_cast<int>(std::lround(seconds / h));
  for (int i = 0; i < steps; ++i) s = CartPoleRk4Step(p, s, c.force, h);
  return s;
}

TEST(CartPolePhysicsTest, BulletAgreesWithEquation41AndConvergesFirstOrder) {
  for (const Case& c : PhysicsCases()) {
    SCOPED_TRACE(c.name);
    const Eigen::Vector4d ref = RunReference(c, 2.0);
    const Eigen::Vector4d coarse = RunBullet(c, 1e-3, 2.0);
    const Eigen::Vector4d fine = RunBullet(c, 5e-4, 2.0);
    const double err_theta = std::abs(coarse[2] - ref[2]);
    const double err_x = std::abs(coarse[0] - ref[0]);
    EXPECT_LE(err_theta, 0.03) << "theta: bullet " << coarse[2] << " reference " << ref[2];
    EXPECT_LE(err_x, 0.01) << "x: bullet " << coarse[0] << " reference " << ref[0];
    // a first-order integrator of the same equations halves its error
    for (int k : {0, 2}) {
      const double e1 = std::abs(coarse[k] - ref[k]);
      const double e2 = std::abs(fine[k] - ref[k]);
      if (e1 > 1e-4) {
        EXPECT_GE(e1 / e2, 1.8) << "component " << k << ": " << e1 << " -> " << e2;
      }
    }
    std::printf("%-26s |dtheta| %.2e  |dx| %.2e  (halved dt: %.2e, %.2e)\n", c.name, err_theta,
                err_x, std::abs(fine[2] - ref[2]), std::abs(fine[0] - ref[0]));
  }
}

// The physical options (robustness axes, docs/design.md §3.3) reach Bullet and
// the reference alike: at other masses and length the two still agree, and
// the hanging bar's small-oscillation period follows the linearised eq. (4.1),
// omega^2 = (M + m) m g l / ((I + m l^2)(M + m) - m^2 l^2): longer with a
// longer bar, shorter with a lighter cart.
TEST(CartPolePhysicsTest, PhysicalOptionsReachBulletAndTheReferenceAlike) {
  const Options other = {{"cart_mass", 0.6}, {"pole_mass", 0.25}, {"pole_length", 0.7}};
  CartPoleParams p;
  p.cart_mass = 0.6;
  p.pole_mass = 0.25;
  p.pole_length = 0.7;
  EXPECT_EQ(CartPoleEnv(CartPoleEnv::Task::kSwingUp, other).params().pole_length, 0.7);
  for (const Case& c : PhysicsCases()) {
    SCOPED_TRACE(c.name);
    const Eigen::Vector4d ref = RunReference(c, 2.0, p);
    // the light cart and heavy bar make the 1 ms step's error larger than at
    // the nominal plant; it is still the first-order error of the same
    // equations: it halves when the step halves
    const Eigen::Vector4d bullet = RunBullet(c, 1e-3, 2.0, other);
    const Eigen::Vector4d fine = RunBullet(c, 5e-4, 2.0, other);
    EXPECT_LE(std::abs(bullet[2] - ref[2]), 0.1);
    EXPECT_LE(std::abs(bullet[0] - ref[0]), 0.03);
    for (int k : {0, 2}) {
      const double e1 = std::abs(bullet[k] - ref[k]), e2 = std::abs(fine[k] - ref[k]);
      if (e1 > 1e-4) {
        EXPECT_GE(e1 / e2, 1.8) << "component " << k << ": " << e1 << " -> " << e2;
      }
    }
    // and differ from the nominal plant by far more than that
    if (c.start[3] != 0 || c.force != 0) {
      EXPECT_GT((RunReference(c, 2.0) - ref).cwiseAbs().maxCoeff(), 0.1);
    }
  }
  auto period = [](const Options& o) {
    // zero crossings of theta - pi over 20 s from a 0.02 rad tilt
    CartPoleEnv env(CartPoleEnv::Task::kSwingUp, o);
    Eigen::VectorXd obs(4), start = Eigen::Vector4d(0, 0, M_PI + 0.02, 0);
    StepInfo info;
    env.Reset(0, &start, obs, &info);
    double reward, first = -1, last = -1, previous = 0.02;
    int crossings = 0;
    bool terminated, truncated;
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(1);
    for (int i = 1; i <= 2000; ++i) {
      env.Step(zero, obs, &reward, &terminated, &truncated, &info);
      const double now = env.state()[2] - M_PI;
      if ((now < 0) != (previous < 0)) {
        const double t = 0.01 * (i - 1 + previous / (previous - now));  // linear interpolation
        if (first < 0) first = t;
        last = t;
        ++crossings;
      }
      previous = now;
    }
    return 2 * (last - first) / (crossings - 1);
  };
  auto linearised = [](const CartPoleParams& q) {
    const double m = q.pole_mass, big = q.cart_mass, l = q.com(), i = q.inertia();
    const double w2 = (big + m) * m * q.gravity * l / ((i + m * l * l) * (big + m) - m * m * l * l);
    return 2 * M_PI / std::sqrt(w2);
  };
  CartPoleParams longer, light_cart;
  longer.pole_length = 1.5;
  light_cart.cart_mass = 0.2;
  const double t0 = period({}), t_long = period({{"pole_length", 1.5}});
  const double t_light = period({{"cart_mass", 0.2}});
  std::printf(
      "hanging period: nominal %.4f s (eq. %.4f), L 1.5 m %.4f s (eq. %.4f), M 0.2 kg "
      "%.4f s (eq. %.4f)\n",
      t0, linearised(CartPoleParams()), t_long, linearised(longer), t_light,
      linearised(light_cart));
  EXPECT_NEAR(t0, linearised(CartPoleParams()), 0.005 * t0);
  EXPECT_NEAR(t_long, linearised(longer), 0.005 * t_long);
  EXPECT_NEAR(t_light, linearised(light_cart), 0.005 * t_light);
  EXPECT_GT(t_long, 1.1 * t0);
  EXPECT_LT(t_light, 0.99 * t0);
}

TEST(CartPolePhysicsTest, EnergyIsConservedWithoutForce) {
  CartPoleEnv env(CartPoleEnv::Task::kSwingUp, {{"angle_wrap", std::string("none")}});
  CartPoleParams p;
  const double hanging = p.pole_mass * p.gravity * p.com();  // shifts E to 0 at rest hanging
  Eigen::VectorXd obs(4), start = Eigen::Vector4d(0, 0.3, M_PI - 1.2, 0.5);
  StepInfo info;
  env.Reset(0, &start, obs, &info);
  const double e0 = CartPoleEnergy(p, env.state()) + hanging;
  double worst = 0, reward;
  bool terminated, truncated;
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(1);
  for (int i = 0; i < 1000; ++i) {
    env.Step(zero, obs, &reward, &terminated, &truncated, &info);
    worst = std::max(worst, std::abs(CartPoleEnergy(p, env.state()) + hanging - e0));
  }
  EXPECT_LE(worst / e0, 0.02) << "energy " << e0 << " J drifted by " << worst << " J";
  std::printf("energy drift over 10 s: %.3f %%\n", 100 * worst / e0);
}

TEST(CartPoleEnvTest, SpacesAndOptions) {
  const EnvSpec* spec = BuiltinEnvs().FindSpec("CartPoleSwingUp-v0");
  ASSERT_NE(spec, nullptr);
  EXPECT_EQ(spec->observation_space.dim(), 4);
  EXPECT_EQ(spec->action_space.dim(), 1);
  EXPECT_DOUBLE_EQ(spec->action_space.high[0], 20.0);
  EXPECT_DOUBLE_EQ(spec->observation_space.high[2], 2 * M_PI);
  EXPECT_DOUBLE_EQ(spec->dt, 0.01);
  EXPECT_EQ(spec->max_episode_steps, 3000);
  EXPECT_EQ(BuiltinEnvs().FindSpec("CartPoleSwingUpHome-v0")->max_episode_steps, 4000);

  std::unique_ptr<Env> pi =
      BuiltinEnvs().Make("CartPoleSwingUp-v0", {{"angle_wrap", std::string("pi")}});
  EXPECT_DOUBLE_EQ(pi->spec().observation_space.low[2], -M_PI);
  Eigen::VectorXd obs(4), start = Eigen::Vector4d(0, 0, 1.5 * M_PI, 0);
  pi->Reset(0, &start, obs, nullptr);
  EXPECT_NEAR(obs[2], -0.5 * M_PI, 1e-12);
  std::unique_ptr<Env> two_pi = BuiltinEnvs().Make("CartPoleSwingUp-v0", {});
  start << 0, 0, -0.25, 0;
  two_pi->Reset(0, &start, obs, nullptr);
  EXPECT_NEAR(obs[2], 2 * M_PI - 0.25, 1e-12);
  EXPECT_TRUE(two_pi->spec().observation_space.Contains(obs));

  ExpectInvalidOptions("CartPoleSwingUp-v0", {{"angle_wrap", std::string("degrees")}},
                       "two_pi | pi | none");
}

// Where Home ends (the flags of a terminated episode: env_contract_test.cc).
TEST(CartPoleEnvTest, HomeTerminatesPastTheTrack) {
  std::unique_ptr<Env> env = BuiltinEnvs().Make("CartPoleSwingUpHome-v0", {});
  Eigen::VectorXd obs(4), start = Eigen::Vector4d(2.3, 2.0, M_PI, 0);
  StepInfo info;
  double reward;
  bool terminated = false, truncated = false;
  env->Reset(0, &start, obs, &info);
  int steps = 0;
  while (!terminated && steps < 100) {
    env->Step(Eigen::VectorXd::Zero(1), obs, &reward, &terminated, &truncated, &info);
    ++steps;
  }
  EXPECT_TRUE(terminated);
  EXPECT_GT(std::abs(env->state()[0]), 2.4);
  EXPECT_LE(steps, 6);  // 0.1 m at 2 m/s is 5 control steps
}

// Exposes the success predicate to hand-made windows.
class CartPoleProbe : public CartPoleEnv {
 public:
  using CartPoleEnv::CartPoleEnv;
  using CartPoleEnv::IsSuccess;
};

TEST(CartPoleEnvTest, SuccessPredicateOnHandMadeTrajectories) {
  CartPoleProbe swing(CartPoleEnv::Task::kSwingUp, {});
  CartPoleProbe home(CartPoleEnv::Task::kSwingUpHome, {});
  Eigen::MatrixXd window = Eigen::MatrixXd::Zero(1000, 4);  // [x, xdot, theta, thetadot]
  // balanced upright with a small wobble, near 2 pi
  for (int i = 0; i < 1000; ++i) {
    window(i, 2) = 2 * M_PI + 0.05 * std::sin(0.1 * i);
    window(i, 3) = 0.5 * std::cos(0.1 * i);
  }
  EXPECT_TRUE(swing.IsSuccess(window));
  EXPECT_TRUE(home.IsSuccess(window));
  // the cart parked one metre out: fine for SwingUp, a failure for Home
  window.col(0).setConstant(1.0);
  EXPECT_TRUE(swing.IsSuccess(window));
  EXPECT_FALSE(home.IsSuccess(window));
  // spinning over the top: mean(cos - 1) far from 0
  for (int i = 0; i < 1000; ++i) {
    window(i, 2) = 0.05 * i;
    window(i, 3) = 5.0;
  }
  EXPECT_FALSE(swing.IsSuccess(window));
  // hanging at rest
  window.col(2).setConstant(M_PI);
  window.col(3).setZero();
  EXPECT_FALSE(swing.IsSuccess(window));
}

TEST(CartPoleEnvTest, RandomStartDistribution) {
  Eigen::VectorXd obs(4);
  // random starts [r3, r4, pi + r1, r2], r ~ N(0, 1)
  std::unique_ptr<Env> random =
      BuiltinEnvs().Make("CartPoleSwingUp-v0", {{"angle_wrap", std::string("none")}});
  Eigen::Vector4d sum = Eigen::Vector4d::Zero(), sum_sq = Eigen::Vector4d::Zero();
  const int n = 2000;
  for (int i = 0; i < n; ++i) {
    random->Reset(i, nullptr, obs, nullptr);
    const Eigen::Vector4d d = obs - Eigen::Vector4d(0, 0, M_PI, 0);
    sum += d;
    sum_sq += d.cwiseProduct(d);
  }
  for (int k = 0; k < 4; ++k) {
    EXPECT_NEAR(sum[k] / n, 0.0, 0.1) << k;
    EXPECT_NEAR(sum_sq[k] / n, 1.0, 0.1) << k;
  }
}

}  // namespace
}  // namespace demogym
