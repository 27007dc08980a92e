// Linear-quadratic regulator design on Eigen: linearisation of a model by
// central differences, a continuous algebraic Riccati equation solver, and
// the LQR gain.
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

// DARE:  X = A^T X A - A^T X B (R + B^T X B)^-1 B^T X A + Q,
//        K = (R + B^T X B)^-1 B^T X A,  u_k = -K x_k.
// Solved by the structure-preserving doubling algorithm (Chu, Fan, Lin,
// Linear Algebra Appl. 396, 2005) on X = A^T X (I + G X)^-1 A + Q with
// G = B R^-1 B^T: A_{k+1} = A_k W^-1 A_k, G_{k+1} = G_k + A_k W^-1 G_k A_k^T,
// H_{k+1} = H_k + A_k^T H_k W^-1 A_k, W = I + G_k H_k; H_k -> X
// quadratically. The steady-state Kalman filter is the dual problem
// (A^T, C^T, process noise, measurement noise). Throws Internal when the
// iteration does not converge (not stabilisable / detectable).
Eigen::MatrixXd SolveDiscreteAre(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                 const Eigen::Ref<const Eigen::MatrixXd>& B,
                                 const Eigen::Ref<const Eigen::MatrixXd>& Q,
                                 const Eigen::Ref<const Eigen::MatrixXd>& R);

// ||A^T X A - A^T X B (R + B^T X B)^-1 B^T X A + Q - X|| (Frobenius).
double DareResidual(const Eigen::Ref<const Eigen::MatrixXd>& A,
                    const Eigen::Ref<const Eigen::MatrixXd>& B,
                    const Eigen::Ref<const Eigen::MatrixXd>& Q,
                    const Eigen::Ref<const Eigen::MatrixXd>& R,
                    const Eigen::Ref<const Eigen::MatrixXd>& X);

// K = (R + B^T X B)^-1 B^T X A for the solution X of the DARE.
Eigen::MatrixXd DiscreteLqrGain(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                const Eigen::Ref<const Eigen::MatrixXd>& B,
                                const Eigen::Ref<const Eigen::MatrixXd>& Q,
                                const Eigen::Ref<const Eigen::MatrixXd>& R);

// Zero-order-hold discretisation of dx/dt = A x + B u over dt:
// Ad = e^{A dt}, Bd = int_0^dt e^{A s} ds B (one matrix exponential of
// [A, B; 0, 0] dt, Pade with scaling and squaring).
void ZeroOrderHold(const Eigen::Ref<const Eigen::MatrixXd>& A,
                   const Eigen::Ref<const Eigen::MatrixXd>& B, double dt, Eigen::MatrixXd* Ad,
                   Eigen::MatrixXd* Bd);

// True if every eigenvalue of M has a negative real part.
bool IsHurwitz(const Eigen::Ref<const Eigen::MatrixXd>& M);

// dx/dt = f(x, u).
using Dynamics = std::function<Eigen::VectorXd(const Eigen::VectorXd& x, const Eigen::VectorXd& u)>;

// A = df/dx, B = df/du at (x0, u0) by central differences of step h.
void Linearize(const Dynamics& f, const Eigen::VectorXd& x0, const Eigen::VectorXd& u0,
               Eigen::MatrixXd* A, Eigen::MatrixXd* B, double h = 1e-6);

}  // namespace demogym

#endif  // DEMOGYM_TEACHERS_COMMON_LQR_H_
