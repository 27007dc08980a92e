#include "teachers/furuta_energy_lqr.h"

#include <algorithm>
#include <cmath>

#include "envs/common/angles.h"
#include "envs/common/status.h"
#include "envs/furuta.h"
#include "teachers/common/lqr.h"

namespace demogym {
namespace {

struct FurutaEnergyLqrConstants {
  double k_e, e_ref, k_v, k_p, u_max, kick_rate, kick_energy, catch_angle, catch_energy,
      release_angle, t_max;
};

class FurutaEnergyLqr : public Controller {
 public:
  FurutaEnergyLqr(const FurutaParams& p, const FurutaEnergyLqrConstants& k,
                  const Eigen::RowVector4d& gain)
      : p_(p), k_(k), gain_(gain) {}

  void Reset(uint64_t episode_seed) override {
    (void)episode_seed;
    caught_ = false;
  }

  void Act(const Eigen::Ref<const Eigen::VectorXd>& obs,
           Eigen::Ref<Eigen::VectorXd> action) override {
    const double a = p_.a(), b = p_.b(), c = p_.c(), d = p_.d();
    const double alpha = obs[0], alpha_dot = obs[1], beta = WrapPi(obs[2]), beta_dot = obs[3];
    const double sb = std::sin(beta), cb = std::cos(beta);
    const double energy = 0.5 * b * beta_dot * beta_dot + d * (cb - 1);

    if (caught_ && std::abs(beta) > k_.release_angle) caught_ = false;
    if (!caught_ && std::abs(beta) < k_.catch_angle && std::abs(energy) < k_.catch_energy) {
      caught_ = true;
    }
    double torque;
    if (caught_) {
      torque = -gain_.dot(Eigen::RowVector4d(alpha, alpha_dot, beta, beta_dot));
    } else {
      // pumping factor betadot cos(beta), floored near hanging rest so that a
      // start at rest moves (sign(0) = +1)
      double w = beta_dot * cb;
      if (energy + 2 * d < k_.kick_energy && std::abs(w) < k_.kick_rate) {
        w = w >= 0 ? k_.kick_rate : -k_.kick_rate;
      }
      const double u =
          std::clamp(-k_.k_e * (energy - k_.e_ref) * w - k_.k_v * alpha_dot - k_.k_p * alpha,
                     -k_.u_max, k_.u_max);
      const double beta_ddot = (c * cb * u + b * sb * cb * alpha_dot * alpha_dot + d * sb -
                                p_.pendulum_friction * beta_dot) /
                               b;
      torque = (a + b * sb * sb) * u - c * cb * beta_ddot + p_.arm_friction * alpha_dot +
               2 * b * sb * cb * alpha_dot * beta_dot + c * sb * beta_dot * beta_dot;
    }
    action[0] = std::clamp(torque, -k_.t_max, k_.t_max);
  }

