// Bullet-free reference model of FlexArm-v0 (docs/design.md §4.4): the lumped
// chain of envs/flexarm_kinematics.h in Eigen,
//
//   M(q) qdd + C(q, qd) qd + K q + D qd = B tau - F_fric(qd) - tau_stop(q, qd),
//
// with q = [theta1, phi_1..N, theta2, psi_1..N] (relative angles), and
//   M(q)         the planar composite-rigid-body mass matrix:
//                M_jk = J_k + (p_k - p_j) . S_k for k >= j, with the subtree
//                sums J_k = sum_{i >= k} (I_i + m_i |c_i - p_k|^2) and
//                S_k = sum_{i >= k} m_i (c_i - p_k) (p_k joint, c_i COM);
//   C(q, qd) qd  the Coriolis/centripetal torques, by planar RNEA at qdd = 0;
//   K            diag(0, EI_1/l_1 .. (N), 0, EI_2/l_2 .. (N));
//   D            beta K (stiffness-proportional damping);
//   B tau        tau_1 on theta1, tau_2 on theta2 (the reaction of motor 2
//                acts on link 1 through the relative coordinate);
//   F_fric       b_k thetadot_k + F_k tanh(thetadot_k / 0.01 rad/s) on the hubs;
//   tau_stop     k_s (theta2 -+ theta_s) + c_s thetadot2 while |theta2| > theta_s.
// qdd by an LDLT solve; RK4 steps of length h <= physics_dt.
//
// Energy: E = 1/2 qd' M qd + 1/2 q' K q + 1/2 k_s max(0, |theta2| - theta_s)^2;
// dE/dt = tau . [thetadot1, thetadot2] - qd' D qd - F_fric . qd_hubs
//         - c_s thetadot2^2 [in contact].
//
// Linearisation about an equilibrium q* (any hub angles, zero flex, at rest):
//   M(q*) qdd + D_lin qd + K q = B tau, D_lin = beta K + diag(b_1, b_2 on the hubs),
// whose modes solve the generalised eigenproblem K v = omega^2 M(q*) v.
#ifndef DEMOGYM_ENVS_FLEXARM_REFERENCE_H_
#define DEMOGYM_ENVS_FLEXARM_REFERENCE_H_

#include <Eigen/Core>
#include <vector>

#include "envs/flexarm_kinematics.h"

namespace demogym {

// The linear model at an equilibrium (n = 2N + 2 coordinates, 2 inputs).
struct FlexArmLinearModel {
  Eigen::MatrixXd M, K, D, B;
};

class FlexArmModel {
 public:
  explicit FlexArmModel(const FlexArmParams& params);

  const FlexArmParams& params() const { return params_; }
  const std::vector<PlanarBody>& chain() const { return chain_; }
  int dofs() const { return n_; }

  // M(q) by the composite-rigid-body algorithm (n x n, symmetric positive definite).
  Eigen::MatrixXd MassMatrix(const Eigen::Ref<const Eigen::VectorXd>& q) const;
  // M(q) qdd + C(q, qd) qd by planar recursive Newton-Euler.
  Eigen::VectorXd InverseDynamics(const Eigen::Ref<const Eigen::VectorXd>& q,
                                  const Eigen::Ref<const Eigen::VectorXd>& qd,
                                  const Eigen::Ref<const Eigen::VectorXd>& qdd) const;
  // Every generalised force but inertia: B tau - K q - D qd - F_fric - tau_stop.
  Eigen::VectorXd AppliedForces(const Eigen::Ref<const Eigen::VectorXd>& q,
                                const Eigen::Ref<const Eigen::VectorXd>& qd,
                                const Eigen::Vector2d& tau) const;
  // The joint-2 stop torque tau_stop (acts on theta2; zero out of contact).
  double StopTorque(double theta2, double theta2_dot) const;
  // qdd = M^-1 (AppliedForces - C qd) under hub torques tau [N m].
  Eigen::VectorXd Acceleration(const Eigen::Ref<const Eigen::VectorXd>& q,
                               const Eigen::Ref<const Eigen::VectorXd>& qd,
                               const Eigen::Vector2d& tau) const;
  // One classical RK4 step of the state x = [q; qd] (length 2n) with tau held.
  Eigen::VectorXd Rk4Step(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Vector2d& tau,
                          double h) const;
  // Total mechanical energy of x = [q; qd] [J] (kinetic + springs + stop).
  double Energy(const Eigen::Ref<const Eigen::VectorXd>& x) const;
  // Dissipated power at x [W]: qd' D qd + F_fric . qd_hubs + c_s thetadot2^2 in contact.
  double DissipatedPower(const Eigen::Ref<const Eigen::VectorXd>& x) const;

  // The linear model about hub angle theta2 (theta1 is a symmetry), zero flex.
  FlexArmLinearModel Linearise(double theta2) const;
  // Modal frequencies [Hz], ascending, of K v = omega^2 M(q*) v at theta2:
  // hubs_locked drops the theta1 and theta2 rows and columns (clamped links);
  // free hubs (current drive) drop the two rigid-body zero modes.
  Eigen::VectorXd ModalFrequencies(double theta2, bool hubs_locked) const;
  // Frequencies [Hz] of K v = omega^2 M v restricted to the coordinates `dofs`
  // (the others held at zero), ascending, zero modes (omega^2 below 1e-9 of the top) dropped.
  static Eigen::VectorXd RestrictedFrequencies(const Eigen::Ref<const Eigen::MatrixXd>& M,
                                               const Eigen::Ref<const Eigen::MatrixXd>& K,
                                               const std::vector<int>& dofs);
  // The highest undamped modal angular frequency, free hubs [rad/s] (sets
  // the largest stable explicit step h = 0.5 / omega_max).
  double MaxAngularFrequency() const;

 private:
  FlexArmParams params_;
  std::vector<PlanarBody> chain_;
  int n_;
  Eigen::VectorXd stiffness_;  // diagonal of K
};

}  // namespace demogym

#endif  // DEMOGYM_ENVS_FLEXARM_REFERENCE_H_
