#include "envs/cartpole_reference.h"

#include <cmath>

namespace demogym {

Eigen::Vector4d CartPoleDerivative(const CartPoleParams& p, const Eigen::Vector4d& s,
                                   double force) {
  const double M = p.cart_mass, m = p.pole_mass, l = p.com(), I = p.inertia(), g = p.gravity;
  const double sin_t = std::sin(s[2]), cos_t = std::cos(s[2]), w = s[3];
  const double J = I + m * l * l;
  const double delta = J * (M + m) - m * m * l * l * cos_t * cos_t;
  const double theta_ddot = ((M + m) * m * g * l * sin_t - m * m * l * l * w * w * sin_t * cos_t -
                             m * l * cos_t * force) /
                            delta;
  const double x_ddot =
      (-m * m * l * l * g * sin_t * cos_t + J * m * l * w * w * sin_t + J * force) / delta;
  return Eigen::Vector4d(s[1], x_ddot, w, theta_ddot);
}

Eigen::Vector4d CartPoleRk4Step(const CartPoleParams& p, const Eigen::Vector4d& s, double force,
                                double h) {
  const Eigen::Vector4d k1 = CartPoleDerivative(p, s, force);
  const Eigen::Vector4d k2 = CartPoleDerivative(p, s + 0.5 * h * k1, force);
  const Eigen::Vector4d k3 = CartPoleDerivative(p, s + 0.5 * h * k2, force);
  const Eigen::Vector4d k4 = CartPoleDerivative(p, s + h * k3, force);
  return s + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

double CartPoleEnergy(const CartPoleParams& p, const Eigen::Vector4d& s) {
  const double M = p.cart_mass, m = p.pole_mass, l = p.com(), I = p.inertia(), g = p.gravity;
  const double xd = s[1], w = s[3], cos_t = std::cos(s[2]);
  return 0.5 * (M + m) * xd * xd + m * l * xd * w * cos_t + 0.5 * (I + m * l * l) * w * w +
         m * g * l * cos_t;
}

}  // namespace demogym
