// The muscle and valve physics of MuscleArmReach-v0 against independent
// computations (root finding, RK4, mass balance), and what is specific to the
// env (spec values, grid, targets, its options and start checks, the success
// predicate, cost); the env contract shared by every env is in
// env_contract_test.cc.
#include "envs/muscle_arm.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "core/random.h"
#include "core/status.h"
#include "envs/common/registry.h"
#include "envs/muscle_pneumatics.h"
#include "tests/envs/env_testing.h"

namespace demogym {
namespace {

constexpr double kDeg = M_PI / 180.0;

// ---- independent re-statements of docs/design.md §4.3 (not the env's code) ----
struct Ref {
  double r0 = 0.01, l0 = 0.25, alpha0 = 25 * kDeg, k = 1.45, v_dead = 1e-5;
  double c = 1e-8, b_c = 0.3, x_lam = 0.999, rho0 = 1.185, t0 = 293.15;
  double n = 1.2, R = 287, T = 293, pa = 101.3e3, ps = 701.3e3;

  double Force(double p_gauge, double eps) const {
    const double a = 3 / std::pow(std::tan(alpha0), 2), b = 1 / std::pow(std::sin(alpha0), 2);
    return std::max(0.0, M_PI * r0 * r0 * p_gauge * (a * std::pow(1 - k * eps, 2) - b));
  }
  double Volume(double eps) const {
    const double l = 1 - eps;
    return M_PI * r0 * r0 * l0 / std::pow(std::sin(alpha0), 2) * l *
               (1 - l * l * std::pow(std::cos(alpha0), 2)) +
           v_dead;
  }
  // ISO 6358 from high pu to low pd (pu >= pd)
  double Flow(double pu, double pd) const {
    const double q = c * rho0 * pu * std::sqrt(t0 / T);
    auto sub = [&](double x) { return q * std::sqrt(1 - std::pow((x - b_c) / (1 - b_c), 2)); };
    const double x = pd / pu;
    if (x <= b_c) return q;
    if (x <= x_lam) return sub(x);
    return sub(x_lam) * (1 - x) / (1 - x_lam);
  }
  // dp/dt of a chamber at fixed volume V: filling from the supply or venting
  double Rate(double p, double v, bool filling) const {
    const double q = filling ? Flow(ps, p) : -Flow(p, pa);
    return n * R * T / v * q;
  }
};

double Rk4(const std::function<double(double)>& f, double y, double h, int steps) {
  for (int i = 0; i < steps; ++i) {
    const double k1 = f(y), k2 = f(y + 0.5 * h * k1), k3 = f(y + 0.5 * h * k2), k4 = f(y + h * k3);
    y += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return y;
}

double Bisect(const std::function<double(double)>& f, double lo, double hi) {
  double flo = f(lo);
  EXPECT_LT(flo * f(hi), 0.0) << "no sign change in [" << lo << ", " << hi << "]";
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi), fm = f(mid);
    if ((fm < 0) == (flo < 0)) {
      lo = mid;
      flo = fm;
    } else {
      hi = mid;
    }
  }
  return 0.5 * (lo + hi);
}

struct Episode {
  std::unique_ptr<MuscleArmEnv> env;
  Eigen::VectorXd obs = Eigen::VectorXd::Zero(5);
  StepInfo info;
  double reward = 0;
  bool terminated = false, truncated = false;

