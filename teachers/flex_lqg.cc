#include "teachers/flex_lqg.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "core/status.h"
#include "envs/flexarm.h"
#include "envs/flexarm_observer.h"
#include "teachers/common/lqr.h"

namespace demogym {
namespace {

constexpr double kDeg = M_PI / 180;
constexpr double kVoltageLimit = 5.0;

struct Weights {
  double angle_tol = 1 * kDeg;  // [rad]
  double tip_tol = 0.005;       // [m]
  double tip_rate_tol = 0.05;   // [m/s]
  double voltage_scale = 5.0;   // [V]
  double input_noise = 0.003;   // [V]
};

// One design at one theta2: the discrete model, the regulator and the filter.
struct Design {
  double theta2 = 0;
  Eigen::MatrixXd Ad, Bd;  // x_{k+1} = Ad x_k + Bd u_k
  Eigen::MatrixXd C, D;    // y_k = C x_k + D u_{k-1}
  Eigen::MatrixXd K;       // u = -K (x - x*)
  Eigen::MatrixXd L;       // x_k|k = x_k|k-1 + L (y - C x_k|k-1 - D u_{k-1})
};

// hub_only: the comparison design, cost on the hub errors and hub rates,
// filter on the encoder angles alone.
Design MakeFlexDesign(const FlexArmEnv& env, double theta2, const Weights& w, double dt,
                      bool hub_only) {
  const FlexArmModel& model = env.model();
  const int n = model.dofs(), i1 = model.params().theta1_index(),
            i2 = model.params().theta2_index();
  const FlexArmSampledModel s = SampleFlexArm(model, env.torque_constants(), theta2, dt);
  Design d;
  d.theta2 = theta2;
  d.Ad = s.Ad;
  d.Bd = s.Bd;
  d.C = s.C;
  d.D = s.D;
  const Eigen::MatrixXd& Ja = s.Ja;

  // regulator cost: hub errors, tip displacements and tip velocities (hub_only:
  // hub errors and hub rates, tip_rate_tol at 1 m)
  Eigen::MatrixXd Cz = Eigen::MatrixXd::Zero(6, 2 * n);
  Cz(0, i1) = 1 / w.angle_tol;
  Cz(1, i2) = 1 / w.angle_tol;
  if (hub_only) {
    Cz(2, n + i1) = 1 / w.tip_rate_tol;
    Cz(3, n + i2) = 1 / w.tip_rate_tol;
  } else {
    Cz.block(2, 0, 2, n) = Ja / w.tip_tol;
    Cz.block(4, n, 2, n) = Ja / w.tip_rate_tol;
  }
  const Eigen::MatrixXd Q = Cz.transpose() * Cz + 1e-6 * Eigen::MatrixXd::Identity(2 * n, 2 * n);
  const Eigen::MatrixXd R = Eigen::MatrixXd::Identity(2, 2) / (w.voltage_scale * w.voltage_scale);
  d.K = DiscreteLqrGain(d.Ad, d.Bd, Q, R);

  // steady-state Kalman filter: the dual Riccati equation
  Eigen::MatrixXd Rv = FlexArmMeasurementCovariance(env.encoder_step(), env.accel_noise_std());
  if (hub_only) {
    // without accelerometers: the filter sees the angles only (C's rows 2, 3 unused)
    d.C.bottomRows(2).setZero();
    d.D.bottomRows(2).setZero();
    Rv(2, 2) = Rv(3, 3) = 1e12;
  }
  d.L = FlexArmKalmanGain(d.Ad, d.Bd, d.C, Rv, w.input_noise);
  return d;
}

class FlexLqg : public Controller {
 public:
  FlexLqg(std::vector<Design> designs, int dofs, int theta2_index, double accel_scale)
      : designs_(std::move(designs)), n_(dofs), i2_(theta2_index), accel_scale_(accel_scale) {
    x_hat_ = x_ref_ = Eigen::VectorXd::Zero(2 * n_);
  }

  void Reset(uint64_t /*episode_seed*/) override {
    started_ = false;
    u_prev_.setZero();
  }

