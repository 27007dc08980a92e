// Analytic reference model of the Furuta pendulum, seed 000 ("Equations of
// motion using the Lagrangian method", eqs. (2)-(25), Table 1).
//
// Coordinates: alpha = arm angle about the vertical axis, beta = pendulum
// angle about the arm's long axis, beta = 0 upright, beta = pi hanging.
// Arm: uniform rod (m_l1, l1) about its end, plus the motor-encoder inertia
// J_me about the vertical axis. Pendulum: uniform rod (m_l2, l2) plus a tip
// point mass M at its end. Both rods are thin (no inertia about their own
// long axis), as the seed's eq. (2) assumes. Constants, eqs. (22)-(25):
//   a = J_me + m_l1 l1^2 / 3 + m_l2 l1^2 + M l1^2     (arm row inertia)
//   b = m_l2 l2^2 / 3 + M l2^2                       (pendulum about its pivot)
//   c = m_l2 l1 l2 / 2 + M l1 l2                     (coupling)
//   d = m_l2 g l2 / 2 + M g l2                       (gravity torque)
// (Table 1: a = 9.6725e-3, b = 3.46112e-3, c = 4.0508e-3 kg m^2,
// d = 0.1938456 N m.)
// Lagrangian L = 1/2 (a + b sin^2 beta) alphadot^2 - c cos(beta) alphadot betadot
//              + 1/2 b betadot^2 - d cos(beta); Euler-Lagrange with the motor
// torque T and viscous friction b1, b2 (docs/design.md §4.2; the seed's printed
// eqs. (26)/(29) have typos, this is re-derived):
//   (a + b sin^2 b) alphaddot - c cos(b) betaddot + 2 b sin(b) cos(b) alphadot betadot
//       + c sin(b) betadot^2 = T - b1 alphadot
//   -c cos(b) alphaddot + b betaddot - b sin(b) cos(b) alphadot^2 - d sin(b)
//       = -b2 betadot
// Integrated with classical RK4. Used by the tests (Bullet must agree with
// it) and by teacher design (linearisation, energy).
#ifndef DEMOGYM_ENVS_FURUTA_REFERENCE_H_
#define DEMOGYM_ENVS_FURUTA_REFERENCE_H_

#include <Eigen/Core>

namespace demogym {

struct FurutaParams {
  double motor_inertia = 6.75e-6;      // J_me [kg m^2]
  double arm_mass = 0.27;              // m_l1 [kg]
  double arm_length = 0.205;           // l1 [m]
  double pendulum_mass = 0.09;         // m_l2 [kg]
  double pendulum_length = 0.208;      // l2 [m]
  double tip_mass = 0.05;              // M [kg]
  double gravity = 9.81;               // g [m/s^2]
  double arm_friction = 0.003;         // b1 [N m s/rad]
  double pendulum_friction = 0.00088;  // b2 [N m s/rad]

  // eqs. (22)-(25)
  double a() const;
  double b() const;
  double c() const;
  double d() const;
};

// ds/dt at s = [alpha, alphadot, beta, betadot] under arm torque T [N m],
// friction included.
Eigen::Vector4d FurutaDerivative(const FurutaParams& p, const Eigen::Vector4d& s, double torque);

// One classical Runge-Kutta step of length h with T held.
Eigen::Vector4d FurutaRk4Step(const FurutaParams& p, const Eigen::Vector4d& s, double torque,
                              double h);

// Total mechanical energy [J] with the potential zero at the pivot height:
// 1/2 (a + b sin^2 beta) alphadot^2 - c cos(beta) alphadot betadot
// + 1/2 b betadot^2 + d cos(beta). Hanging at rest is -d, upright at rest +d.
double FurutaEnergy(const FurutaParams& p, const Eigen::Vector4d& s);

}  // namespace demogym

#endif  // DEMOGYM_ENVS_FURUTA_REFERENCE_H_
