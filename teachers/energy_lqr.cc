#include "teachers/energy_lqr.h"

#include <cmath>

#include "core/angles.h"
#include "core/status.h"
#include "envs/cartpole.h"
#include "teachers/common/lqr.h"

namespace demogym {
namespace {

struct EnergyLqrConstants {
  double a, b, c, zeta, eps1, eps2;
};

class EnergyLqr : public Controller {
 public:
  EnergyLqr(const CartPoleParams& p, const EnergyLqrConstants& k, const Eigen::RowVector4d& gain)
      : p_(p), k_(k), gain_(gain) {
    const double l = p_.com();
    inertia_ = p_.inertia() + p_.pole_mass * l * l;
    e_ref_ = p_.pole_mass * p_.gravity * l;
    omega_n_ = std::sqrt(e_ref_ / inertia_);
    const double c = k_.c, z = k_.zeta;
    g_abs_ = 1.0 / std::sqrt((1 - c * c) * (1 - c * c) + (2 * z * c) * (2 * z * c));
    g_angle_ = std::atan2(2 * z * c, 1 - c * c);
  }

  void Act(const Eigen::Ref<const Eigen::VectorXd>& obs,
           Eigen::Ref<Eigen::VectorXd> action) override {
    // observation [x, xdot, theta, thetadot]; theta into [0, 2 pi)
    const double x = obs[0], x_dot = obs[1], theta_dot = obs[3];
    const double theta = WrapTwoPi(obs[2]);
    const double energy = 0.5 * inertia_ * theta_dot * theta_dot + e_ref_ * std::cos(theta);
    const double e_err = energy - e_ref_;

    // catch: lqr about the nearest upright
    if (std::abs(e_err) < k_.eps1 && std::cos(theta) > k_.eps2) {
      const double theta_err = theta > M_PI ? theta - 2 * M_PI : theta;
      action[0] = -gain_.dot(Eigen::RowVector4d(theta_err, theta_dot, x, x_dot));
      return;
    }

    // swing: energy-shaped cart reference through the linearised cart servo
    const double phi = -std::atan2(theta_dot / omega_n_, theta - M_PI);
    const double amp =
        std::abs(e_err) >= k_.b ? k_.a * (e_err > 0 ? 1.0 : -1.0) : k_.a * e_err / k_.b;
    const double x_ref = (amp / g_abs_) * std::sin(phi - M_PI + g_angle_);
    const double w = omega_n_ / k_.c;
    const double v = -2 * k_.zeta * w * x_dot + w * w * (x_ref - x);
    action[0] = (v - CartDrift(theta, theta_dot)) / CartGain(theta);
  }

 private:
  // xddot = f4 + g4 F, the cart row of eq. (4.1)
  double Delta(double theta) const {
    const double m = p_.pole_mass, l = p_.com(), c = std::cos(theta);
    return inertia_ * (p_.cart_mass + m) - m * m * l * l * c * c;
  }
  double CartDrift(double theta, double theta_dot) const {
    const double m = p_.pole_mass, l = p_.com(), s = std::sin(theta), c = std::cos(theta);
    return (-m * m * l * l * p_.gravity * s * c + inertia_ * m * l * theta_dot * theta_dot * s) /
           Delta(theta);
  }
  double CartGain(double theta) const { return inertia_ / Delta(theta); }

  CartPoleParams p_;
  EnergyLqrConstants k_;
  Eigen::RowVector4d gain_;
  double inertia_ = 0, e_ref_ = 0, omega_n_ = 0, g_abs_ = 0, g_angle_ = 0;
};

}  // namespace

Eigen::RowVector4d CartPoleLqrGain(const CartPoleParams& p, const Eigen::Vector4d& q_diag,
                                   double r) {
  // eq. (4.1) in s = [theta, thetadot, x, xdot], linearised at the upright
  const Dynamics f = [&p](const Eigen::VectorXd& s, const Eigen::VectorXd& u) {
    const Eigen::Vector4d env_order(s[2], s[3], s[0], s[1]);
    const Eigen::Vector4d d = CartPoleDerivative(p, env_order, u[0]);
    return Eigen::VectorXd(Eigen::Vector4d(d[2], d[3], d[0], d[1]));
  };
  Eigen::MatrixXd A, B;
  Linearize(f, Eigen::VectorXd::Zero(4), Eigen::VectorXd::Zero(1), &A, &B);
  const Eigen::MatrixXd Q = q_diag.asDiagonal();
  const Eigen::MatrixXd R = Eigen::MatrixXd::Constant(1, 1, r);
  const Eigen::MatrixXd K = LqrGain(A, B, Q, R);
  return K.row(0);
}

TeacherSpec EnergyLqrSpec() {
  return {
      "energy-lqr",
      "source 001 teacher 2: Yoshida's energy swing-up with a feedback-linearised cart servo "
      "on a finite track, LQR catch that brings the cart home",
      "source 001 chapter 4.2, appendix A.3/A.4",
      {"CartPoleSwingUpHome-v0"},
      {{"a", 0.3, "cart reference amplitude [m]"},
       {"b", 0.4, "energy error below which the amplitude shrinks [J]"},
       {"c", 0.9, "servo bandwidth ratio omega_servo = omega_n / c"},
       {"zeta", 0.5, "servo damping ratio"},
       {"eps1", 0.1, "catch when |E - E_ref| < eps1 [J] ..."},
       {"eps2_deg", 20.0, "... and |theta| < eps2_deg from upright [deg]"},
       {"q", std::vector<double>{1, 1, 1, 1}, "LQR state weights on [theta, thetadot, x, xdot]"},
       {"r", 0.1, "LQR input weight"}}};
}

std::unique_ptr<Controller> MakeEnergyLqr(const Env& env, const Options& options) {
  static const TeacherSpec spec = EnergyLqrSpec();
  const auto* cartpole = dynamic_cast<const CartPoleEnv*>(&env);
  if (cartpole == nullptr) throw Internal("energy-lqr needs a cart-pole env");
  OptionReader reader("teacher energy-lqr", spec.options, options);
  EnergyLqrConstants k;
  k.a = reader.GetNumberIn("a", 0, 1e3);
  k.b = reader.GetNumberIn("b", 1e-9, 1e3);
  k.c = reader.GetNumberIn("c", 1e-3, 0.999);
  k.zeta = reader.GetNumberIn("zeta", 1e-3, 10);
  k.eps1 = reader.GetNumberIn("eps1", 0, 1e3);
  k.eps2 = std::cos(reader.GetNumberIn("eps2_deg", 0, 180) * M_PI / 180);
  const std::vector<double> q = reader.GetList("q");
  if (q.size() != 4 || q[0] < 0 || q[1] < 0 || q[2] < 0 || q[3] < 0) {
    throw InvalidArgument(
        "teacher energy-lqr option 'q' needs 4 non-negative weights on "
        "[theta, thetadot, x, xdot]");
  }
  const double r = reader.GetNumberIn("r", 1e-12, 1e12);
  const Eigen::RowVector4d gain =
      CartPoleLqrGain(cartpole->params(), Eigen::Vector4d(q[0], q[1], q[2], q[3]), r);
  return std::make_unique<EnergyLqr>(cartpole->params(), k, gain);
}

}  // namespace demogym
