// Linear-quadratic regulator design on Eigen: linearisation of a model by
// central differences, a continuous algebraic Riccati equation solver, and
// the LQR gain. The discrete Riccati solver and the zero-order hold are in
// core/riccati.h (the envs' observers use them too).
//
// CARE:  A^T P + P A - P B R^-1 B^T P + Q = 0,  K = R^-1 B^T P,  u = -K x.
// Solved by the matrix sign function of the Hamiltonian
//   H = [A, -B R^-1 B^T; -Q, -A^T]
// (Newton iteration with determinant scaling; Roberts 1971, Byers 1987):
// with W = sign(H), the stabilising P solves [W12; W22 + I] P = -[W11 + I; W21]
// in least squares. Newton-Kleinman steps then polish P to machine precision.
#ifndef DEMOGYM_TEACHERS_COMMON_LQR_H_
#define DEMOGYM_TEACHERS_COMMON_LQR_H_

#include <Eigen/Core>
#include <functional>

#include "core/riccati.h"  // the discrete Riccati solver and the zero-order hold

namespace demogym {

// Solves the CARE; throws Internal when (A, B) is not stabilisable or the
// Hamiltonian has eigenvalues on the imaginary axis.
Eigen::MatrixXd SolveContinuousAre(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                   const Eigen::Ref<const Eigen::MatrixXd>& B,
                                   const Eigen::Ref<const Eigen::MatrixXd>& Q,
                                   const Eigen::Ref<const Eigen::MatrixXd>& R);

// ||A^T P + P A - P B R^-1 B^T P + Q|| (Frobenius).
double CareResidual(const Eigen::Ref<const Eigen::MatrixXd>& A,
                    const Eigen::Ref<const Eigen::MatrixXd>& B,
                    const Eigen::Ref<const Eigen::MatrixXd>& Q,
                    const Eigen::Ref<const Eigen::MatrixXd>& R,
                    const Eigen::Ref<const Eigen::MatrixXd>& P);

// K = R^-1 B^T P for the solution P of the CARE.
Eigen::MatrixXd LqrGain(const Eigen::Ref<const Eigen::MatrixXd>& A,
                        const Eigen::Ref<const Eigen::MatrixXd>& B,
                        const Eigen::Ref<const Eigen::MatrixXd>& Q,
                        const Eigen::Ref<const Eigen::MatrixXd>& R);

// True if every eigenvalue of M has a negative real part.
bool IsHurwitz(const Eigen::Ref<const Eigen::MatrixXd>& M);

// dx/dt = f(x, u).
using Dynamics = std::function<Eigen::VectorXd(const Eigen::VectorXd& x, const Eigen::VectorXd& u)>;

// A = df/dx, B = df/du at (x0, u0) by central differences of step h.
void Linearize(const Dynamics& f, const Eigen::VectorXd& x0, const Eigen::VectorXd& u0,
               Eigen::MatrixXd* A, Eigen::MatrixXd* B, double h = 1e-6);

}  // namespace demogym

#endif  // DEMOGYM_TEACHERS_COMMON_LQR_H_