  void Act(const Eigen::Ref<const Eigen::VectorXd>& obs,
           Eigen::Ref<Eigen::VectorXd> action) override {
    const Eigen::Index m = obs.size();
    Eigen::Vector4d y(obs[0], obs[2], obs[4] / accel_scale_, obs[5] / accel_scale_);
    x_ref_.setZero();
    x_ref_[0] = obs[m - 2];
    x_ref_[i2_] = obs[m - 1];
    const Design* d = &Nearest(started_ ? x_hat_[i2_] : y[1]);
    if (!started_) {
      // the start: at rest, straight, at the encoder angles
      x_hat_.setZero();
      x_hat_[0] = y[0];
      x_hat_[i2_] = y[1];
      started_ = true;
    } else {
      x_hat_ += d->L * (y - d->C * x_hat_ - d->D * u_prev_);
    }
    Eigen::Vector2d u = -d->K * (x_hat_ - x_ref_);
    u = u.cwiseMax(-kVoltageLimit).cwiseMin(kVoltageLimit);
    action = u;
    x_hat_ = d->Ad * x_hat_ + d->Bd * u;
    u_prev_ = u;
  }

 private:
  const Design& Nearest(double theta2) const {
    size_t best = 0;
    for (size_t k = 1; k < designs_.size(); ++k) {
      if (std::abs(designs_[k].theta2 - theta2) < std::abs(designs_[best].theta2 - theta2)) {
        best = k;
      }
    }
    return designs_[best];
  }

  std::vector<Design> designs_;
  int n_, i2_;
  double accel_scale_;
  bool started_ = false;
  Eigen::VectorXd x_hat_, x_ref_;
  Eigen::Vector2d u_prev_ = Eigen::Vector2d::Zero();
};

}  // namespace

TeacherSpec FlexLqgSpec() {
  return {
      "flex-lqg",
      "point-to-point reach with vibration suppression: discrete LQR on the linearised "
      "flexible model and a steady-state Kalman filter on the encoder angles and tip "
      "accelerometers, scheduled on theta2 (FlexArm-v0 with option task=reach)",
      "source 002 rig (hub encoders, tip accelerometers); docs/design.md §4.4, §5",
      {"FlexArm-v0"},
      {{"feedback", std::string("lqg"),
        "lqg (LQR + Kalman filter on [theta1, theta2, a1, a2]) or hub (LQR on the rigid "
        "model from the hub angles and rates alone: the comparison)"},
       {"schedule_step_deg", 10.0,
        "one design per this many degrees of theta2 across the stop range; 0 = one design "
        "at theta2 = 0"},
       {"angle_tol_deg", 1.0, "LQR: hub error scale [deg]"},
       {"tip_tol_m", 0.005, "LQR: tip displacement scale normal to the links [m]"},
       {"tip_rate_tol", 0.05, "LQR: tip velocity scale normal to the links [m/s]"},
       {"voltage_scale", 5.0, "LQR: drive voltage scale [V]"},
       {"input_noise_v", 0.003, "Kalman filter: process noise, std of a drive disturbance [V]"}}};
}

std::unique_ptr<Controller> MakeFlexLqg(const Env& env, const Options& options) {
  static const TeacherSpec spec = FlexLqgSpec();
  OptionReader reader("teacher flex-lqg", spec.options, options);
  const bool hub = reader.GetChoice("feedback", {"lqg", "hub"}) == "hub";
  const double step_deg = reader.GetNumberIn("schedule_step_deg", 0, 180);
  Weights w;
  w.angle_tol = reader.GetNumberIn("angle_tol_deg", 1e-6, 1e3) * kDeg;
  w.tip_tol = reader.GetNumberIn("tip_tol_m", 1e-9, 1e3);
  w.tip_rate_tol = reader.GetNumberIn("tip_rate_tol", 1e-9, 1e3);
  w.voltage_scale = reader.GetNumberIn("voltage_scale", 1e-6, 1e6);
  w.input_noise = reader.GetNumberIn("input_noise_v", 1e-9, 1e3);
  const auto* arm = dynamic_cast<const FlexArmEnv*>(&env);
  if (arm == nullptr) throw Internal("flex-lqg needs a FlexArm-v0 env");
  if (!arm->reach()) {
    throw InvalidArgument(
        "teacher flex-lqg drives FlexArm-v0's task reach: make the env with option "
        "task=reach (the excite task has no targets; its teacher is bangbang-excite)");
  }
  // the scheduling grid: 0, +-step, ... within the stop
  std::vector<double> grid = {0.0};
  if (step_deg > 0) {
    const double stop = arm->params().stop_angle;
    for (double t = step_deg * kDeg; t <= stop + 1e-12; t += step_deg * kDeg) {
      grid.push_back(t);
      grid.push_back(-t);
    }
  }
  const double dt = env.spec().dt;
  std::vector<Design> designs;
  for (double t : grid) designs.push_back(MakeFlexDesign(*arm, t, w, dt, hub));
  return std::make_unique<FlexLqg>(std::move(designs), arm->model().dofs(),
                                   arm->params().theta2_index(), arm->accel_scale());
}

}  // namespace demogym