 private:
  FurutaParams p_;
  FurutaEnergyLqrConstants k_;
  Eigen::RowVector4d gain_;
  bool caught_ = false;
};

}  // namespace

void FurutaLinearUpright(const FurutaParams& p, Eigen::MatrixXd* A, Eigen::MatrixXd* B) {
  const Dynamics f = [&p](const Eigen::VectorXd& s, const Eigen::VectorXd& u) {
    return Eigen::VectorXd(FurutaDerivative(p, s, u[0]));
  };
  Linearize(f, Eigen::VectorXd::Zero(4), Eigen::VectorXd::Zero(1), A, B);
}

Eigen::RowVector4d FurutaLqrGain(const FurutaParams& p, const Eigen::Vector4d& q_diag, double r) {
  Eigen::MatrixXd A, B;
  FurutaLinearUpright(p, &A, &B);
  const Eigen::MatrixXd Q = q_diag.asDiagonal();
  const Eigen::MatrixXd R = Eigen::MatrixXd::Constant(1, 1, r);
  const Eigen::MatrixXd K = LqrGain(A, B, Q, R);
  return K.row(0);
}

TeacherSpec FurutaEnergyLqrSpec() {
  return {"furuta-energy-lqr",
          "seed 000's swing-up and LQR catch: energy pumping in arm-acceleration space "
          "(partial feedback linearisation) with arm spring-damper, LQR about the upright",
          "seed 000 \"Open and closed loop experiments\"; SPEC 4.2, 5",
          {"FurutaSwingUp-v0"},
          {{"k_E", 60.0, "energy pumping gain on the arm acceleration [rad/(s J)]"},
           {"E_ref", 0.35, "pendulum energy the swing pumps towards, above the upright's 0 [J]"},
           {"k_v", 4.0, "arm speed damping on the arm acceleration [1/s]"},
           {"k_p", 5.0, "arm angle stiffness on the arm acceleration [1/s^2]"},
           {"u_max", 60.0, "limit of the commanded arm acceleration [rad/s^2]"},
           {"kick_rate", 1.0,
            "near hanging rest |betadot cos beta| is raised to at least kick_rate [rad/s] ..."},
           {"kick_energy", 0.01, "... while E + 2d < kick_energy [J]"},
           {"catch_angle", 0.4, "catch when |beta| < catch_angle [rad] ..."},
           {"catch_energy", 0.3, "... and |E| < catch_energy [J]"},
           {"release_angle", 1.5, "back to the swing when |beta| > release_angle [rad]"},
           {"q", std::vector<double>{0.1, 0, 30, 0},
            "LQR state weights on [alpha, alphadot, beta, betadot]"},
           {"r", 1.0, "LQR input weight"}}};
}

std::unique_ptr<Controller> MakeFurutaEnergyLqr(const Env& env, const Options& options) {
  static const TeacherSpec spec = FurutaEnergyLqrSpec();
  const auto* furuta = dynamic_cast<const FurutaEnv*>(&env);
  if (furuta == nullptr) throw InvalidArgument("furuta-energy-lqr needs the FurutaSwingUp-v0 env");
  OptionReader reader("teacher furuta-energy-lqr", spec.options, options);
  FurutaEnergyLqrConstants k;
  k.k_e = reader.GetNumberIn("k_E", 0, 1e9);
  k.e_ref = reader.GetNumberIn("E_ref", -1e3, 1e3);
  k.k_v = reader.GetNumberIn("k_v", 0, 1e6);
  k.k_p = reader.GetNumberIn("k_p", 0, 1e6);
  k.t_max = furuta->torque_limit();
  k.u_max = reader.GetNumberIn("u_max", 0, 1e9);
  k.kick_rate = reader.GetNumberIn("kick_rate", 0, 1e3);
  k.kick_energy = reader.GetNumberIn("kick_energy", 0, 1e3);
  k.catch_angle = reader.GetNumberIn("catch_angle", 0, M_PI);
  k.catch_energy = reader.GetNumberIn("catch_energy", 0, 1e3);
  k.release_angle = reader.GetNumberIn("release_angle", 0, M_PI);
  if (k.release_angle < k.catch_angle) {
    throw InvalidArgument(
        "teacher furuta-energy-lqr option 'release_angle' must be >= 'catch_angle'");
  }
  const std::vector<double> q = reader.GetList("q");
  if (q.size() != 4 || q[0] < 0 || q[1] < 0 || q[2] < 0 || q[3] < 0) {
    throw InvalidArgument(
        "teacher furuta-energy-lqr option 'q' needs 4 non-negative weights on "
        "[alpha, alphadot, beta, betadot]");
  }
  const double r = reader.GetNumberIn("r", 1e-12, 1e12);
  const Eigen::RowVector4d gain =
      FurutaLqrGain(furuta->params(), Eigen::Vector4d(q[0], q[1], q[2], q[3]), r);
  return std::make_unique<FurutaEnergyLqr>(furuta->params(), k, gain);
}

}  // namespace demogym
