// The Bullet FlexArm-v0 against its Eigen reference (flexarm_reference.h):
// free-vibration mode frequencies, energy conservation and the work-energy
// balance, a 9 s bang-bang trajectory and its step convergence, the damping
// of the first mode, the u -> -u mirror, the joint-2 stop, and what is
// specific to the env (sensors, options, success). The env contract shared by
// every env is in env_contract_test.cc; numbers are printed for the docs.
#include "envs/flexarm.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "envs/common/multibody_stepper.h"
#include "envs/common/registry.h"
#include "tests/envs/env_testing.h"

namespace demogym {
namespace {

// The bang-bang excitation of docs/design.md §4.4 [V]: hub 1 +-0.7 V doublets
// (T = 0.5 s) at 0.5 (+-), 3.5 (-+), 6.5 s (+-); hub 2 +-0.5 V doublets
// (T = 0.4 s) at 1, 3, 5, 7 s with alternating signs. A doublet is +A for T, then -A for T.
Eigen::Vector2d Excitation(double t) {
  auto doublet = [t](double start, double period, double amplitude) {
    if (t < start || t >= start + 2 * period) return 0.0;
    return t < start + period ? amplitude : -amplitude;
  };
  const double u1 = doublet(0.5, 0.5, 0.7) + doublet(3.5, 0.5, -0.7) + doublet(6.5, 0.5, 0.7);
  const double u2 = doublet(1.0, 0.4, 0.5) + doublet(3.0, 0.4, -0.5) + doublet(5.0, 0.4, 0.5) +
                    doublet(7.0, 0.4, -0.5);
  return Eigen::Vector2d(u1, u2);
}

// The env's internal step (physics_dt default, velocity Verlet) [s]; the
// hand-stepped checks below use it.
constexpr double kStep = 4e-4;

// Noise-free sensors, so that observations are the model's values.
Options Exact(Options o = {}) {
  o["accel_noise_std"] = 0.0;
  o["encoder_cpr"] = 0.0;
  return o;
}

// Undamped, frictionless parameters.
FlexArmParams Undamped() {
  FlexArmParams p;
  p.damping_beta = 0;
  p.friction1 = p.friction2 = 0;
  return p;
}

// One episode of the env under u(t); rows: [theta1, theta2, a1, a2] per control step.
Eigen::MatrixXd RunEnv(const Options& options, int steps, double sign = 1.0,
                       Eigen::MatrixXd* states = nullptr) {
  FlexArmEnv env(Exact(options));
  Eigen::VectorXd obs(env.obs_dim()), start = env.FixedInitialState();
  StepInfo info;
  env.Reset(0, &start, obs, &info);
  Eigen::MatrixXd out(steps, 4);
  if (states != nullptr) states->resize(steps, env.spec().state_dim);
  double reward;
  bool terminated, truncated;
  for (int k = 0; k < steps; ++k) {
    const Eigen::VectorXd u = sign * Excitation(k * env.spec().dt);
    env.Step(u, obs, &reward, &terminated, &truncated, &info);
    out.row(k) << obs[0], obs[2], obs[4], obs[5];
    if (states != nullptr) states->row(k) = env.state().transpose();
  }
  return out;
}

// The reference under the same u(t), RK4 at h, sampled like RunEnv.
Eigen::MatrixXd RunReference(const FlexArmModel& model, const Eigen::Vector2d& kt, int steps,
                             double h) {
  const int n = model.dofs(), sub = static_cast<int>(std::lround(0.01 / h));
  Eigen::VectorXd x = Eigen::VectorXd::Zero(2 * n);
  Eigen::MatrixXd out(steps, 4);
  for (int k = 0; k < steps; ++k) {
    const Eigen::Vector2d tau = kt.cwiseProduct(Excitation(k * 0.01));
    for (int s = 0; s < sub; ++s) x = model.Rk4Step(x, tau, h);
    const Eigen::VectorXd qdd = model.Acceleration(x.head(n), x.tail(n), tau);
    const Eigen::Vector2d a =
        FlexArmTipAccelerations(model.params(), model.chain(), x.head(n), x.tail(n), qdd);
    out.row(k) << x[0], x[model.params().theta2_index()], a[0], a[1];
  }
  return out;
}

// The env's plant stepped by hand, one internal step at a time: the same
// joint torques (FlexArmModel::AppliedForces) and stepper as FlexArmEnv.
struct HandStepped {
  FlexArmModel model;
  std::unique_ptr<BulletWorld> world;
  MultibodyStepper stepper;
  Eigen::VectorXd q, qd;
  explicit HandStepped(const FlexArmParams& p, MultibodyScheme scheme = MultibodyScheme::kVerlet)
      : model(p),
        world(MakeFlexArmWorld(model)),
        stepper(world.get(), model.dofs(), scheme),
        q(model.dofs()),
        qd(model.dofs()) {}
  void Set(const Eigen::VectorXd& q0, const Eigen::VectorXd& qd0) {
    q = q0;
    qd = qd0;
    world->SetJointState(q, qd);
  }
  // one internal step; returns the non-conservative work done (drives,
  // dampers, friction: the applied force less its q-only part), the mean of
  // the stages' forces (the step's impulse / h) times the displacement
  double Step(const Eigen::Vector2d& tau, double h) {
    Eigen::VectorXd f_nc_sum = Eigen::VectorXd::Zero(q.size());
    int stages = 0;
    const JointTorqueFunction torques = [&](const Eigen::VectorXd& qs, const Eigen::VectorXd& qds,
                                            Eigen::VectorXd* f) {
      *f = model.AppliedForces(qs, qds, tau);
      f_nc_sum += *f - model.AppliedForces(qs, Eigen::VectorXd::Zero(qs.size()), {0, 0});
      ++stages;
    };
    const Eigen::VectorXd q_old = q;
    stepper.Step(torques, h);
    world->GetJointState(q, qd);
    return (f_nc_sum / stages).dot(q - q_old);
  }
  Eigen::VectorXd x() const {
    Eigen::VectorXd s(2 * q.size());
    s << q, qd;
    return s;
  }
};

// The free-hub elastic modes at q = 0: columns M-orthonormal (v' M v = 1),
// ascending, the two rigid-body modes dropped; `omega` their frequencies [rad/s].
Eigen::MatrixXd ElasticModes(const FlexArmModel& model, Eigen::VectorXd* omega) {
  const FlexArmLinearModel lin = model.Linearise(0.0);
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> eig(lin.K, lin.M);
  const int n = model.dofs();
  *omega = eig.eigenvalues().tail(n - 2).cwiseSqrt();
  return eig.eigenvectors().rightCols(n - 2);
}

// A mode shape scaled to a largest joint angle of `amplitude` [rad].
Eigen::VectorXd Shape(const Eigen::MatrixXd& modes, int k, double amplitude) {
  return amplitude * modes.col(k) / modes.col(k).cwiseAbs().maxCoeff();
}

// Angular frequency of a sampled sinusoid (Prony: y[k+1] + y[k-1] = 2 cos(w dt) y[k]).
double ProneFrequency(const std::vector<double>& y, double dt) {
  double num = 0, den = 0;
  for (size_t k = 1; k + 1 < y.size(); ++k) {
    num += y[k] * (y[k + 1] + y[k - 1]);
    den += 2 * y[k] * y[k];
  }
  return std::acos(num / den) / dt;
}

TEST(FlexArmTest, BulletFreeVibrationHasTheReferenceModes) {
  // undamped free vibration in a mix of the first three free-hub modes,
  // projected onto each mode shape, frequency by a Prony fit
  HandStepped arm(Undamped());
  Eigen::VectorXd omega;
  const Eigen::MatrixXd modes = ElasticModes(arm.model, &omega);
  const Eigen::MatrixXd m0 = arm.model.Linearise(0.0).M;
  const int n = arm.model.dofs();
  arm.Set(Shape(modes, 0, 0.004) + Shape(modes, 1, 0.004) + Shape(modes, 2, 0.004),
          Eigen::VectorXd::Zero(n));
  const double h = kStep, sample = 5 * h;
  std::vector<std::vector<double>> eta(3);
  for (int s = 0; s < 2500; ++s) {
    if (s % 5 == 0) {
      for (int k = 0; k < 3; ++k) eta[k].push_back(modes.col(k).dot(m0 * arm.q));
    }
    arm.Step({0, 0}, h);
  }
  for (int k = 0; k < 3; ++k) {
    const double bullet = ProneFrequency(eta[k], sample) / (2 * M_PI);
    const double reference = omega[k] / (2 * M_PI);
    std::printf("free-hub mode %d: Bullet %.4f Hz, reference %.4f Hz, error %+.4f %%\n", k + 1,
                bullet, reference, 100 * (bullet / reference - 1));
    EXPECT_NEAR(bullet, reference, 0.005 * reference);
  }
}

// The physical options of the robustness axes (docs/design.md §3.3): a
// payload at link 2's tip and a heavier motor-2 assembly reach the model that
// both Bullet and the reference are built from; the mass lowers every
// elastic mode (Rayleigh: the kinetic energy of each mode grows, the
// strain energy does not), and Bullet's free vibration still has the
// reference's modes.
TEST(FlexArmTest, PayloadAndMotorMassReachBulletAndTheReferenceAlike) {
  const FlexArmEnv nominal(Exact()), loaded(Exact({{"payload_mass", 0.1}, {"motor2_mass", 0.6}}));
  EXPECT_DOUBLE_EQ(loaded.params().tip2_mass, 0.11);
  EXPECT_EQ(loaded.params().tip1_mass, 0.01);
  EXPECT_EQ(loaded.params().motor2_mass, 0.6);
  EXPECT_EQ(nominal.params().tip2_mass, 0.01);  // default: bit for bit today's value
  Eigen::VectorXd w0, w1;
  ElasticModes(nominal.model(), &w0);
  ElasticModes(loaded.model(), &w1);
  for (int k = 0; k < 3; ++k) EXPECT_LT(w1[k], w0[k]) << "mode " << k + 1;
  EXPECT_LT(w1[0], 0.9 * w0[0]);  // the first mode moves most (measured 11.24 -> 9.26 Hz)
  FlexArmParams p = loaded.params();
  p.damping_beta = 0;
  p.friction1 = p.friction2 = 0;
  HandStepped arm(p);
  Eigen::VectorXd omega;
  const Eigen::MatrixXd modes = ElasticModes(arm.model, &omega);
  const Eigen::MatrixXd m0 = arm.model.Linearise(0.0).M;
  arm.Set(Shape(modes, 0, 0.004) + Shape(modes, 1, 0.004), Eigen::VectorXd::Zero(arm.model.dofs()));
  std::vector<std::vector<double>> eta(2);
  for (int s = 0; s < 2500; ++s) {
    if (s % 5 == 0) {
      for (int k = 0; k < 2; ++k) eta[k].push_back(modes.col(k).dot(m0 * arm.q));
    }
    arm.Step({0, 0}, kStep);
  }
  for (int k = 0; k < 2; ++k) {
    const double bullet = ProneFrequency(eta[k], 5 * kStep) / (2 * M_PI);
    std::printf("loaded free-hub mode %d: Bullet %.4f Hz, reference %.4f Hz (nominal %.4f Hz)\n",
                k + 1, bullet, omega[k] / (2 * M_PI), w0[k] / (2 * M_PI));
    EXPECT_NEAR(bullet, omega[k] / (2 * M_PI), 0.005 * omega[k] / (2 * M_PI));
  }
  ExpectInvalidOptions("FlexArm-v0", {{"payload_mass", -0.1}}, "option 'payload_mass'");
}

// Energy of undamped, unforced free vibration in modes 1 + 2, each with a
// largest joint angle `amp` [rad], sampled every 10 ms as E/E0 - 1.
struct EnergyRecord {
  double worst = 0;       // max |E/E0 - 1|
  double first_mean = 0;  // mean of E/E0 - 1 over the first and the last quarter
  double last_mean = 0;
  double trend() const { return last_mean - first_mean; }
};

EnergyRecord UndampedEnergy(double amp, double h, double seconds, MultibodyScheme scheme) {
  HandStepped arm(Undamped(), scheme);
  Eigen::VectorXd omega;
  const Eigen::MatrixXd modes = ElasticModes(arm.model, &omega);
  arm.Set(Shape(modes, 0, amp) + Shape(modes, 1, amp), Eigen::VectorXd::Zero(arm.model.dofs()));
  const double e0 = arm.model.Energy(arm.x());
  const int steps = static_cast<int>(std::lround(seconds / h));
  const int every = static_cast<int>(std::lround(0.01 / h));
  std::vector<double> dev;
  for (int s = 1; s <= steps; ++s) {
    arm.Step({0, 0}, h);
    if (s % every == 0) dev.push_back(arm.model.Energy(arm.x()) / e0 - 1);
  }
  EnergyRecord r;
  const int quarter = static_cast<int>(dev.size()) / 4;
  for (int k = 0; k < static_cast<int>(dev.size()); ++k) {
    r.worst = std::max(r.worst, std::abs(dev[k]));
    if (k < quarter) r.first_mean += dev[k] / quarter;
    if (k >= static_cast<int>(dev.size()) - quarter) r.last_mean += dev[k] / quarter;
  }
  return r;
}

TEST(FlexArmTest, BulletConservesEnergyUndampedAndClosesTheWorkBalance) {
  // the env's step
  const FlexArmEnv env(Exact());
  for (const OptionSpec& o : env.spec().options) {
    if (o.name == "physics_dt") {
      EXPECT_EQ(std::get<double>(o.default_value), kStep);
    }
  }
  // 20 s at 20 mrad joint angles: velocity Verlet has no
  // first-order drift (Bullet's own step loses 4.6 % here, with a trend)
  const EnergyRecord verlet = UndampedEnergy(0.02, kStep, 20.0, MultibodyScheme::kVerlet);
  // Bullet's own step at the 0.2 ms it needs (omega_max h <= 0.5)
  const EnergyRecord euler = UndampedEnergy(0.02, 2e-4, 20.0, MultibodyScheme::kSemiImplicitEuler);
  std::printf(
      "undamped 20 s at 20 mrad: Verlet (0.4 ms) max |E/E0 - 1| = %.2e, trend (last 5 s - first "
      "5 s mean) %+.2e; Bullet's semi-implicit Euler (0.2 ms) %.2e, trend %+.2e\n",
      verlet.worst, verlet.trend(), euler.worst, euler.trend());
  EXPECT_LE(verlet.worst, 1e-3);
  EXPECT_LE(std::abs(verlet.trend()), 1e-4);
  EXPECT_GT(euler.worst, 1e-2);  // the check sees the first-order drift
  EXPECT_GT(std::abs(euler.trend()), 1e-2);
  // second order: the energy error falls ~4x when the step halves
  const EnergyRecord coarse = UndampedEnergy(0.02, kStep, 2.5, MultibodyScheme::kVerlet);
  const EnergyRecord fine = UndampedEnergy(0.02, kStep / 2, 2.5, MultibodyScheme::kVerlet);
  std::printf("2.5 s at 20 mrad: max |E/E0 - 1| %.2e (0.4 ms), %.2e (0.2 ms), ratio %.2f\n",
              coarse.worst, fine.worst, coarse.worst / fine.worst);
  EXPECT_GT(coarse.worst / fine.worst, 3.0);
  EXPECT_LT(coarse.worst / fine.worst, 5.0);
  // forced and damped: E(T) - E(0) = the work of the drives, dampers and friction
  {
    HandStepped arm{FlexArmParams()};
    arm.Set(Eigen::VectorXd::Zero(arm.model.dofs()), Eigen::VectorXd::Zero(arm.model.dofs()));
    const Eigen::Vector2d kt(0.15, 0.026);
    double work = 0, drive = 0;
    for (int s = 0; s < 10000; ++s) {  // 4 s: one doublet on each hub
      const Eigen::Vector2d tau = kt.cwiseProduct(Excitation(s * kStep));
      const int i2 = arm.model.params().theta2_index();
      const double q1 = arm.q[0], q2 = arm.q[i2];
      work += arm.Step(tau, kStep);
      drive += std::abs(tau[0] * (arm.q[0] - q1)) + std::abs(tau[1] * (arm.q[i2] - q2));
    }
    const double e = arm.model.Energy(arm.x());
    const double gap = std::abs(e - work) / drive;
    std::printf(
        "Bullet forced+damped 4 s: E = %.5f J, work = %.5f J, |E - W| / sum|W_drive| = "
        "%.2e\n",
        e, work, gap);
    EXPECT_LE(gap, 1e-3);
  }
}

// Damping ratio of the 11.24 Hz free-hub mode from the log decrement of its
// projection over 1 s of free decay in Bullet.
double FirstModeDampingRatio(const FlexArmParams& p) {
  HandStepped arm(p);
  Eigen::VectorXd omega;
  const Eigen::MatrixXd modes = ElasticModes(arm.model, &omega);
  const Eigen::MatrixXd m0 = arm.model.Linearise(0.0).M;
  arm.Set(Shape(modes, 0, 0.01), Eigen::VectorXd::Zero(arm.model.dofs()));
  std::vector<double> eta;
  for (int s = 0; s < 2500; ++s) {
    eta.push_back(modes.col(0).dot(m0 * arm.q));
    arm.Step({0, 0}, kStep);
  }
  std::vector<double> peaks;
  for (size_t k = 1; k + 1 < eta.size(); ++k) {
    if (eta[k] > eta[k - 1] && eta[k] >= eta[k + 1] && eta[k] > 0) peaks.push_back(eta[k]);
  }
  EXPECT_GE(peaks.size(), 8u);
  const int m = static_cast<int>(peaks.size()) - 1;
  const double delta = std::log(peaks.front() / peaks.back()) / m;
  return delta / std::sqrt(4 * M_PI * M_PI + delta * delta);
}

TEST(FlexArmTest, FirstModeDampingRatioIsTwoPercent) {
  // structural damping alone: zeta = beta omega / 2 = 0.020 at 11.25 Hz
  FlexArmParams structural;
  structural.friction1 = structural.friction2 = 0;
  const double zeta = FirstModeDampingRatio(structural);
  // with the hub friction: the modal value v' D_lin v / (2 omega) of the reference
  const FlexArmParams defaults;
  const double zeta_all = FirstModeDampingRatio(defaults);
  const FlexArmModel model(defaults);
  Eigen::VectorXd omega;
  const Eigen::MatrixXd modes = ElasticModes(model, &omega);
  const double predicted = modes.col(0).dot(model.Linearise(0.0).D * modes.col(0)) / (2 * omega[0]);
  std::printf("mode 1 damping: structural zeta = %.4f; with hub friction %.4f (modal %.4f)\n", zeta,
              zeta_all, predicted);
  EXPECT_NEAR(zeta, 0.020, 0.003);
  EXPECT_NEAR(zeta_all, predicted, 0.1 * predicted);
}

TEST(FlexArmTest, BulletFollowsTheReferenceOverTheBangBangExcitation) {
  const int steps = 900;
  const FlexArmEnv env(Exact());
  const Eigen::MatrixXd ref = RunReference(env.model(), env.torque_constants(), steps, 5e-4);
  // the default step over the whole 9 s
  const Eigen::MatrixXd bullet = RunEnv({}, steps);
  const double dtheta = (bullet.leftCols(2) - ref.leftCols(2)).cwiseAbs().maxCoeff();
  for (int c = 2; c < 4; ++c) {
    const double rms_ref = std::sqrt(ref.col(c).squaredNorm() / steps);
    const double rms_diff = std::sqrt((bullet.col(c) - ref.col(c)).squaredNorm() / steps);
    std::printf("a%d RMS %.4f m/s^2, Bullet - reference RMS %.3f %%\n", c - 1, rms_ref,
                100 * rms_diff / rms_ref);
    EXPECT_LE(rms_diff, 0.02 * rms_ref);
  }
  std::printf(
      "max |dtheta| = %.5f deg over 9 s; theta1 in [%.2f, %.2f] deg, |theta2| <= %.2f deg\n",
      dtheta * 180 / M_PI, ref.col(0).minCoeff() * 180 / M_PI, ref.col(0).maxCoeff() * 180 / M_PI,
      ref.col(1).cwiseAbs().maxCoeff() * 180 / M_PI);
  EXPECT_LE(dtheta, 0.05 * M_PI / 180);
  // second order: the gap falls ~4x when the step halves (first 3 s: both hubs excited)
  const int head = 300;
  const Eigen::MatrixXd half = RunEnv({{"physics_dt", kStep / 2}}, head);
  const double gap =
      (bullet.topLeftCorner(head, 2) - ref.topLeftCorner(head, 2)).cwiseAbs().maxCoeff();
  const double gap_half = (half.leftCols(2) - ref.topLeftCorner(head, 2)).cwiseAbs().maxCoeff();
  std::printf("first 3 s: max |dtheta| %.5f deg (0.4 ms), %.5f deg (0.2 ms), ratio %.2f\n",
              gap * 180 / M_PI, gap_half * 180 / M_PI, gap / gap_half);
  EXPECT_GT(gap / gap_half, 3.0);
  EXPECT_LT(gap / gap_half, 5.5);
}

}  // namespace
}  // namespace demogym

