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

// When the settled designs act: the estimated hub errors within error_tol and
// the estimated hub rates within rate_tol enter the settled phase; a hub error
// beyond exit_factor x error_tol leaves it (hysteresis).
struct SettleRule {
  double error_tol = 0;  // [rad]; 0 = never settle
  double rate_tol = 0;   // [rad/s]
  double exit_factor = 3;
};

class FlexLqg : public Controller {
 public:
  FlexLqg(std::vector<Design> designs, std::vector<Design> settled_designs, SettleRule rule,
          int dofs, int theta2_index, double accel_scale)
      : designs_(std::move(designs)),
        settled_designs_(std::move(settled_designs)),
        rule_(rule),
        n_(dofs),
        i2_(theta2_index),
        accel_scale_(accel_scale) {
    x_hat_ = x_ref_ = Eigen::VectorXd::Zero(2 * n_);
  }

  void Reset(uint64_t /*episode_seed*/) override {
    started_ = false;
    settled_ = false;
    u_prev_.setZero();
  }

  void Act(const Eigen::Ref<const Eigen::VectorXd>& obs,
           Eigen::Ref<Eigen::VectorXd> action) override {
    const Eigen::Index m = obs.size();
    Eigen::Vector4d y(obs[0], obs[2], obs[4] / accel_scale_, obs[5] / accel_scale_);
    x_ref_.setZero();
    x_ref_[0] = obs[m - 2];
    x_ref_[i2_] = obs[m - 1];
    if (started_ && !settled_designs_.empty()) UpdatePhase();
    const Design* d =
        &Nearest(settled_ ? settled_designs_ : designs_, started_ ? x_hat_[i2_] : y[1]);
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
  // The settled phase from the predicted estimate x_k|k-1 (SettleRule).
  void UpdatePhase() {
    const double e1 = std::abs(x_hat_[0] - x_ref_[0]), e2 = std::abs(x_hat_[i2_] - x_ref_[i2_]);
    const double r1 = std::abs(x_hat_[n_]), r2 = std::abs(x_hat_[n_ + i2_]);
    if (settled_) {
      settled_ = std::max(e1, e2) <= rule_.exit_factor * rule_.error_tol;
    } else {
      settled_ = std::max(e1, e2) <= rule_.error_tol && std::max(r1, r2) <= rule_.rate_tol;
    }
  }

  static const Design& Nearest(const std::vector<Design>& designs, double theta2) {
    size_t best = 0;
    for (size_t k = 1; k < designs.size(); ++k) {
      if (std::abs(designs[k].theta2 - theta2) < std::abs(designs[best].theta2 - theta2)) {
        best = k;
      }
    }
    return designs[best];
  }

  std::vector<Design> designs_, settled_designs_;  // settled: empty = no settled phase
  SettleRule rule_;
  int n_, i2_;
  double accel_scale_;
  bool started_ = false, settled_ = false;
  Eigen::VectorXd x_hat_, x_ref_;
  Eigen::Vector2d u_prev_ = Eigen::Vector2d::Zero();
};

// feedback = zv: input shaping and a PD on the hubs. The move from the start
// to the targets follows a minimum-jerk profile s(t) over move_s seconds,
// shaped by a zero-vibration (ZV) shaper on each of the first two free-hub
// modes of the linearised model at theta2 = 0, convolved (four impulses at 0,
// T1/2, T2/2, (T1 + T2)/2 with T the damped periods): r(t) = theta0 +
// sum_j A_j s(t - t_j) (theta* - theta0). The drives get the rigid-arm
// feedforward (M_r rdd + D_r rd on the hub rows and columns of the linear
// model, per volt) and a PD on the tracking error, u_i += kp_i (r_i -
// theta_i) + kd_i (rd_i - w_i), with kp_i = J_i wc^2 / Kt_i and kd_i = 2 zeta
// J_i wc / Kt_i on the rigid hub inertias J_i (the diagonal of M_r), and w_i
// the observation's hub rate through two first-order low-passes at
// rate_filter_hz (the hub-1 rotor behind the root spring cannot take an
// unfiltered rate gain at 10 ms).
struct ZvPdDesign {
  std::vector<double> times, amplitudes;         // shaper impulses [s], sum 1
  Eigen::Matrix2d feedforward_m, feedforward_d;  // [V s^2/rad], [V s/rad]
  Eigen::Vector2d kp, kd;                        // [V/rad], [V s/rad]
  double filter_pole = 0;                        // per-step pole of each low-pass
  double move_s = 1.5;                           // [s]
  double dt = 0.01;
};

// The ZV shaper of one mode (f [Hz], zeta) convolved into (times, amplitudes):
// amplitudes 1 / (1 + K), K / (1 + K) at 0 and half the damped period,
// K = exp(-zeta pi / sqrt(1 - zeta^2)).
void AppendZvShaper(double f, double zeta, std::vector<double>* times,
                    std::vector<double>* amplitudes) {
  const double wd = 2 * M_PI * f * std::sqrt(1 - zeta * zeta);
  const double k = std::exp(-zeta * M_PI / std::sqrt(1 - zeta * zeta));
  const std::vector<double> t0 = *times, a0 = *amplitudes;
  times->clear();
  amplitudes->clear();
  for (size_t i = 0; i < t0.size(); ++i) {
    times->push_back(t0[i]);
    amplitudes->push_back(a0[i] / (1 + k));
    times->push_back(t0[i] + M_PI / wd);
    amplitudes->push_back(a0[i] * k / (1 + k));
  }
}

class FlexZvPd : public Controller {
 public:
  explicit FlexZvPd(ZvPdDesign d) : d_(std::move(d)) {}