  explicit Episode(const Options& options, const Eigen::VectorXd& start, uint64_t seed = 0)
      : env(std::make_unique<MuscleArmEnv>(options)) {
    env->Reset(seed, &start, obs, &info);
  }
  void Step(double u) {
    env->Step(Eigen::VectorXd::Constant(1, u), obs, &reward, &terminated, &truncated, &info);
  }
};

Eigen::VectorXd Start(double theta, double p1, double p2, double theta_ref = 0,
                      double theta_dot = 0) {
  Eigen::VectorXd s(5);
  s << theta, theta_dot, p1, p2, theta_ref;
  return s;
}

// ---- muscle and valve laws ----
TEST(MusclePneumaticsTest, ForceLawConstantsAndMaximumContraction) {
  const MuscleParams m;
  EXPECT_NEAR(m.a(), 13.79673, 1e-4);
  EXPECT_NEAR(m.b(), 5.59891, 1e-4);
  const double eps_max = m.max_contraction();
  EXPECT_NEAR(eps_max, 0.250320, 1e-5);
  EXPECT_NEAR(m.a() * std::pow(1 - m.end_effect * eps_max, 2), m.b(), 1e-9);
  // zero at the maximum contraction at any pressure, and never negative
  const Ref ref;
  for (double p = -1.0; p <= 6.0; p += 0.25) {
    EXPECT_NEAR(MuscleForce(m, p * kBar, eps_max), 0.0, 1e-9) << p;
    for (double eps = -0.2; eps <= 0.8; eps += 0.01) {
      const double f = MuscleForce(m, p * kBar, eps);
      EXPECT_GE(f, 0.0);
      if (eps < eps_max) {
        EXPECT_NEAR(f, ref.Force(p * kBar, eps), 1e-9 * (1 + f));
      } else {
        EXPECT_EQ(f, 0.0) << "beyond eps_max at p " << p << " eps " << eps;
      }
    }
  }
  // 3 bar at eps0 = 0.1: pi r0^2 p [a (1 - 0.145)^2 - b] = 423 N
  EXPECT_NEAR(MuscleForce(m, 3 * kBar, 0.1), 423.0, 1.0);
}

TEST(MusclePneumaticsTest, VolumeFromBraidGeometry) {
  const MuscleParams m;
  const Ref ref;
  // the undeformed cylinder at eps = 0
  EXPECT_NEAR(MuscleVolume(m, 0.0), M_PI * 1e-4 * 0.25 + 1e-5, 1e-15);
  for (double eps = -0.1; eps <= 0.3; eps += 0.02) {
    EXPECT_NEAR(MuscleVolume(m, eps), ref.Volume(eps), 1e-15);
    const double fd = (MuscleVolume(m, eps + 1e-6) - MuscleVolume(m, eps - 1e-6)) / 2e-6;
    EXPECT_NEAR(MuscleVolumeSlope(m, eps), fd, 1e-9);
    EXPECT_GT(MuscleVolumeSlope(m, eps), 0.0);  // a muscle swells as it contracts
  }
}

TEST(MusclePneumaticsTest, ValveFlowBranches) {
  const ValveParams v;
  const Ref ref;
  const double pu = 701.3e3;
  // choked: C rho0 pu sqrt(T0/T); continuous at b_c and at the laminar ratio
  EXPECT_NEAR(ValveMassFlow(v, pu, 101.3e3, 293), 1e-8 * 1.185 * pu * std::sqrt(293.15 / 293),
              1e-12);
  EXPECT_NEAR(ValveMassFlow(v, pu, 0.3 * pu, 293), ValveMassFlow(v, pu, 0.3 * pu * (1 + 1e-9), 293),
              1e-9);
  EXPECT_NEAR(ValveMassFlow(v, pu, 0.999 * pu * (1 - 1e-12), 293),
              ValveMassFlow(v, pu, 0.999 * pu * (1 + 1e-12), 293), 1e-9);
  double last = 1e9;
  for (double x = 0.0; x <= 1.0 + 1e-12; x += 0.001) {
    const double q = ValveMassFlow(v, pu, x * pu, 293);
    EXPECT_NEAR(q, ref.Flow(pu, x * pu), 1e-12);
    EXPECT_LE(q, last + 1e-15);  // falls as the pressure ratio rises
    last = q;
  }
  EXPECT_EQ(ValveMassFlow(v, pu, pu, 293), 0.0);
  // reverse flow is the mirror image
  EXPECT_EQ(ValveMassFlow(v, 2e5, 5e5, 293), -ValveMassFlow(v, 5e5, 2e5, 293));
}

TEST(MusclePneumaticsTest, PwmOpenTimeIsDutyTimesPeriod) {
  for (double u : {1.0, 0.37, -0.73, 0.004, 0.0, -1.0}) {
    SCOPED_TRACE(u);
    EXPECT_NEAR(PwmOpenTime(u, 0.1, 0.0, 0.1), std::abs(u) * 0.1, 1e-15);
    // five 20 ms periods in 0.1 s: five open parts of |u| 20 ms
    EXPECT_NEAR(PwmOpenTime(u, 0.02, 0.0, 0.1), std::abs(u) * 0.1, 1e-15);
    // summed over 1 ms steps
    double sum = 0;
    for (int i = 0; i < 100; ++i) sum += PwmOpenTime(u, 0.1, i * 1e-3, (i + 1) * 1e-3);
    EXPECT_NEAR(sum, std::abs(u) * 0.1, 1e-15);
  }
  // open from the period's start: the first 37 ms of each period
  EXPECT_NEAR(PwmOpenTime(0.37, 0.1, 0.036, 0.037), 1e-3, 1e-15);
  EXPECT_NEAR(PwmOpenTime(0.37, 0.1, 0.0365, 0.0375), 0.5e-3, 1e-15);
  EXPECT_EQ(PwmOpenTime(0.37, 0.1, 0.037, 0.099), 0.0);
  ValveCommand m1, m2;
  PwmValves(0.5, &m1, &m2);
  EXPECT_TRUE(m1.inlet && !m1.exhaust && !m2.inlet && m2.exhaust);
  PwmValves(-0.5, &m1, &m2);
  EXPECT_TRUE(!m1.inlet && m1.exhaust && m2.inlet && !m2.exhaust);
  PwmValves(0.0, &m1, &m2);
  EXPECT_TRUE(!m1.inlet && !m1.exhaust && !m2.inlet && !m2.exhaust);
}

// (b) one chamber at fixed length charged through an open inlet follows the
// pressure ODE integrated independently (RK4, 10 us) within 1 %.
TEST(MusclePneumaticsTest, ChargingAtFixedLengthFollowsIndependentRk4) {
  const PneumaticParams pp;
  const Ref ref;
  const double v = MuscleVolume(pp.muscle, 0.1);
  ChamberState s{ref.pa, ref.pa * v / (ref.R * ref.T)};
  double p_ref = ref.pa, worst = 0;
  for (int ms = 1; ms <= 1000; ++ms) {
    ChamberRk4Step(pp, v, 0.0, {true, false}, 1e-3, &s);
    p_ref = Rk4([&](double p) { return ref.Rate(p, v, true); }, p_ref, 1e-5, 100);
    worst = std::max(worst, std::abs(s.p - p_ref) / (p_ref - ref.pa));
  }
  EXPECT_LE(worst, 0.01);
  EXPECT_NEAR(s.p, ref.ps, 100.0);  // full after 1 s
  std::printf("charging at fixed length: worst relative error %.2e\n", worst);
}

// (b) through the env: a very heavy arm (fixed length), u = 1 fills muscle 1
// and vents muscle 2; both follow the independent RK4 within 1 % of the swing.
TEST(MuscleArmPhysicsTest, EnvChargesAndVentsLikeIndependentRk4) {
  Episode run({{"arm_inertia", 1e6}}, Start(0, 0.0, 6.0));
  const Ref ref;
  const double v = ref.Volume(0.1);
  double p1 = ref.pa, p2 = ref.ps, worst = 0;
  for (int k = 1; k <= 10; ++k) {
    run.Step(1.0);
    p1 = Rk4([&](double p) { return ref.Rate(p, v, true); }, p1, 1e-5, 10000);
    p2 = Rk4([&](double p) { return ref.Rate(p, v, false); }, p2, 1e-5, 10000);
    worst = std::max(worst, std::abs(run.obs[2] * kBar + ref.pa - p1) / (ref.ps - ref.pa));
    worst = std::max(worst, std::abs(run.obs[3] * kBar + ref.pa - p2) / (ref.ps - ref.pa));
    if (k <= 3)
      std::printf("t %.1f s: p1 %.4f bar (ref %.4f), p2 %.4f bar (ref %.4f)\n", 0.1 * k, run.obs[2],
                  (p1 - ref.pa) / kBar, run.obs[3], (p2 - ref.pa) / kBar);
  }
  EXPECT_LT(std::abs(run.env->state()[0]), 1e-4);
  EXPECT_LE(worst, 0.01);
  std::printf("env charge/vent vs RK4: worst error %.2e of the 6 bar swing\n", worst);
}

// (a) with the valves closed the chambers are polytropic, p V^n = const, and
// the arm settles where r (F1 - F2) = 0 at those pressures (root by bisection).
TEST(MuscleArmPhysicsTest, ClosedValveEquilibriumIsTheForceBalanceRoot) {
  const Ref ref;
  const MuscleArmParams p;
  struct Case {
    double theta0, p1, p2;
  };
  for (const Case& c :
       {Case{0.0, 2.0, 4.0}, Case{0.3, 5.0, 1.0}, Case{-0.5, 3.0, 3.0}, Case{0.2, 0.5, 0.8}}) {
    SCOPED_TRACE(c.theta0);
    Episode run({{"max_episode_steps", 300.0}}, Start(c.theta0, c.p1, c.p2));
    for (int k = 0; k < 300; ++k) run.Step(0.0);
    const double theta = run.env->state()[0];
    EXPECT_LT(std::abs(run.env->state()[1]), 1e-6);  // at rest
    // predicted from the start alone: p_i(theta) = p_i0 (V_i0 / V_i(theta))^n
    auto e1 = [&](double th) { return 0.1 + 0.02 * th / 0.25; };
    auto e2 = [&](double th) { return 0.1 - 0.02 * th / 0.25; };
    auto pressure = [&](double p0, double eps0, double eps) {
      return (p0 * kBar + ref.pa) * std::pow(ref.Volume(eps0) / ref.Volume(eps), ref.n);
    };
    auto torque = [&](double th) {
      const double p1 = pressure(c.p1, e1(c.theta0), e1(th)) - ref.pa;
      const double p2 = pressure(c.p2, e2(c.theta0), e2(th)) - ref.pa;
      return 0.02 * (ref.Force(p1, e1(th)) - ref.Force(p2, e2(th)));
    };
    const double root = Bisect(torque, -0.99 * p.theta_max(), 0.99 * p.theta_max());
    EXPECT_NEAR(theta, root, 0.01 * kDeg);
    // and at the pressures the env ended with
    auto torque_final = [&](double th) {
      return 0.02 * (ref.Force(run.obs[2] * kBar, e1(th)) - ref.Force(run.obs[3] * kBar, e2(th)));
    };
    const double root_final = Bisect(torque_final, -0.99 * p.theta_max(), 0.99 * p.theta_max());
    EXPECT_NEAR(theta, root_final, 1e-3 * kDeg);
    EXPECT_NEAR(run.obs[2] * kBar + ref.pa, pressure(c.p1, e1(c.theta0), e1(theta)), 50.0);
    EXPECT_NEAR(run.obs[3] * kBar + ref.pa, pressure(c.p2, e2(c.theta0), e2(theta)), 50.0);
    std::printf("start %.2f rad, %.1f/%.1f bar: settled %.5f deg, force-balance root %.5f deg\n",
                c.theta0, c.p1, c.p2, theta / kDeg, root / kDeg);
  }
}

// (c) mass conservation: the chamber mass equals its start plus the mass
// that flowed in; for n = 1 (isothermal) it is also p V / (R T).
TEST(MuscleArmPhysicsTest, MassIsConservedUnderRandomPwm) {
  const Ref ref;
  const MuscleArmParams p;
  for (double n : {1.0, 1.2}) {
    SCOPED_TRACE(n);
    Episode run({{"polytropic_n", n}}, Start(0, 3.0, 3.0));
    const double m0[2] = {run.env->chamber(0).m, run.env->chamber(1).m};
    Rng rng(11);
    double worst_ideal = 0;
    for (int k = 0; k < 50; ++k) {
      run.Step(rng.Uniform(-1, 1));
      for (int i = 0; i < 2; ++i) {
        const ChamberState& c = run.env->chamber(i);
        EXPECT_NEAR(c.m, m0[i] + run.env->mass_in(i), 1e-12 * m0[i]);
        const double theta = run.env->state()[0];
        const double eps = i == 0 ? p.contraction1(theta) : p.contraction2(theta);
        const double ideal = c.p * ref.Volume(eps) / (ref.R * ref.T);
        worst_ideal = std::max(worst_ideal, std::abs(ideal - c.m) / c.m);
      }
    }
    EXPECT_GT(std::abs(run.env->mass_in(0)), 0.2 * m0[0]);  // air did flow
    if (n == 1.0) {
      EXPECT_LE(worst_ideal, 1e-3);
      std::printf("n = 1: |p V / (R T) - (m0 + int qm)| / m <= %.2e\n", worst_ideal);
    }
  }
  // n = 1.2: filling heats the chamber (T_c = p V / (R m) > T), venting cools it
  Episode run({}, Start(0, 3.0, 3.0));
  run.Step(0.5);
  const double v1 = ref.Volume(p.contraction1(run.env->state()[0]));
  const double v2 = ref.Volume(p.contraction2(run.env->state()[0]));
  const double t1 = run.env->chamber(0).p * v1 / (ref.R * run.env->chamber(0).m);
  const double t2 = run.env->chamber(1).p * v2 / (ref.R * run.env->chamber(1).m);
  EXPECT_GT(t1, ref.T + 1);
  EXPECT_LT(t2, ref.T - 1);
  std::printf("n = 1.2 after a 0.5 step: filled chamber %.1f K, vented %.1f K\n", t1, t2);
}

TEST(MuscleArmPhysicsTest, PressuresStayBetweenAtmosphereAndSupply) {
  double lo = 1e9, hi = -1e9;
  for (uint64_t seed : {1, 2, 3}) {
    Episode run({{"max_episode_steps", 300.0}}, Start(0, 3.0, 3.0));
    Rng rng(seed);
    for (int k = 0; k < 300; ++k) {
      run.Step(rng.Uniform(-1, 1));
      lo = std::min({lo, run.obs[2], run.obs[3]});
      hi = std::max({hi, run.obs[2], run.obs[3]});
    }
  }
  std::printf("random PWM, 3 x 30 s: p in [%.5f, %.5f] bar gauge\n", lo, hi);
  EXPECT_GE(lo, -0.005);
  EXPECT_LE(hi, 6.005);
  EXPECT_LT(lo, 0.5);  // the pressures did swing across the range
  EXPECT_GT(hi, 5.5);
}

TEST(MuscleArmPhysicsTest, DutyMapsToOpenValveTimeExactly) {
  for (double period : {0.1, 0.02, 0.001}) {
    for (double u : {0.37, -0.73, 1.0, 0.0045, 0.0, -1.0}) {
      SCOPED_TRACE(period);
      SCOPED_TRACE(u);
      Episode run({{"pwm_period", period}}, Start(0, 3.0, 3.0));
      run.Step(u);
      const double on = std::abs(u) * 0.1;
      const MuscleArmEnv& e = *run.env;
      EXPECT_NEAR(e.inlet_open_time(0), u > 0 ? on : 0.0, 1e-14);
      EXPECT_NEAR(e.exhaust_open_time(1), u > 0 ? on : 0.0, 1e-14);
      EXPECT_NEAR(e.inlet_open_time(1), u < 0 ? on : 0.0, 1e-14);
      EXPECT_NEAR(e.exhaust_open_time(0), u < 0 ? on : 0.0, 1e-14);
      // with u = 0 nothing flows
      if (u == 0.0) {
        EXPECT_EQ(e.mass_in(0), 0.0);
      }
    }
  }
}

// Bullet against the reference model (RK4, 0.1 ms) under a PWM sequence, at
// the env's parameters (`options`; the reference takes the env's params()).
void ExpectBulletAgreesWithTheReference(const Options& options) {
  const std::vector<double> us = {1.0, 0.6, 0.0, -0.3, -1.0, 0.0, 0.2, 0.8, -0.5, 0.0};
  Episode run(options, Start(0, 3.0, 3.0));
  const MuscleArmParams p = run.env->params();
  const double pa = p.pneumatic.gas.atmosphere;
  Eigen::Vector4d x(0, 0, 3 * kBar + pa, 3 * kBar + pa);
  double worst_theta = 0, worst_p = 0;
  for (double u : us) {
    run.Step(u);
    ValveCommand m1, m2;
    PwmValves(u, &m1, &m2);
    const ValveCommand closed;
    const int on = static_cast<int>(std::lround(std::abs(u) * 1000));
    for (int i = 0; i < 1000; ++i) {
      x = i < on ? MuscleArmRk4Step(p, x, m1, m2, 1e-4)
                 : MuscleArmRk4Step(p, x, closed, closed, 1e-4);
    }
    worst_theta = std::max(worst_theta, std::abs(run.env->state()[0] - x[0]));
    worst_p = std::max(worst_p, std::abs(run.obs[2] * kBar + pa - x[2]) / kBar);
    worst_p = std::max(worst_p, std::abs(run.obs[3] * kBar + pa - x[3]) / kBar);
  }
  std::printf("Bullet vs reference over 1 s of PWM: |dtheta| <= %.2e rad, |dp| <= %.2e bar\n",
              worst_theta, worst_p);
  EXPECT_LE(worst_theta, 0.2 * kDeg);
  EXPECT_LE(worst_p, 0.02);
}

TEST(MuscleArmPhysicsTest, BulletAgreesWithTheReferenceModel) {
  ExpectBulletAgreesWithTheReference({});
}

// The physical options of the robustness axes (docs/design.md §3.3) reach
// Bullet and the reference alike, and move the full-duty step the way the
// equations say: a larger J (J thetaddot = tau) or a lower supply (slower
// charging, less force) makes the arm slower to reach 30 deg. J matters
// little here: with b_v = 10 N m s/rad the mechanical time constant J / b_v
// is 0.01-0.03 s against the 0.4 s the chambers take to charge.
TEST(MuscleArmPhysicsTest, PhysicalOptionsReachBulletAndTheReferenceAlike) {
  const Options other = {{"arm_inertia", 0.2}, {"supply_pressure_kpa", 500.0}};
  ExpectBulletAgreesWithTheReference(other);
  EXPECT_EQ(MuscleArmEnv(other).params().inertia, 0.2);
  EXPECT_EQ(MuscleArmEnv(other).params().pneumatic.gas.supply_gauge, 500e3);
  // env steps (0.1 s) until theta >= 30 deg under u = 1 from rest at 3 bar
  auto steps_to_30 = [](const Options& o) {
    Episode run(o, Start(0, 3.0, 3.0));
    int k = 0;
    while (run.env->state()[0] < 30 * kDeg && k < 100) {
      run.Step(1.0);
      ++k;
    }
    return k;
  };
  // the reference's time to 30 deg [s]
  auto reference_t30 = [](const Options& o) {
    const MuscleArmParams p = MuscleArmEnv(o).params();
    const double pa = p.pneumatic.gas.atmosphere;
    Eigen::Vector4d x(0, 0, 3 * kBar + pa, 3 * kBar + pa);
    ValveCommand m1, m2;
    PwmValves(1.0, &m1, &m2);
    for (int i = 1; i <= 50000; ++i) {
      x = MuscleArmRk4Step(p, x, m1, m2, 1e-4);
      if (x[0] >= 30 * kDeg) return i * 1e-4;
    }
    return -1.0;
  };
  const double t0 = reference_t30({}), t_heavy = reference_t30({{"arm_inertia", 0.3}});
  const double t_low = reference_t30({{"supply_pressure_kpa", 400.0}});
  std::printf(
      "full-duty step to 30 deg (reference): nominal %.3f s, J 0.3 %.3f s, supply 400 kPa "
      "%.3f s; env steps %d / %d / %d\n",
      t0, t_heavy, t_low, steps_to_30({}), steps_to_30({{"arm_inertia", 0.3}}),
      steps_to_30({{"supply_pressure_kpa", 400.0}}));
  EXPECT_GT(t_heavy, t0 + 0.005);
  EXPECT_GT(t_low, t0 + 0.1);
  EXPECT_GE(steps_to_30({{"arm_inertia", 0.3}}), steps_to_30({}));
  EXPECT_GT(steps_to_30({{"supply_pressure_kpa", 400.0}}), steps_to_30({}));
}

// docs/design.md §4.3 calibration: a full-duty step from rest reaches 30 deg in
// 0.3-1 s, without oscillation (monotone until the stop); a pulse then
// valves closed settles without sustained oscillation.
TEST(MuscleArmPhysicsTest, FullDutyStepCalibration) {
  MuscleArmEnv probe(Options{});
  const MuscleArmParams& p = probe.params();
  Eigen::Vector4d x(0, 0, 3 * kBar + 101.3e3, 3 * kBar + 101.3e3);
  ValveCommand m1, m2;
  PwmValves(1.0, &m1, &m2);
  double t30 = -1, last = 0;
  bool monotone = true;
  for (int i = 1; i <= 20000 && x[0] < 0.99 * p.theta_max(); ++i) {
    x = MuscleArmRk4Step(p, x, m1, m2, 1e-4);
    monotone = monotone && x[0] >= last - 1e-12;
    last = x[0];
    if (t30 < 0 && x[0] >= 30 * kDeg) t30 = i * 1e-4;
  }
  std::printf("full-duty step (reference): 30 deg after %.3f s\n", t30);
  EXPECT_GE(t30, 0.3);
  EXPECT_LE(t30, 1.0);
  EXPECT_TRUE(monotone);

  // the env: same at 0.1 s resolution, monotone towards the stop (muscle 2
  // vented exerts nothing, F1 vanishes at eps_max: the approach is
  // asymptotic) and never beyond it
  Episode run({}, Start(0, 3.0, 3.0));
  std::vector<double> theta = {0.0};
  for (int k = 0; k < 30; ++k) {
    run.Step(1.0);
    theta.push_back(run.env->state()[0]);
  }
  int first = 0;
  while (theta[first] < 30 * kDeg) ++first;
  EXPECT_LE(std::abs(first * 0.1 - t30), 0.1);
  for (size_t k = 1; k < theta.size(); ++k) EXPECT_GE(theta[k], theta[k - 1] - 1e-9);
  EXPECT_GT(theta.back(), 90 * kDeg);
  EXPECT_LE(theta.back(), p.theta_max());
  std::printf("env full-duty step theta(t) [deg]:");
  for (int k = 1; k <= 10; ++k) std::printf(" %.1f", theta[k] / kDeg);
  std::printf(" ... %.1f at 3 s\n", theta.back() / kDeg);

  // pulse u = 0.3 for one period, then closed: no overshoot to speak of, no
  // oscillation, at rest after 6 s
  Episode pulse({{"max_episode_steps", 100.0}}, Start(0, 3.0, 3.0));
  pulse.Step(0.3);
  double peak = 0, last_rate = 0;
  int reversals = 0;
  for (int k = 0; k < 60; ++k) {
    pulse.Step(0.0);
    const double rate = pulse.env->state()[1];
    reversals += (rate > 0) != (last_rate > 0) && k > 0;
    last_rate = rate;
    peak = std::max(peak, pulse.env->state()[0]);
  }
  const double final_theta = pulse.env->state()[0];
  EXPECT_GT(final_theta, 5 * kDeg);
  EXPECT_LE(peak - final_theta, 0.01 * final_theta);
  EXPECT_LE(reversals, 1);
  EXPECT_LT(std::abs(last_rate), 1e-3);
  std::printf("0.3 pulse then closed: settles at %.2f deg, peak %.2f deg, %d rate reversals\n",
              final_theta / kDeg, peak / kDeg, reversals);
}

// seed 003 Fig. 13: the output does not follow the input proportionally.
TEST(MuscleArmPhysicsTest, StepSignatureIsNotProportional) {
  double at[2][3];
  const double us[2] = {0.3, 1.0};
  for (int j = 0; j < 2; ++j) {
    Episode run({}, Start(0, 3.0, 3.0));
    for (int k = 1; k <= 20; ++k) {
      run.Step(us[j]);
      if (k == 3) at[j][0] = run.env->state()[0];
      if (k == 5) at[j][1] = run.env->state()[0];
      if (k == 20) at[j][2] = run.env->state()[0];
    }
    std::printf("u = %.1f: theta(0.3 s) %.1f deg, theta(0.5 s) %.1f deg, theta(2 s) %.1f deg\n",
                us[j], at[j][0] / kDeg, at[j][1] / kDeg, at[j][2] / kDeg);
  }
  // 0.3 moves the arm far more than 0.3 x the full-duty response, and both
  // head for the same end (the stop): the final angle does not follow u
  EXPECT_GT(at[0][0], 0.5 * at[1][0]);
  EXPECT_GT(at[0][1], 0.5 * at[1][1]);
  EXPECT_NEAR(at[0][2], at[1][2], 5 * kDeg);
}

// ---- the env contract ----
TEST(MuscleArmEnvTest, SpacesOptionsAndGrid) {
  const EnvSpec* spec = BuiltinEnvs().FindSpec("MuscleArmReach-v0");
  ASSERT_NE(spec, nullptr);
  EXPECT_EQ(spec->observation_space.dim(), 5);
  EXPECT_EQ(spec->action_space.dim(), 1);
  EXPECT_EQ(spec->action_space.low[0], -1.0);
  EXPECT_EQ(spec->action_space.high[0], 1.0);
  EXPECT_DOUBLE_EQ(spec->dt, 0.1);
  EXPECT_EQ(spec->max_episode_steps, 100);
  EXPECT_EQ(spec->observation_space.units[2], "bar");

  std::unique_ptr<Env> env = BuiltinEnvs().Make("MuscleArmReach-v0", {});
  EXPECT_EQ(env->success_window_steps(), 20);
  const std::vector<Eigen::VectorXd> grid = env->ExecutionGrid();
  ASSERT_EQ(grid.size(), 36u);
  EXPECT_NEAR(grid.front()[4], -50 * kDeg, 1e-12);
  EXPECT_NEAR(grid.back()[4], 50 * kDeg, 1e-12);
  for (int k = 0; k < 36; ++k) {
    EXPECT_NEAR(grid[k][4], (-50 + 100.0 * k / 35) * kDeg, 1e-12);
    EXPECT_EQ(grid[k].head(4), Eigen::Vector4d(0, 0, 3, 3));
  }
  EXPECT_EQ(env->FixedInitialState(), Start(0, 3, 3, 30 * kDeg));

  // random targets U(-50, 50) deg; the reference is never noisy
  std::unique_ptr<Env> noisy = BuiltinEnvs().Make("MuscleArmReach-v0", {{"sensor_noise_deg", 1.0}});
  Eigen::VectorXd obs(5);
  StepInfo info;
  double lo = 1, hi = -1, sum = 0;
  for (int i = 0; i < 1000; ++i) {
    noisy->Reset(i, nullptr, obs, &info);
    EXPECT_EQ(obs[4], info.state[4]);
    EXPECT_NE(obs[0], 0.0);  // theta is
    lo = std::min(lo, obs[4]);
    hi = std::max(hi, obs[4]);
    sum += obs[4];
  }
  EXPECT_LT(lo, -48 * kDeg);
  EXPECT_GT(hi, 48 * kDeg);
  EXPECT_GE(lo, -50 * kDeg);
  EXPECT_LE(hi, 50 * kDeg);
  EXPECT_NEAR(sum / 1000, 0.0, 0.05);
}

TEST(MuscleArmEnvTest, BadOptionsAndStatesAreClearErrors) {
  const std::string id = "MuscleArmReach-v0";
  ExpectInvalidOptions(id, {{"pulley_radius", 0.0}}, "option 'pulley_radius'");
  ExpectInvalidOptions(id, {{"pulley_radius", -0.02}}, "must lie in [0.0001, 1]");
  ExpectInvalidOptions(id, {{"supply_pressure_kpa", -600.0}}, "option 'supply_pressure_kpa'");
  ExpectInvalidOptions(id, {{"atmosphere_kpa", 0.0}}, "option 'atmosphere_kpa'");
  ExpectInvalidOptions(id, {{"initial_pressure_bar", -0.5}}, "option 'initial_pressure_bar'");
  ExpectInvalidOptions(id, {{"initial_pressure_bar", 7.0}}, "option 'initial_pressure_bar'");
  ExpectInvalidOptions(id, {{"braid_angle_deg", 60.0}}, "option 'braid_angle_deg'");
  ExpectInvalidOptions(id, {{"pre_contraction", 0.3}},
                       "option 'pre_contraction' of MuscleArmReach-v0 must "
                       "lie in [0, eps_max)");
  ExpectInvalidOptions(id, {{"pwm_period", 0.03}}, "option 'pwm_period'");
  ExpectInvalidOptions(id, {{"pwm_period", 0.0105}}, "whole multiple of physics_dt");
  ExpectInvalidOptions(id, {{"critical_ratio", 1.2}}, "option 'critical_ratio'");
  ExpectInvalidOptions(id, {{"sonic_conductance", 0.0}}, "option 'sonic_conductance'");
  ExpectInvalidOptions(id, {{"arm_inertia", 0.0}}, "option 'arm_inertia'");
  ExpectInvalidOptions(id, {{"arm_friction", -1.0}}, "option 'arm_friction'");
  ExpectInvalidOptions(id, {{"polytropic_n", 0.5}}, "option 'polytropic_n'");
  ExpectInvalidOptions(id, {{"target_range_deg", 200.0}}, "option 'target_range_deg'");

  // starts beyond the joint stops or with a negative pressure
  std::unique_ptr<Env> env = BuiltinEnvs().Make(id, {});
  Eigen::VectorXd obs(5);
  for (const Eigen::VectorXd& s : {Start(2.0, 3, 3), Start(0, -1.5, 3), Start(0, 3, -2)}) {
    SCOPED_TRACE(s.transpose());
    ExpectError([&] { env->Reset(0, &s, obs, nullptr); }, ErrorCode::kInvalidArgument,
                "MuscleArmReach-v0 start");
  }
}

class MuscleArmProbe : public MuscleArmEnv {
 public:
  using MuscleArmEnv::IsSuccess;
  using MuscleArmEnv::MuscleArmEnv;
};

TEST(MuscleArmEnvTest, SuccessPredicateOnHandMadeWindows) {
  MuscleArmProbe env(Options{});
  Eigen::MatrixXd w = Eigen::MatrixXd::Zero(20, 5);
  w.col(4).setConstant(0.5);
  w.col(0).setConstant(0.5 + 0.9 * kDeg);
  EXPECT_TRUE(env.IsSuccess(w));
  w.col(0).setConstant(0.5 - 1.1 * kDeg);
  EXPECT_FALSE(env.IsSuccess(w));  // mean off by 1.1 deg
  for (int i = 0; i < 20; ++i) w(i, 0) = 0.5 + (i % 2 ? 1.2 : -1.2) * kDeg;
  EXPECT_FALSE(env.IsSuccess(w));  // mean 0, std 1.2 deg
  for (int i = 0; i < 20; ++i) w(i, 0) = 0.5 + (i % 2 ? 0.8 : -0.8) * kDeg;
  EXPECT_TRUE(env.IsSuccess(w));
}

// An over-limit duty is clipped to full duty: the inlet is open for the whole
// period (the clipping flags: env_contract_test.cc).
TEST(MuscleArmEnvTest, OverLimitDutyOpensTheInletForTheWholePeriod) {
  Episode over({}, Start(0, 3, 3));
  over.Step(2.5);
  EXPECT_NEAR(over.env->inlet_open_time(0), 0.1, 1e-14);
}

TEST(MuscleArmEnvTest, OneEpisodeIsCheap) {
  Episode run({}, Start(0, 3, 3));
  const auto t0 = std::chrono::steady_clock::now();
  Rng rng(3);
  for (int k = 0; k < 100; ++k) run.Step(rng.Uniform(-1, 1));
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("one 10 s episode (10,000 internal steps): %.2f ms\n", ms);
  EXPECT_LT(ms, 250.0);  // target < 50 ms; generous for loaded test machines
}

}  // namespace
}  // namespace demogym
