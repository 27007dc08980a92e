#include "core/riccati.h"

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <unsupported/Eigen/MatrixFunctions>

#include "core/status.h"

namespace demogym {

Eigen::MatrixXd SolveDiscreteAre(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                 const Eigen::Ref<const Eigen::MatrixXd>& B,
                                 const Eigen::Ref<const Eigen::MatrixXd>& Q,
                                 const Eigen::Ref<const Eigen::MatrixXd>& R) {
  const Eigen::Index n = A.rows();
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  Eigen::MatrixXd Ak = A;
  Eigen::MatrixXd G = B * R.ldlt().solve(B.transpose());
  Eigen::MatrixXd H = 0.5 * (Q + Q.transpose());
  for (int k = 0; k < 100; ++k) {
    const Eigen::PartialPivLU<Eigen::MatrixXd> W(I + G * H);
    const Eigen::MatrixXd WinvA = W.solve(Ak);
    const Eigen::MatrixXd WinvG = W.solve(G);
    Eigen::MatrixXd H_next = H + Ak.transpose() * H * WinvA;
    G = G + Ak * WinvG * Ak.transpose();
    Ak = Ak * WinvA;
    H_next = 0.5 * (H_next + H_next.transpose());
    G = 0.5 * (G + G.transpose());
    const double change = (H_next - H).norm();
    H = H_next;
    if (!H.allFinite()) break;
    if (change <= 1e-13 * std::max(1.0, H.norm())) break;
  }
  // the solution must satisfy the equation and stabilise: rho(A - B K) < 1
  bool ok = H.allFinite() && DareResidual(A, B, Q, R, H) <= 1e-8 * std::max(1.0, H.norm());
  if (ok) {
    const Eigen::MatrixXd K = (R + B.transpose() * H * B).ldlt().solve(B.transpose() * H * A);
    ok = (A - B * K).eigenvalues().cwiseAbs().maxCoeff() < 1.0;
  }
  if (!ok) {
    throw Internal(
        "discrete Riccati equation: the doubling iteration found no stabilising solution ((A, "
        "B) not stabilisable or (A, Q) not detectable)");
  }
  return H;
}

double DareResidual(const Eigen::Ref<const Eigen::MatrixXd>& A,
                    const Eigen::Ref<const Eigen::MatrixXd>& B,
                    const Eigen::Ref<const Eigen::MatrixXd>& Q,
                    const Eigen::Ref<const Eigen::MatrixXd>& R,
                    const Eigen::Ref<const Eigen::MatrixXd>& X) {
  const Eigen::MatrixXd BtXA = B.transpose() * X * A;
  const Eigen::MatrixXd S = R + B.transpose() * X * B;
  return (A.transpose() * X * A - BtXA.transpose() * S.ldlt().solve(BtXA) + Q - X).norm();
}

Eigen::MatrixXd DiscreteLqrGain(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                const Eigen::Ref<const Eigen::MatrixXd>& B,
                                const Eigen::Ref<const Eigen::MatrixXd>& Q,
                                const Eigen::Ref<const Eigen::MatrixXd>& R) {
  const Eigen::MatrixXd X = SolveDiscreteAre(A, B, Q, R);
  const Eigen::MatrixXd S = R + B.transpose() * X * B;
  return S.ldlt().solve(B.transpose() * X * A);
}

void ZeroOrderHold(const Eigen::Ref<const Eigen::MatrixXd>& A,
                   const Eigen::Ref<const Eigen::MatrixXd>& B, double dt, Eigen::MatrixXd* Ad,
                   Eigen::MatrixXd* Bd) {
  const Eigen::Index n = A.rows(), m = B.cols();
  Eigen::MatrixXd aug = Eigen::MatrixXd::Zero(n + m, n + m);
  aug.topLeftCorner(n, n) = A * dt;
  aug.topRightCorner(n, m) = B * dt;
  const Eigen::MatrixXd e = aug.exp();
  *Ad = e.topLeftCorner(n, n);
  *Bd = e.topRightCorner(n, m);
}

}  // namespace demogym