namespace demogym {
namespace {

TEST(FlexArmTest, MirroredInputMirrorsTheTrajectory) {
  Eigen::MatrixXd plus, minus;
  RunEnv({}, 150, 1.0, &plus);
  RunEnv({}, 150, -1.0, &minus);
  const double asym = (plus + minus).cwiseAbs().maxCoeff();
  std::printf("u -> -u: max |s(u) + s(-u)| = %.1e over 1.5 s (|s| <= %.2f)\n", asym,
              plus.cwiseAbs().maxCoeff());
  EXPECT_LE(asym, 1e-12 * (1 + plus.cwiseAbs().maxCoeff()));
  EXPECT_GT(plus.cwiseAbs().maxCoeff(), 0.01);
}

TEST(FlexArmTest, JointTwoStopHoldsUnderSaturatedInput) {
  FlexArmEnv env(Exact());
  Eigen::VectorXd obs(env.obs_dim()), start = env.FixedInitialState();
  StepInfo info;
  env.Reset(0, &start, obs, &info);
  double reward, worst = 0;
  bool terminated = false, truncated = false;
  int penalised = 0;
  for (int k = 0; k < 300; ++k) {
    const double u = k < 150 ? 5.0 : -5.0;
    env.Step(Eigen::Vector2d(u, u), obs, &reward, &terminated, &truncated, &info);
    worst = std::max(worst, std::abs(env.state()[env.params().theta2_index()]));
    penalised += reward < 0;
  }
  std::printf("saturated +-5 V: max |theta2| = %.3f deg\n", worst * 180 / M_PI);
  EXPECT_GT(worst, M_PI / 2);
  EXPECT_LE(worst, 91 * M_PI / 180);
  EXPECT_TRUE(env.stop_hit());
  EXPECT_GT(penalised, 0);
}

TEST(FlexArmTest, ExciteEpisodeSucceedsWithoutTouchingTheStop) {
  FlexArmEnv env({});
  Eigen::VectorXd obs(env.obs_dim()), start = env.FixedInitialState();
  StepInfo info;
  double reward;
  bool terminated = false, truncated = false;
  const auto t0 = std::chrono::steady_clock::now();
  env.Reset(0, &start, obs, &info);
  while (!terminated && !truncated) {
    env.Step(Excitation(info.elapsed_steps * 0.01), obs, &reward, &terminated, &truncated, &info);
    EXPECT_EQ(reward, 0.0);
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("900-step excite episode: %.3f s wall (target < 0.5 s; machine under load)\n", wall);
  EXPECT_EQ(info.elapsed_steps, 900);
  EXPECT_TRUE(info.success);
  EXPECT_FALSE(env.stop_hit());
}

TEST(FlexArmTest, SensorsFollowTheirOptions) {
  // the encoder quantises the hub angles; accel_units volt is 100 mV/g
  Options grid = {{"accel_noise_std", 0.0}};
  Options volt = grid;
  volt["accel_units"] = std::string("volt");
  Options deflection = Exact({{"observe_deflection", true}});
  FlexArmEnv a(grid), v(volt), d(deflection);
  ASSERT_EQ(d.obs_dim(), 8);
  EXPECT_EQ(v.spec().observation_space.units[4], "V");
  Eigen::VectorXd start = a.FixedInitialState();
  start[0] = 0.1234;
  start[3] = 0.02;  // phi_3 bent
  Eigen::VectorXd oa(6), ov(6), od(8);
  StepInfo info;
  a.Reset(0, &start, oa, &info);
  v.Reset(0, &start, ov, &info);
  d.Reset(0, &start, od, &info);
  const double count = 2 * M_PI / 2000;
  EXPECT_NEAR(oa[0] / count, std::round(oa[0] / count), 1e-9);
  EXPECT_NEAR(oa[0], 0.1234, count / 2);
  EXPECT_NE(oa[0], 0.1234);
  EXPECT_EQ(od[0], 0.1234);
  EXPECT_NE(oa[4], 0.0);  // a bent link accelerates at rest
  EXPECT_NEAR(ov[4], oa[4] * 0.1 / 9.80665, 1e-12);
  EXPECT_NEAR(ov[5], oa[5] * 0.1 / 9.80665, 1e-12);
  const Eigen::Vector2d w =
      FlexArmTipDeflections(d.params(), d.model().chain(), start.head(d.model().dofs()));
  EXPECT_EQ(od.tail(2), w);
  EXPECT_GT(w[0], 0);
  // the accelerometers are noisy by default (0.02 m/s^2), per seed
  FlexArmEnv n1({}), n2({});
  Eigen::VectorXd o1(6), o2(6);
  n1.Reset(5, &start, o1, &info);
  n2.Reset(6, &start, o2, &info);
  EXPECT_NE(o1[4], o2[4]);
  EXPECT_NEAR(o1[4], oa[4], 0.1);
}

TEST(FlexArmTest, ObserveEstimateTracksTheTrueStateFromTheNoisySensors) {
  // the filter of observe_estimate (envs/flexarm_observer.h) over 3 s of the
  // bang-bang excitation from rest, with the env's encoder and accelerometer
  // noise: its estimate of [q; qd] follows the true state
  FlexArmEnv env({{"task", std::string("reach")}, {"observe_estimate", true}});
  const int n = env.model().dofs(), i1 = env.params().theta1_index(),
            i2 = env.params().theta2_index();
  ASSERT_EQ(env.obs_dim(), 6 + 2 * n + 2);
  const std::vector<std::string>& names = env.spec().observation_space.names;
  EXPECT_EQ(names[6], "theta1_error_est");
  EXPECT_EQ(names[6 + i2], "theta2_error_est");
  EXPECT_EQ(names[7], "phi1_est");
  EXPECT_EQ(names[6 + n], "theta1_dot_est");
  EXPECT_EQ(names[6 + 2 * n - 1], "psi6_dot_est");
  EXPECT_EQ(names.back(), "theta2_target");
  Eigen::VectorXd obs(env.obs_dim());
  StepInfo info;
  env.Reset(3, nullptr, obs, &info);
  // the start: at rest, straight, at the encoder angles; hub angles less the targets
  const Eigen::Vector2d targets = obs.tail<2>();
  EXPECT_NE(targets[0], 0.0);
  EXPECT_EQ(obs[6 + i1], obs[0] - targets[0]);
  EXPECT_EQ(obs[6 + i2], obs[2] - targets[1]);
  EXPECT_EQ(obs.segment(6 + n, n).norm(), 0.0);
  double reward = 0;
  bool terminated = false, truncated = false;
  double hub_error = 0, rate_error = 0, deflection_error = 0, deflection = 0;
  for (int k = 0; k < 300; ++k) {
    env.Step(Excitation(k * 0.01), obs, &reward, &terminated, &truncated, &info);
    Eigen::VectorXd x_hat = obs.segment(6, 2 * n);
    const Eigen::VectorXd x = info.state.head(2 * n);
    x_hat[i1] += targets[0];
    x_hat[i2] += targets[1];
    hub_error = std::max({hub_error, std::abs(x_hat[i1] - x[i1]), std::abs(x_hat[i2] - x[i2])});
    rate_error = std::max(
        {rate_error, std::abs(x_hat[n + i1] - x[n + i1]), std::abs(x_hat[n + i2] - x[n + i2])});
    const Eigen::Vector2d w_hat = FlexArmTipDeflections(env.params(), env.model().chain(),
                                                        x_hat.head(n)),
                          w = FlexArmTipDeflections(env.params(), env.model().chain(), x.head(n));
    deflection_error = std::max(deflection_error, (w_hat - w).cwiseAbs().maxCoeff());
    deflection = std::max(deflection, w.cwiseAbs().maxCoeff());
  }
  std::printf(
      "observe_estimate over 3 s of excitation: max |hub error| %.3g deg, |hub rate "
      "error| %.3g deg/s, |tip deflection error| %.3g mm (deflection up to %.3g mm)\n",
      hub_error * 180 / M_PI, rate_error * 180 / M_PI, deflection_error * 1e3, deflection * 1e3);
  EXPECT_LT(hub_error, 0.3 * M_PI / 180);
  EXPECT_LT(rate_error, 3.0 * M_PI / 180);
  EXPECT_LT(deflection_error, 0.2 * deflection);
}

TEST(FlexArmTest, MakeRefusesAStepTheStiffestModeCannotTake) {
  ExpectInvalidOptions("FlexArm-v0", {{"segments", 8.0}}, "omega_max");
  ExpectInvalidOptions("FlexArm-v0", {{"segments", 8.0}}, "largest allowed step");
  ExpectInvalidOptions("FlexArm-v0", {{"segments", 6.5}}, "whole number");
  ExpectInvalidOptions("FlexArm-v0", {{"segments", 17.0}}, "segments");
  std::unique_ptr<Env> fine =
      BuiltinEnvs().Make("FlexArm-v0", {{"segments", 8.0}, {"physics_dt", 2e-4}});
  EXPECT_EQ(fine->spec().state_dim, 4 * 8 + 4);
  // Bullet's own step needs omega_max h <= 0.5: 0.2 ms at N = 6, not the default 0.4 ms
  ExpectInvalidOptions("FlexArm-v0", {{"integrator", std::string("semi_implicit_euler")}},
                       "omega_max * physics_dt <= 0.5 with integrator semi_implicit_euler");
  std::unique_ptr<Env> euler = BuiltinEnvs().Make(
      "FlexArm-v0", {{"integrator", std::string("semi_implicit_euler")}, {"physics_dt", 2e-4}});
  EXPECT_EQ(euler->spec().state_dim, 28);
  std::unique_ptr<Env> coarse =
      BuiltinEnvs().Make("FlexArm-v0", {{"segments", 4.0}, {"physics_dt", 5e-4}});
  EXPECT_EQ(coarse->spec().state_dim, 20);
}

}  // namespace
}  // namespace demogym
