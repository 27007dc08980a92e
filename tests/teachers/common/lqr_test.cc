#include "teachers/common/lqr.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "envs/cartpole_reference.h"
#include "teachers/energy_lqr.h"
#include "tests/envs/env_testing.h"

namespace demogym {
namespace {

TEST(RiccatiTest, DoubleIntegratorTextbookSolution) {
  // xddot = u, Q = I, R = 1: P = [sqrt3, 1; 1, sqrt3], K = [1, sqrt3]
  Eigen::MatrixXd A(2, 2), B(2, 1);
  A << 0, 1, 0, 0;
  B << 0, 1;
  const Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(2, 2), R = Eigen::MatrixXd::Ones(1, 1);
  const Eigen::MatrixXd P = SolveContinuousAre(A, B, Q, R);
  Eigen::MatrixXd expected(2, 2);
  expected << std::sqrt(3.0), 1, 1, std::sqrt(3.0);
  EXPECT_LE((P - expected).norm(), 1e-12);
  EXPECT_LE(CareResidual(A, B, Q, R, P), 1e-9 * Q.norm());
  const Eigen::MatrixXd K = LqrGain(A, B, Q, R);
  EXPECT_NEAR(K(0, 0), 1.0, 1e-12);
  EXPECT_NEAR(K(0, 1), std::sqrt(3.0), 1e-12);
  EXPECT_TRUE(IsHurwitz(A - B * K));
}

TEST(RiccatiTest, CartPoleResidualGainAndClosedLoop) {
  CartPoleParams p;
  // analytic linearisation of eq. (4.1) at the upright, s = [theta, thetadot, x, xdot]
  const double M = p.cart_mass, m = p.pole_mass, l = p.com(), J = p.inertia() + m * l * l;
  const double d0 = J * (M + m) - m * m * l * l;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(4, 4), B = Eigen::MatrixXd::Zero(4, 1);
  A(0, 1) = 1;
  A(1, 0) = (M + m) * m * p.gravity * l / d0;
  A(2, 3) = 1;
  A(3, 0) = -m * m * l * l * p.gravity / d0;
  B(1, 0) = -m * l / d0;
  B(3, 0) = J / d0;
  EXPECT_FALSE(IsHurwitz(A));  // the upright is unstable

  // our finite-difference linearisation of the reference model agrees
  const Dynamics f = [&p](const Eigen::VectorXd& s, const Eigen::VectorXd& u) {
    const Eigen::Vector4d d = CartPoleDerivative(p, Eigen::Vector4d(s[2], s[3], s[0], s[1]), u[0]);
    return Eigen::VectorXd(Eigen::Vector4d(d[2], d[3], d[0], d[1]));
  };
  Eigen::MatrixXd A_fd, B_fd;
  Linearize(f, Eigen::VectorXd::Zero(4), Eigen::VectorXd::Zero(1), &A_fd, &B_fd);
  EXPECT_LE((A_fd - A).norm(), 1e-7);
  EXPECT_LE((B_fd - B).norm(), 1e-7);

  const Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(4, 4);
  const Eigen::MatrixXd R = Eigen::MatrixXd::Constant(1, 1, 0.1);
  const Eigen::MatrixXd P = SolveContinuousAre(A, B, Q, R);
  EXPECT_LE(CareResidual(A, B, Q, R, P), 1e-9 * Q.norm());
  EXPECT_LE((P - P.transpose()).norm(), 1e-12);
  const Eigen::MatrixXd K = LqrGain(A, B, Q, R);
  EXPECT_TRUE(IsHurwitz(A - B * K));
  // docs/design.md §5: K ~ [-47.8, -12.7, -3.16, -5.82]
  const Eigen::RowVector4d gain = CartPoleLqrGain(p, Eigen::Vector4d::Ones(), 0.1);
  EXPECT_NEAR(gain[0], -47.8, 0.05);
  EXPECT_NEAR(gain[1], -12.7, 0.05);
  EXPECT_NEAR(gain[2], -3.16, 0.005);
  EXPECT_NEAR(gain[3], -5.82, 0.005);
  EXPECT_LE((gain - K.row(0)).norm(), 1e-6);
}

TEST(DiscreteRiccatiTest, ZeroOrderHoldOfTheDoubleIntegratorIsExact) {
  Eigen::MatrixXd A(2, 2), B(2, 1), Ad, Bd;
  A << 0, 1, 0, 0;
  B << 0, 1;
  const double dt = 0.1;
  ZeroOrderHold(A, B, dt, &Ad, &Bd);
  Eigen::MatrixXd ad(2, 2), bd(2, 1);
  ad << 1, dt, 0, 1;
  bd << dt * dt / 2, dt;
  EXPECT_LE((Ad - ad).norm(), 1e-14);
  EXPECT_LE((Bd - bd).norm(), 1e-14);
}

TEST(DiscreteRiccatiTest, MatchesTheRiccatiRecursionAndStabilises) {
  // an unstable, lightly damped 4-state plant with 2 inputs: the fixed point
  // of X <- A'XA - A'XB (R + B'XB)^-1 B'XA + Q, iterated from Q
  Eigen::MatrixXd A(4, 4), B(4, 2);
  A << 1.02, 0.1, 0, 0, -0.3, 0.98, 0.05, 0, 0, 0, 0.9, 0.4, 0.1, 0, -0.4, 0.9;
  B << 0, 0, 0.1, 0, 0, 0.05, 0.02, 0.1;
  Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(4, 4);
  Q(0, 0) = 10;
  const Eigen::MatrixXd R = 0.5 * Eigen::MatrixXd::Identity(2, 2);
  const Eigen::MatrixXd X = SolveDiscreteAre(A, B, Q, R);
  EXPECT_LE(DareResidual(A, B, Q, R, X), 1e-9 * X.norm());
  Eigen::MatrixXd Y = Q;
  for (int k = 0; k < 2000; ++k) {
    const Eigen::MatrixXd BtYA = B.transpose() * Y * A;
    const Eigen::MatrixXd next = A.transpose() * Y * A -
                                 BtYA.transpose() * (R + B.transpose() * Y * B).ldlt().solve(BtYA) +
                                 Q;
    Y = 0.5 * (next + next.transpose());  // unsymmetrised, the recursion drifts and blows up
  }
  EXPECT_LE((X - Y).norm(), 1e-8 * X.norm());
  const Eigen::MatrixXd K = DiscreteLqrGain(A, B, Q, R);
  const Eigen::VectorXcd poles = (A - B * K).eigenvalues();
  EXPECT_LT(poles.cwiseAbs().maxCoeff(), 1.0);
  EXPECT_GT(A.eigenvalues().cwiseAbs().maxCoeff(), 1.0);  // the plant itself is unstable
}

TEST(DiscreteRiccatiTest, UnstabilisablePairIsRejected) {
  // an unstable mode the input cannot reach
  Eigen::MatrixXd A(2, 2), B(2, 1);
  A << 1.5, 0, 0, 0.5;
  B << 0, 1;
  const Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(2, 2), R = Eigen::MatrixXd::Ones(1, 1);
  ExpectError([&] { SolveDiscreteAre(A, B, Q, R); }, ErrorCode::kInternal,
              "no stabilising solution");
}

TEST(RiccatiTest, UnstabilisablePairIsRejected) {
  // an unstable mode the input cannot reach
  Eigen::MatrixXd A(2, 2), B(2, 1);
  A << 1, 0, 0, -1;
  B << 0, 1;
  EXPECT_ANY_THROW(
      SolveContinuousAre(A, B, Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Ones(1, 1)));
}

}  // namespace
}  // namespace demogym
