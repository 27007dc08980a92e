// Discrete-time linear-quadratic design on Eigen: the discrete algebraic
// Riccati equation (the LQR and, by duality, the steady-state Kalman filter)
// and the zero-order-hold discretisation. On the ground floor because both
// the teachers (teachers/common/lqr.h) and the envs' built-in observers
// (envs/flexarm_observer.h) design with them.
#ifndef DEMOGYM_CORE_RICCATI_H_
#define DEMOGYM_CORE_RICCATI_H_

#include <Eigen/Core>

namespace demogym {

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

}  // namespace demogym

#endif  // DEMOGYM_CORE_RICCATI_H_