  void Reset(uint64_t /*episode_seed*/) override {
    step_ = 0;
    w1_.setZero();
    w2_.setZero();
  }

  void Act(const Eigen::Ref<const Eigen::VectorXd>& obs,
           Eigen::Ref<Eigen::VectorXd> action) override {
    const Eigen::Index m = obs.size();
    const Eigen::Vector2d theta(obs[0], obs[2]), rate(obs[1], obs[3]);
    const Eigen::Vector2d target(obs[m - 2], obs[m - 1]);
    if (step_ == 0) start_ = theta;
    // the shaped minimum-jerk profile and its first two derivatives
    const double t = step_ * d_.dt, tm = d_.move_s;
    double s = 0, sd = 0, sdd = 0;
    for (size_t i = 0; i < d_.times.size(); ++i) {
      const double x = std::clamp((t - d_.times[i]) / tm, 0.0, 1.0);
      const double a = d_.amplitudes[i];
      s += a * x * x * x * (10 - 15 * x + 6 * x * x);
      sd += a * 30 * x * x * (1 - x) * (1 - x) / tm;
      sdd += a * 60 * x * (1 - x) * (1 - 2 * x) / (tm * tm);
    }
    const Eigen::Vector2d delta = target - start_;
    const Eigen::Vector2d r = start_ + s * delta, rd = sd * delta, rdd = sdd * delta;
    w1_ = d_.filter_pole * w1_ + (1 - d_.filter_pole) * rate;
    w2_ = d_.filter_pole * w2_ + (1 - d_.filter_pole) * w1_;
    const Eigen::Vector2d u = d_.feedforward_m * rdd + d_.feedforward_d * rd +
                              d_.kp.cwiseProduct(r - theta) + d_.kd.cwiseProduct(rd - w2_);
    action = u.cwiseMax(-kVoltageLimit).cwiseMin(kVoltageLimit);
    ++step_;
  }

 private:
  ZvPdDesign d_;
  int step_ = 0;
  Eigen::Vector2d start_ = Eigen::Vector2d::Zero(), w1_ = start_, w2_ = start_;
};

ZvPdDesign MakeZvPdDesign(const FlexArmEnv& env, double bandwidth, double zeta,
                          double rate_filter_hz, double move_s, double dt) {
  const FlexArmModel& model = env.model();
  const int i2 = model.params().theta2_index();
  ZvPdDesign d;
  d.dt = dt;
  const Eigen::VectorXd hz = model.ModalFrequencies(0.0, false);
  d.times = {0.0};
  d.amplitudes = {1.0};
  for (int k = 0; k < 2 && k < hz.size(); ++k) {
    // stiffness-proportional damping: zeta_k = beta omega_k / 2
    const double mode_zeta = 0.5 * model.params().damping_beta * 2 * M_PI * hz[k];
    AppendZvShaper(hz[k], std::min(mode_zeta, 0.5), &d.times, &d.amplitudes);
  }
  const FlexArmLinearModel lin = model.Linearise(0.0);
  const int hubs[2] = {0, i2};
  Eigen::Matrix2d m_rigid, d_rigid;
  for (int a = 0; a < 2; ++a) {
    for (int b = 0; b < 2; ++b) {
      m_rigid(a, b) = lin.M(hubs[a], hubs[b]);
      d_rigid(a, b) = lin.D(hubs[a], hubs[b]);
    }
  }
  const Eigen::Vector2d kt = env.torque_constants(), J = m_rigid.diagonal();
  d.feedforward_m = kt.cwiseInverse().asDiagonal() * m_rigid;
  d.feedforward_d = kt.cwiseInverse().asDiagonal() * d_rigid;
  d.move_s = move_s;
  for (int i = 0; i < 2; ++i) {
    d.kp[i] = J[i] * bandwidth * bandwidth / kt[i];
    d.kd[i] = 2 * zeta * J[i] * bandwidth / kt[i];
  }
  d.filter_pole = std::exp(-2 * M_PI * rate_filter_hz * dt);
  return d;
}

}  // namespace

