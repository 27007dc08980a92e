#include "teachers/common/lqr.h"

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "core/status.h"

namespace demogym {
namespace {

// Solves A^T X + X A = -C for X by the Kronecker form (small n only).
Eigen::MatrixXd SolveLyapunov(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C) {
  const int n = static_cast<int>(A.rows());
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  Eigen::MatrixXd L = Eigen::MatrixXd::Zero(n * n, n * n);
  // vec(A^T X) = (I kron A^T) vec X, vec(X A) = (A^T kron I) vec X
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      L.block(i * n, j * n, n, n) += I(i, j) * A.transpose();
      L.block(i * n, j * n, n, n) += A(j, i) * I;
    }
  }
  const Eigen::VectorXd rhs = -Eigen::Map<const Eigen::VectorXd>(C.data(), n * n);
  const Eigen::VectorXd x = L.fullPivLu().solve(rhs);
  Eigen::MatrixXd X = Eigen::Map<const Eigen::MatrixXd>(x.data(), n, n);
  return 0.5 * (X + X.transpose());
}

}  // namespace

double CareResidual(const Eigen::Ref<const Eigen::MatrixXd>& A,
                    const Eigen::Ref<const Eigen::MatrixXd>& B,
                    const Eigen::Ref<const Eigen::MatrixXd>& Q,
                    const Eigen::Ref<const Eigen::MatrixXd>& R,
                    const Eigen::Ref<const Eigen::MatrixXd>& P) {
  const Eigen::MatrixXd G = B * R.llt().solve(B.transpose());
  const Eigen::MatrixXd res = A.transpose() * P + P * A - P * G * P + Q;
  return res.norm();
}

Eigen::MatrixXd SolveContinuousAre(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                   const Eigen::Ref<const Eigen::MatrixXd>& B,
                                   const Eigen::Ref<const Eigen::MatrixXd>& Q,
                                   const Eigen::Ref<const Eigen::MatrixXd>& R) {
  const int n = static_cast<int>(A.rows());
  if (A.cols() != n || B.rows() != n || Q.rows() != n || Q.cols() != n || R.rows() != B.cols() ||
      R.cols() != B.cols()) {
    throw InvalidArgument("SolveContinuousAre: inconsistent matrix sizes");
  }
  const Eigen::MatrixXd G = B * R.llt().solve(B.transpose());

  // hamiltonian and its matrix sign function
  Eigen::MatrixXd Z(2 * n, 2 * n);
  Z << A, -G, -Q, -A.transpose();
  const double tol = 1e-13;
  for (int iter = 0; iter < 100; ++iter) {
    Eigen::PartialPivLU<Eigen::MatrixXd> lu(Z);
    const double det = std::abs(lu.determinant());
    if (!(det > 0) || !std::isfinite(det)) {
      throw Internal(
          "SolveContinuousAre: the Hamiltonian is singular (eigenvalues on the "
          "imaginary axis; is (A, B) stabilisable and (A, Q) detectable?)");
    }
    const double c = std::pow(det, -1.0 / (2 * n));
    const Eigen::MatrixXd next = 0.5 * (c * Z + lu.inverse() / c);
    const double change = (next - Z).norm() / next.norm();
    Z = next;
    if (change < tol) break;
  }

  // stable invariant subspace: [W12; W22 + I] P = -[W11 + I; W21]
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  Eigen::MatrixXd lhs(2 * n, n), rhs(2 * n, n);
  lhs << Z.topRightCorner(n, n), Z.bottomRightCorner(n, n) + I;
  rhs << -(Z.topLeftCorner(n, n) + I), -Z.bottomLeftCorner(n, n);
  Eigen::MatrixXd P = lhs.colPivHouseholderQr().solve(rhs);
  P = 0.5 * (P + P.transpose());

  // newton-kleinman polishing while the residual falls
  double residual = CareResidual(A, B, Q, R, P);
  for (int iter = 0; iter < 10 && residual > 0; ++iter) {
    const Eigen::MatrixXd K = R.llt().solve(B.transpose() * P);
    const Eigen::MatrixXd Ak = A - B * K;
    if (!IsHurwitz(Ak)) break;
    const Eigen::MatrixXd candidate = SolveLyapunov(Ak, Q + K.transpose() * R * K);
    const double r = CareResidual(A, B, Q, R, candidate);
    if (!(r < residual)) break;
    P = candidate;
    residual = r;
  }
  if (!P.allFinite() || !IsHurwitz(A - G * P)) {
    throw Internal(
        "SolveContinuousAre: no stabilising solution found (is (A, B) "
        "stabilisable?)");
  }
  return P;
}

Eigen::MatrixXd LqrGain(const Eigen::Ref<const Eigen::MatrixXd>& A,
                        const Eigen::Ref<const Eigen::MatrixXd>& B,
                        const Eigen::Ref<const Eigen::MatrixXd>& Q,
                        const Eigen::Ref<const Eigen::MatrixXd>& R) {
  const Eigen::MatrixXd P = SolveContinuousAre(A, B, Q, R);
  return R.llt().solve(B.transpose() * P);
}

bool IsHurwitz(const Eigen::Ref<const Eigen::MatrixXd>& M) {
  Eigen::EigenSolver<Eigen::MatrixXd> solver(M, false);
  return (solver.eigenvalues().real().array() < 0).all();
}

void Linearize(const Dynamics& f, const Eigen::VectorXd& x0, const Eigen::VectorXd& u0,
               Eigen::MatrixXd* A, Eigen::MatrixXd* B, double h) {
  const int n = static_cast<int>(x0.size()), m = static_cast<int>(u0.size());
  A->resize(n, n);
  B->resize(n, m);
  for (int j = 0; j < n; ++j) {
    Eigen::VectorXd plus = x0, minus = x0;
    plus[j] += h;
    minus[j] -= h;
    A->col(j) = (f(plus, u0) - f(minus, u0)) / (2 * h);
  }
  for (int j = 0; j < m; ++j) {
    Eigen::VectorXd plus = u0, minus = u0;
    plus[j] += h;
    minus[j] -= h;
    B->col(j) = (f(x0, plus) - f(x0, minus)) / (2 * h);
  }
}

}  // namespace demogym
