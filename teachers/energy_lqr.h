// energy-lqr: seed 001 teacher 2 (chapter 4.2, appendix A.3/A.4), the
// demonstrator of CartPoleSwingUpHome-v0 (finite track, cart returns home).
// Yoshida's energy swing-up through a feedback-linearised cart servo, then an
// LQR catch. In the seed's coordinates s = [theta, thetadot, x, xdot]:
//   E = 1/2 (I + m l^2) thetadot^2 + m g l cos(theta),  E_ref = m g l,
//   omega_n = sqrt(m g l / (I + m l^2)),
//   |G| = 1 / sqrt((1 - c^2)^2 + (2 zeta c)^2),  angle G = atan2(2 zeta c, 1 - c^2),
//   phi = -atan2(thetadot / omega_n, theta - pi),
//   amp = a sign(E - E_ref) if |E - E_ref| >= b, else a (E - E_ref) / b,
//   x_ref = (amp / |G|) sin(phi - pi + angle G),
//   v = -2 zeta (omega_n / c) xdot + (omega_n / c)^2 (x_ref - x),
//   F = (v - f4) / g4, with xddot = f4 + g4 F the cart row of eq. (4.1).
// Catch: when |E - E_ref| < eps1 and cos(theta) > eps2, F = -K s with
// theta taken about the nearest upright (0 or 2 pi) and K the LQR gain of the
// reference model linearised at the upright, from our own Riccati solver.
// Constants (docs/design.md §5, reconstructed): a = 0.3, b = 0.4, c = 0.9, zeta = 0.5,
// eps1 = 0.1, eps2 = cos 20 deg, Q = diag(1, 1, 1, 1), R = 0.1 on s
// (K ~ [-47.8, -12.7, -3.16, -5.82]).
#ifndef DEMOGYM_TEACHERS_ENERGY_LQR_H_
#define DEMOGYM_TEACHERS_ENERGY_LQR_H_

#include <Eigen/Core>
#include <memory>

#include "envs/cartpole_reference.h"
#include "teachers/common/teacher.h"

namespace demogym {

TeacherSpec EnergyLqrSpec();
std::unique_ptr<Controller> MakeEnergyLqr(const Env& env, const Options& options);

// The catch gain on s = [theta, thetadot, x, xdot] for the model `p`.
Eigen::RowVector4d CartPoleLqrGain(const CartPoleParams& p, const Eigen::Vector4d& q_diag,
                                   double r);

}  // namespace demogym

#endif  // DEMOGYM_TEACHERS_ENERGY_LQR_H_
