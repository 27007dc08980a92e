#include "envs/furuta_reference.h"

#include <cmath>

namespace demogym {

double FurutaParams::a() const {
  const double l1 = arm_length;
  return motor_inertia + arm_mass * l1 * l1 / 3.0 + (pendulum_mass + tip_mass) * l1 * l1;
}

double FurutaParams::b() const {
  const double l2 = pendulum_length;
  return pendulum_mass * l2 * l2 / 3.0 + tip_mass * l2 * l2;
}

double FurutaParams::c() const {
  return (0.5 * pendulum_mass + tip_mass) * arm_length * pendulum_length;
}

double FurutaParams::d() const {
  return (0.5 * pendulum_mass + tip_mass) * gravity * pendulum_length;
}

Eigen::Vector4d FurutaDerivative(const FurutaParams& p, const Eigen::Vector4d& s, double torque) {
  const double a = p.a(), b = p.b(), c = p.c(), d = p.d();
  const double ad = s[1], bd = s[3];
  const double sb = std::sin(s[2]), cb = std::cos(s[2]);
  // mass matrix [[m11, m12], [m12, m22]] and right-hand sides
  const double m11 = a + b * sb * sb, m12 = -c * cb, m22 = b;
  const double r1 = torque - p.arm_friction * ad - 2.0 * b * sb * cb * ad * bd - c * sb * bd * bd;
  const double r2 = -p.pendulum_friction * bd + b * sb * cb * ad * ad + d * sb;
  const double det = m11 * m22 - m12 * m12;
  const double alpha_ddot = (m22 * r1 - m12 * r2) / det;
  const double beta_ddot = (m11 * r2 - m12 * r1) / det;
  return Eigen::Vector4d(ad, alpha_ddot, bd, beta_ddot);
}

Eigen::Vector4d FurutaRk4Step(const FurutaParams& p, const Eigen::Vector4d& s, double torque,
                              double h) {
  const Eigen::Vector4d k1 = FurutaDerivative(p, s, torque);
  const Eigen::Vector4d k2 = FurutaDerivative(p, s + 0.5 * h * k1, torque);
  const Eigen::Vector4d k3 = FurutaDerivative(p, s + 0.5 * h * k2, torque);
  const Eigen::Vector4d k4 = FurutaDerivative(p, s + h * k3, torque);
  return s + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

double FurutaEnergy(const FurutaParams& p, const Eigen::Vector4d& s) {
  const double ad = s[1], bd = s[3];
  const double sb = std::sin(s[2]), cb = std::cos(s[2]);
  return 0.5 * (p.a() + p.b() * sb * sb) * ad * ad - p.c() * cb * ad * bd + 0.5 * p.b() * bd * bd +
         p.d() * cb;
}

}  // namespace demogym
