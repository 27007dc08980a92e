// Analytic reference model of the cart-pole, seed 001 appendix A.1, eq. (4.1).
//
// State s = [x, xdot, theta, thetadot], theta = 0 upright, pi hanging; the
// bar's centre of mass sits at (x + l sin(theta), l cos(theta)).
//   Delta  = (I + m l^2)(M + m) - m^2 l^2 cos^2(theta)
//   thetaddot = [(M + m) m g l sin(theta) - m^2 l^2 thetadot^2 sin(theta) cos(theta)
//                - m l cos(theta) F] / Delta
//   xddot  = [-m^2 l^2 g sin(theta) cos(theta) + (I + m l^2) m l thetadot^2 sin(theta)
//             + (I + m l^2) F] / Delta
// Integrated with classical RK4. Used by the tests (Bullet must agree with
// it) and by teacher design (linearisation).
#ifndef DEMOGYM_ENVS_CARTPOLE_REFERENCE_H_
#define DEMOGYM_ENVS_CARTPOLE_REFERENCE_H_

#include <Eigen/Core>

namespace demogym {

struct CartPoleParams {
  double cart_mass = 1.0;    // M [kg]
  double pole_mass = 0.1;    // m [kg], uniform bar
  double pole_length = 1.0;  // L [m]
  double gravity = 9.81;     // g [m/s^2]

  double com() const { return 0.5 * pole_length; }  // l [m]
  double inertia() const {
    return pole_mass * pole_length * pole_length / 12.0;
  }  // I about the COM
};

// ds/dt at state s under cart force F.
Eigen::Vector4d CartPoleDerivative(const CartPoleParams& p, const Eigen::Vector4d& s, double force);

// One classical Runge-Kutta step of length h with F held.
Eigen::Vector4d CartPoleRk4Step(const CartPoleParams& p, const Eigen::Vector4d& s, double force,
                                double h);

// Total mechanical energy [J] with the potential zero at the pivot height:
// 1/2 (M+m) xdot^2 + m l xdot thetadot cos(theta) + 1/2 (I + m l^2) thetadot^2
// + m g l cos(theta).
double CartPoleEnergy(const CartPoleParams& p, const Eigen::Vector4d& s);

}  // namespace demogym

#endif  // DEMOGYM_ENVS_CARTPOLE_REFERENCE_H_
