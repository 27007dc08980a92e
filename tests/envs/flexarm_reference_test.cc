// The FlexArm-v0 reference model (envs/flexarm_reference.h) on its own: the
// composite-rigid-body mass matrix against RNEA, the lumped clamped links
// against the Euler-Bernoulli frequency equation (docs/design.md §4.4), the
// full-arm mode table, RK4's energy conservation and step convergence, and
// the rigid limit against the textbook two-link equations. The Bullet env
// against this model is in flexarm_test.cc.
#include "envs/flexarm_reference.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <functional>
#include <vector>

#include "envs/flexarm_kinematics.h"

namespace demogym {
namespace {

Eigen::VectorXd RandomVector(int n, double scale, unsigned seed) {
  std::srand(seed);
  return scale * Eigen::VectorXd::Random(n);
}

TEST(FlexArmReferenceTest, MassMatrixIsTheInverseDynamicsJacobian) {
  const FlexArmModel model{FlexArmParams()};
  const int n = model.dofs();
  const Eigen::VectorXd q = RandomVector(n, 0.4, 1), qd = RandomVector(n, 2.0, 2);
  const Eigen::MatrixXd m = model.MassMatrix(q);
  EXPECT_LT((m - m.transpose()).norm(), 1e-15 * m.norm());
  const Eigen::VectorXd bias = model.InverseDynamics(q, qd, Eigen::VectorXd::Zero(n));
  for (int j = 0; j < n; ++j) {
    const Eigen::VectorXd col = model.InverseDynamics(q, qd, Eigen::VectorXd::Unit(n, j)) - bias;
    EXPECT_LT((col - m.col(j)).norm(), 1e-12 * m.norm()) << j;
  }
  // the kinetic energy 1/2 qd' M qd matches the bodies' own
  Eigen::Matrix2Xd joints;
  Eigen::VectorXd angles;
  ChainPoses(model.chain(), q, &joints, &angles);
  double t = 0;
  const double eps = 1e-7;
  const Eigen::VectorXd q1 = q + eps * qd;
  Eigen::Matrix2Xd joints1;
  Eigen::VectorXd angles1;
  ChainPoses(model.chain(), q1, &joints1, &angles1);
  for (int i = 0; i < n; ++i) {
    const PlanarBody& b = model.chain()[i];
    auto com = [&](const Eigen::Matrix2Xd& p, const Eigen::VectorXd& a) {
      return Eigen::Vector2d(p.col(i) + b.com * Eigen::Vector2d(std::cos(a[i]), std::sin(a[i])));
    };
    const Eigen::Vector2d v = (com(joints1, angles1) - com(joints, angles)) / eps;
    const double w = (angles1[i] - angles[i]) / eps;
    t += 0.5 * (b.mass * v.squaredNorm() + b.inertia * w * w);
  }
  EXPECT_NEAR(0.5 * qd.dot(m * qd), t, 1e-5 * t);
}

// Euler-Bernoulli clamped beam with a tip body (mass ratio mu = m / (rhoA L),
// inertia ratio j = J / (rhoA L^3)): roots lambda of
// 1 + c C + lambda mu (c S - s C) - lambda^3 j (C s + S c) + lambda^4 mu j (1 - c C) = 0,
// c, s = cos, sin(lambda), C, S = cosh, sinh(lambda); f = lambda^2 sqrt(EI / (rhoA L^4)) / 2 pi.
std::vector<double> EulerBernoulliHz(double ei, double rho_a, double length, double tip_mass,
                                     double tip_inertia, int modes) {
  const double mu = tip_mass / (rho_a * length);
  const double j = tip_inertia / (rho_a * length * length * length);
  auto f = [&](double x) {
    const double c = std::cos(x), s = std::sin(x), ch = std::cosh(x), sh = std::sinh(x);
    // divided by cosh to keep the values finite
    return (1 + c * ch + x * mu * (c * sh - s * ch) - x * x * x * j * (ch * s + sh * c) +
            x * x * x * x * mu * j * (1 - c * ch)) /
           ch;
  };
  std::vector<double> hz;
  const double step = 1e-3;
  for (double x = step; static_cast<int>(hz.size()) < modes && x < 50; x += step) {
    if (f(x) * f(x + step) > 0) continue;
    double lo = x, hi = x + step;
    for (int k = 0; k < 100; ++k) {
      const double mid = 0.5 * (lo + hi);
      (f(lo) * f(mid) <= 0 ? hi : lo) = mid;
    }
    const double lambda = 0.5 * (lo + hi);
    hz.push_back(lambda * lambda * std::sqrt(ei / (rho_a * std::pow(length, 4))) / (2 * M_PI));
  }
  return hz;
}

// Frequencies of one lumped link clamped at its hub: the other coordinates held.
Eigen::VectorXd ClampedLinkHz(const FlexArmParams& p, int link) {
  const FlexArmModel model(p);
  const FlexArmLinearModel lin = model.Linearise(0.0);
  std::vector<int> dofs;
  const int first = link == 0 ? 1 : p.segments + 2;
  for (int j = 0; j < p.segments; ++j) dofs.push_back(first + j);
  return FlexArmModel::RestrictedFrequencies(lin.M, lin.K, dofs);
}

TEST(FlexArmReferenceTest, LumpedClampedLinksConvergeToEulerBernoulli) {
  const FlexArmParams d;
  // link 2 clamped with its accelerometer; link 1 alone with the motor-2
  // assembly and accelerometer 1 as its tip body (link 2 removed)
  const std::vector<double> eb2 =
      EulerBernoulliHz(d.bending_stiffness2, d.mass_per_length2, d.length2, d.tip2_mass, 0, 2);
  const std::vector<double> eb1 =
      EulerBernoulliHz(d.bending_stiffness1, d.mass_per_length1, d.length1,
                       d.motor2_mass + d.tip1_mass, d.motor2_inertia, 2);
  ASSERT_EQ(eb1.size(), 2u);
  ASSERT_EQ(eb2.size(), 2u);
  std::printf(
      "Euler-Bernoulli: link 2 clamped %.4f / %.3f Hz, link 1 with tip body %.4f / %.3f Hz\n",
      eb2[0], eb2[1], eb1[0], eb1[1]);
  EXPECT_NEAR(eb2[0], 2.469, 0.002);
  EXPECT_NEAR(eb2[1], 17.03, 0.02);
  EXPECT_NEAR(eb1[0], 1.599, 0.002);
  EXPECT_NEAR(eb1[1], 25.44, 0.02);
  for (int link = 0; link < 2; ++link) {
    const std::vector<double>& eb = link == 0 ? eb1 : eb2;
    double previous[2] = {0, 0};
    for (int n : {6, 12}) {
      FlexArmParams p;
      p.segments = n;
      if (link == 0) {  // link 1 alone: nothing of link 2 beyond its tip
        p.mass_per_length2 = 0;
        p.hub2_inertia = 0;
        p.tip2_mass = 0;
      }
      const Eigen::VectorXd hz = ClampedLinkHz(p, link);
      for (int m = 0; m < 2; ++m) {
        const double error = hz[m] / eb[m] - 1;
        std::printf("link %d N=%2d mode %d: lumped %.4f Hz, error %+.3f %%\n", link + 1, n, m + 1,
                    hz[m], 100 * error);
        EXPECT_GT(error, 0);  // the lumped chain is stiffer
        if (n == 6) {
          EXPECT_LT(error, m == 0 ? 0.01 : 0.03);
        }
        if (n == 12) {
          const double ratio = previous[m] / error;
          std::printf("  error ratio N=6 -> 12: %.2f\n", ratio);
          EXPECT_GE(ratio, 3.0);
          EXPECT_LE(ratio, 5.0);
        }
        previous[m] = error;
      }
    }
  }
}

TEST(FlexArmReferenceTest, FullArmModesMatchTheDesignTable) {
  // docs/design.md §4.4: theta2 = 0, N = 6 (N = 32)
  const double locked[3] = {1.223, 2.968, 16.27}, free_hubs[3] = {11.24, 16.71, 32.82};
  const double locked32[3] = {1.220, 2.952, 16.04}, free32[3] = {11.25, 16.74, 32.93};
  for (int n : {6, 32}) {
    FlexArmParams p;
    p.segments = n;
    const FlexArmModel model(p);
    const Eigen::VectorXd l = model.ModalFrequencies(0.0, true);
    const Eigen::VectorXd f = model.ModalFrequencies(0.0, false);
    ASSERT_EQ(l.size(), 2 * n);
    ASSERT_EQ(f.size(), 2 * n);
    std::printf("N=%2d locked %.4f %.4f %.3f Hz; free %.3f %.3f %.3f Hz; omega_max %.0f rad/s\n", n,
                l[0], l[1], l[2], f[0], f[1], f[2], model.MaxAngularFrequency());
    for (int m = 0; m < 3; ++m) {
      EXPECT_NEAR(l[m], n == 6 ? locked[m] : locked32[m], 0.003 * l[m]) << m;
      EXPECT_NEAR(f[m], n == 6 ? free_hubs[m] : free32[m], 0.003 * f[m]) << m;
    }
    if (n == 6) {
      EXPECT_NEAR(model.MaxAngularFrequency(), 2465, 25);
    }
  }
}

// The rigid two-link arm (k -> infinity: zero flex, zero flex rates) from the
// textbook: with link 1's inertia about hub 1 I_a = J_h1 + rhoA_1 L1^3 / 3 +
// (m_h2 + m_a) L1^2 + J_h2, link 2's mass m_b = rhoA_2 L2 + m_a, its COM
// distance c_b = (rhoA_2 L2^2 / 2 + m_a L2) / m_b and inertia about hub 2
// I_b = J_r2 + rhoA_2 L2^3 / 3 + m_a L2^2:
//   M11 = I_a + I_b + m_b L1^2 + 2 m_b L1 c_b cos th2, M12 = I_b + m_b L1 c_b cos th2, M22 = I_b,
//   h1 = -m_b L1 c_b sin th2 (2 th1' th2' + th2'^2), h2 = m_b L1 c_b sin th2 th1'^2,
// and the tip accelerations normal to the links
//   a1 = L1 th1'', a2 = L1 th1'' cos th2 + L1 th1'^2 sin th2 + L2 (th1'' + th2'').
TEST(FlexArmReferenceTest, RigidLimitIsTheTextbookTwoLinkArm) {
  const FlexArmParams p;
  const FlexArmModel model(p);
  const int n = model.dofs(), i2 = p.theta2_index();
  const double l1 = p.length1, l2 = p.length2;
  const double ia = p.hub1_inertia + p.mass_per_length1 * std::pow(l1, 3) / 3 +
                    (p.motor2_mass + p.tip1_mass) * l1 * l1 + p.motor2_inertia;
  const double mb = p.mass_per_length2 * l2 + p.tip2_mass;
  const double cb = (p.mass_per_length2 * l2 * l2 / 2 + p.tip2_mass * l2) / mb;
  const double ib =
      p.hub2_inertia + p.mass_per_length2 * std::pow(l2, 3) / 3 + p.tip2_mass * l2 * l2;
  std::printf("rigid inertia at theta2 = 0: J1 = %.5f, J2 = %.5f kg m^2\n",
              ia + ib + mb * l1 * l1 + 2 * mb * l1 * cb, ib);
  double worst_m = 0, worst_h = 0, worst_a = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector4d r = RandomVector(4, 1.0, 10 + trial);  // th1, th2, th1', th2'
    Eigen::VectorXd q = Eigen::VectorXd::Zero(n), qd = Eigen::VectorXd::Zero(n);
    q[0] = 3 * r[0];
    q[i2] = 1.5 * r[1];
    qd[0] = 2 * r[2];
    qd[i2] = 3 * r[3];
    const double c2 = std::cos(q[i2]), s2 = std::sin(q[i2]);
    Eigen::Matrix2d m_book;
    m_book << ia + ib + mb * l1 * l1 + 2 * mb * l1 * cb * c2, ib + mb * l1 * cb * c2,
        ib + mb * l1 * cb * c2, ib;
    const Eigen::Vector2d h_book(-mb * l1 * cb * s2 * (2 * qd[0] * qd[i2] + qd[i2] * qd[i2]),
                                 mb * l1 * cb * s2 * qd[0] * qd[0]);
    const Eigen::MatrixXd m = model.MassMatrix(q);
    const Eigen::VectorXd bias = model.InverseDynamics(q, qd, Eigen::VectorXd::Zero(n));
    Eigen::Matrix2d m_hubs;
    m_hubs << m(0, 0), m(0, i2), m(i2, 0), m(i2, i2);
    worst_m = std::max(worst_m, (m_hubs - m_book).cwiseAbs().maxCoeff() / m_book.norm());
    worst_h =
        std::max(worst_h, (Eigen::Vector2d(bias[0], bias[i2]) - h_book).cwiseAbs().maxCoeff() /
                              (1e-3 + h_book.norm()));
    // accelerometers under hub accelerations only
    Eigen::VectorXd qdd = Eigen::VectorXd::Zero(n);
    qdd[0] = 5 * r[1];
    qdd[i2] = -7 * r[2];
    const Eigen::Vector2d a = FlexArmTipAccelerations(p, model.chain(), q, qd, qdd);
    const Eigen::Vector2d a_book(
        l1 * qdd[0], l1 * qdd[0] * c2 + l1 * qd[0] * qd[0] * s2 + l2 * (qdd[0] + qdd[i2]));
    worst_a = std::max(worst_a, (a - a_book).cwiseAbs().maxCoeff() / (1 + a_book.norm()));
  }
  std::printf("rigid limit vs textbook: M %.1e, h %.1e, a %.1e (relative)\n", worst_m, worst_h,
              worst_a);
  EXPECT_LE(worst_m, 1e-9);
  EXPECT_LE(worst_h, 1e-9);
  EXPECT_LE(worst_a, 1e-9);
}

// x0: modes 1 and 2 of the free-hub arm bent by `amp` and the hubs turning
// against each other at `rate` [rad/s].
Eigen::VectorXd BentAndTurning(const FlexArmModel& model, double amp, double rate) {
  const FlexArmLinearModel lin = model.Linearise(0.0);
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> eig(lin.K, lin.M);
  const int n = model.dofs();
  Eigen::VectorXd x = Eigen::VectorXd::Zero(2 * n);
  for (int k = 2; k < 4; ++k) {
    const Eigen::VectorXd v = eig.eigenvectors().col(k);
    x.head(n) += amp * v / v.cwiseAbs().maxCoeff();
  }
  x[n] = rate;
  x[n + model.params().theta2_index()] = -rate;
  return x;
}

TEST(FlexArmReferenceTest, Rk4ConservesEnergyAndConvergesAtFourthOrder) {
  FlexArmParams p;
  p.damping_beta = 0;
  p.friction1 = p.friction2 = 0;
  const FlexArmModel model(p);
  // undamped, unforced, 20 s at h = 0.4 ms
  Eigen::VectorXd x = BentAndTurning(model, 0.02, 0.5);
  const double e0 = model.Energy(x);
  double worst = 0;
  for (int s = 1; s <= 50000; ++s) {
    x = model.Rk4Step(x, {0, 0}, 4e-4);
    if (s % 100 == 0) worst = std::max(worst, std::abs(model.Energy(x) / e0 - 1));
  }
  std::printf("RK4 undamped 20 s (h = 0.4 ms): max |E/E0 - 1| = %.2e\n", worst);
  EXPECT_LE(worst, 1e-6);
  // step convergence over 0.2 s under torque, against h = 25 us
  const FlexArmModel damped{FlexArmParams()};
  const Eigen::Vector2d tau(0.1, -0.013);
  auto run = [&](double h) {
    Eigen::VectorXd s = BentAndTurning(damped, 0.02, 0.5);
    for (int k = 0; k < static_cast<int>(std::lround(0.2 / h)); ++k) s = damped.Rk4Step(s, tau, h);
    return s;
  };
  const Eigen::VectorXd truth = run(2.5e-5);
  const double e1 = (run(4e-4) - truth).cwiseAbs().maxCoeff();
  const double e2 = (run(2e-4) - truth).cwiseAbs().maxCoeff();
  std::printf("RK4 error after 0.2 s: %.2e (0.4 ms), %.2e (0.2 ms), ratio %.1f\n", e1, e2, e1 / e2);
  EXPECT_GE(e1 / e2, 12.0);
  EXPECT_LE(e1 / e2, 20.0);
}

TEST(FlexArmReferenceTest, LinearModelIsTheNonlinearOneNearEquilibrium) {
  const FlexArmModel model{FlexArmParams()};
  const int n = model.dofs();
  const double theta2 = 0.4;
  const FlexArmLinearModel lin = model.Linearise(theta2);
  Eigen::VectorXd q = RandomVector(n, 1e-6, 3), qd = RandomVector(n, 1e-6, 4);
  q[model.params().theta2_index()] += theta2;
  Eigen::VectorXd dq = q;
  dq[model.params().theta2_index()] -= theta2;
  const Eigen::Vector2d tau(1e-6, -2e-6);
  const Eigen::VectorXd qdd = model.Acceleration(q, qd, tau);
  const Eigen::VectorXd qdd_lin = lin.M.ldlt().solve(lin.B * tau - lin.K * dq - lin.D * qd);
  EXPECT_LT((qdd - qdd_lin).norm(), 1e-4 * qdd_lin.norm());
}

}  // namespace
}  // namespace demogym