TeacherSpec FlexLqgSpec() {
  return {
      "flex-lqg",
      "point-to-point reach with vibration suppression: discrete LQR on the linearised "
      "flexible model and a steady-state Kalman filter on the encoder angles and tip "
      "accelerometers, scheduled on theta2, with a quieter design once settled; or "
      "(feedback=zv) a ZV-shaped move and a PD on the hubs (FlexArm-v0 with option task=reach)",
      "source 002 rig (hub encoders, tip accelerometers); docs/design.md §4.4, §5",
      {"FlexArm-v0"},
      {{"feedback", std::string("lqg"),
        "lqg (LQR + Kalman filter on [theta1, theta2, a1, a2]), hub (the same LQR with cost "
        "and filter on the hub angles alone: the comparison) or zv (a ZV-shaped target and "
        "a PD on the hubs: the second comparison)"},
       {"zv_move_s", 1.5, "zv: duration of the minimum-jerk move before shaping [s]"},
       {"zv_bandwidth", 1.5, "zv: PD bandwidth on the rigid hub inertias [rad/s]"},
       {"zv_damping", 0.7, "zv: PD damping ratio"},
       {"zv_rate_filter_hz", 3.0,
        "zv: cut-off of each of the two low-passes on the hub rates [Hz]"},
       {"schedule_step_deg", 10.0,
        "one design per this many degrees of theta2 across the stop range; 0 = one design "
        "at theta2 = 0"},
       {"angle_tol_deg", 1.0, "LQR: hub error scale [deg]"},
       {"tip_tol_m", 0.005, "LQR: tip displacement scale normal to the links [m]"},
       {"tip_rate_tol", 0.05, "LQR: tip velocity scale normal to the links [m/s]"},
       {"voltage_scale", 5.0, "LQR: drive voltage scale [V]"},
       {"input_noise_v", 0.003, "Kalman filter: process noise, std of a drive disturbance [V]"},
       {"settle_error_deg", 0.15,
        "settled phase: enter it once both estimated hub errors are within this [deg] (and "
        "the rates within settle_rate_deg_s), leave it beyond 3x; 0 = no settled phase "
        "(feedback=hub: none unless given)"},
       {"settle_rate_deg_s", 2.0, "settled phase: estimated hub rates within this [deg/s]"},
       {"settled_input_noise_v", 3e-4,
        "settled phase: the filter's process noise [V] (lower: less noise gain, slower hold)"}}};
}

std::unique_ptr<Controller> MakeFlexLqg(const Env& env, const Options& options) {
  static const TeacherSpec spec = FlexLqgSpec();
  OptionReader reader("teacher flex-lqg", spec.options, options);
  const std::string feedback = reader.GetChoice("feedback", {"lqg", "hub", "zv"});
  const bool hub = feedback == "hub";
  const double zv_bandwidth = reader.GetNumberIn("zv_bandwidth", 1e-3, 1e3);
  const double zv_damping = reader.GetNumberIn("zv_damping", 0, 10);
  const double zv_rate_filter_hz = reader.GetNumberIn("zv_rate_filter_hz", 1e-3, 1e3);
  const double zv_move_s = reader.GetNumberIn("zv_move_s", 0.05, 5);
  const double step_deg = reader.GetNumberIn("schedule_step_deg", 0, 180);
  Weights w;
  w.angle_tol = reader.GetNumberIn("angle_tol_deg", 1e-6, 1e3) * kDeg;
  w.tip_tol = reader.GetNumberIn("tip_tol_m", 1e-9, 1e3);
  w.tip_rate_tol = reader.GetNumberIn("tip_rate_tol", 1e-9, 1e3);
  w.voltage_scale = reader.GetNumberIn("voltage_scale", 1e-6, 1e6);
  w.input_noise = reader.GetNumberIn("input_noise_v", 1e-9, 1e3);
  SettleRule rule;
  // the comparison feedback=hub keeps one phase unless the rule is given
  const bool settle = !hub || options.count("settle_error_deg") > 0;
  rule.error_tol = settle ? reader.GetNumberIn("settle_error_deg", 0, 90) * kDeg : 0.0;
  rule.rate_tol = reader.GetNumberIn("settle_rate_deg_s", 0, 1e4) * kDeg;
  Weights settled = w;
  settled.input_noise = reader.GetNumberIn("settled_input_noise_v", 1e-9, 1e3);
  const auto* arm = dynamic_cast<const FlexArmEnv*>(&env);
  if (arm == nullptr) throw Internal("flex-lqg needs a FlexArm-v0 env");
  if (!arm->reach()) {
    throw InvalidArgument(
        "teacher flex-lqg drives FlexArm-v0's task reach: make the env with option "
        "task=reach (the excite task has no targets; its teacher is bangbang-excite)");
  }
  if (feedback == "zv") {
    return std::make_unique<FlexZvPd>(MakeZvPdDesign(*arm, zv_bandwidth, zv_damping,
                                                     zv_rate_filter_hz, zv_move_s, env.spec().dt));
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
  std::vector<Design> designs, settled_designs;
  for (double t : grid) designs.push_back(MakeFlexDesign(*arm, t, w, dt, hub));
  if (rule.error_tol > 0) {
    for (double t : grid) settled_designs.push_back(MakeFlexDesign(*arm, t, settled, dt, hub));
  }
  return std::make_unique<FlexLqg>(std::move(designs), std::move(settled_designs), rule,
                                   arm->model().dofs(), arm->params().theta2_index(),
                                   arm->accel_scale());
}

}  // namespace demogym
