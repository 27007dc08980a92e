#include "envs/flexarm.h"

#include <BulletDynamics/Featherstone/btMultiBody.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <variant>

#include "core/status.h"

namespace demogym {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kVoltageLimit = 5.0;           // drive input range [V]
constexpr double kVoltPerMps2 = 0.1 / 9.80665;  // accelerometer sensitivity 100 mV/g
constexpr double kExcitedRate = 0.05;           // hub rate that counts as excited [rad/s]
constexpr double kStopDeg = 90.0;
constexpr double kDeg = M_PI / 180;
// task reach (docs/design.md §4.4, docs/decisions.md "FlexArm reach"): the
// episode, the success window and the success bounds over it
constexpr int kReachSteps = 600;           // 6 s
constexpr int kReachWindowSteps = 100;     // the final 1 s
constexpr double kReachErrorDeg = 1.0;     // |mean(theta_i - theta_i*)|
constexpr double kReachStdDeg = 0.5;       // std(theta_i - theta_i*)
constexpr double kReachRateDegS = 2.0;     // RMS(theta_i_dot) [deg/s]
constexpr double kReachAccelRms = 0.2;     // RMS(a_i) of the true tip accelerations [m/s^2]
constexpr double kFixedTarget1Deg = 20.0;  // the fixed start's targets
constexpr double kFixedTarget2Deg = 40.0;
// observe_estimate: the filter's process noise, a drive disturbance [V] (flex-lqg's default)
constexpr double kObserverInputNoise = 0.003;

std::vector<OptionSpec> PlantOptions() {
  return {
      {"segments", 6.0, "rigid segments N per link (2..16); 2N + 2 joints, 4N + 4 states"},
      {"link1_length", 0.5, "link 1 length L1 [m]"},
      {"link2_length", 0.5, "link 2 length L2 [m]"},
      {"link1_thickness", 0.002, "link 1 thickness in the plane [m] (source 002: 2 mm)"},
      {"link2_thickness", 0.001, "link 2 thickness in the plane [m] (source 002: 1 mm)"},
      {"link_width", 0.04, "link width, vertical [m]"},
      {"youngs_modulus", 69e9, "Young's modulus E [Pa] (aluminium)"},
      {"density", 2700.0, "density [kg/m^3] (aluminium)"},
      {"hub1_inertia", 1.2e-4, "hub-1 (direct drive) inertia J_h1 [kg m^2]"},
      {"motor2_mass", 0.40, "motor-2 assembly mass m_h2 on the link-1 tip [kg]"},
      {"motor2_inertia", 2.0e-4, "motor-2 assembly inertia J_h2 about its axis [kg m^2]"},
      {"hub2_inertia", 5.4e-5, "motor-2 rotor inertia J_r2, turning with link 2 [kg m^2]"},
      {"accel_mass", 0.01, "accelerometer mass at each tip [kg]"},
      {"payload_mass", 0.0,
       "payload: a point mass added at link 2's tip [kg], in [0, 1] (the 0.01 kg accelerometer "
       "included besides)"},
      {"hub1_friction", 5e-3, "hub-1 viscous friction b1 [N m s/rad]"},
      {"hub2_friction", 1e-3, "hub-2 viscous friction b2 [N m s/rad]"},
      {"hub1_coulomb", 0.0, "hub-1 Coulomb friction [N m] (tanh, 0.01 rad/s)"},
      {"hub2_coulomb", 0.0, "hub-2 Coulomb friction [N m] (tanh, 0.01 rad/s)"},
      {"damping_ratio", 0.02, "structural damping ratio zeta at damping_frequency_hz"},
      {"damping_frequency_hz", 11.25,
       "frequency of the stiffness-proportional damping c = beta k, beta = 2 zeta / omega_d [Hz]"},
      {"stop_deg", kStopDeg, "joint-2 stop at +-stop_deg [deg] (source 002: +-90)"},
      {"stop_stiffness", 20.0, "joint-2 stop penalty stiffness [N m/rad]"},
      {"stop_damping", 0.2, "joint-2 stop penalty damping [N m s/rad]"},
      {"torque_constant1", 0.15, "drive 1 current-mode gain tau1 = Kt1 u1 [N m/V]"},
      {"torque_constant2", 0.026, "drive 2 current-mode gain tau2 = Kt2 u2 [N m/V]"},
      {"encoder_cpr", 2000.0,
       "encoder counts per turn quantising theta1, theta2 (HEDL-5540 in quadrature); 0 = exact"},
      {"accel_noise_std", 0.02, "accelerometer noise std [m/s^2]"},
      {"accel_units", std::string("mps2"), "accelerometer unit: mps2 (m/s^2) or volt (100 mV/g)",
       /*observation_convention=*/true},
      {"observe_deflection", false, "append the tip deflections [w1, w2] [m] to the observation",
       /*observation_convention=*/true},
      {"observe_estimate", false,
       "append a steady-state Kalman filter's estimate of the 4N + 4 states (names NAME_est; "
       "task reach: the hub angles relative to the targets, theta1_error_est, "
       "theta2_error_est), "
       "computed in the env from the noisy theta1, theta2, a1, a2 and the applied voltages, "
       "designed on the linearised model at theta2 = 0 (the sensor package includes the "
       "observer)",
       /*observation_convention=*/true},
      {"task", std::string("excite"),
       "excite (9 s; success: the arm moved and never hit the stop) or reach (6 s point-to-point "
       "move of both hubs to targets appended to the state and the observation; success over the "
       "final 1 s: hub errors, hub rates and tip accelerations small)",
       /*observation_convention=*/true},
      {"target1_range_deg", 25.0,
       "task reach: theta1* ~ U(-X, X) at random starts; grid36 spans +-X in 6 steps [deg]"},
      {"target2_range_deg", 50.0,
       "task reach: theta2* ~ U(-X, X) at random starts; grid36 spans +-X in 6 steps [deg], "
       "below the stop"},
      {"integrator", std::string("verlet"),
       "internal step on Bullet's forward dynamics: verlet -> velocity Verlet with a predicted "
       "velocity (second order, two articulated-body solves per step, no energy drift); "
       "semi_implicit_euler -> Bullet's own first-order step (undamped energy drifts 4.6 % over "
       "20 s at 20 mrad of vibration)"},
  };
}

// The spec for `options` (the state and observation sizes follow
// `segments` and `observe_deflection`).
EnvSpec MakeSpec(const Options& options) {
  EnvSpec spec;
  spec.id = "FlexArm-v0";
  spec.description =
      "Planar double-link flexible manipulator, horizontal, two current-driven hubs, tip "
      "accelerometers (source 002); task excite: excite it with bang-bang inputs without hitting "
      "the joint-2 stop; task reach: move both hubs to targets and leave the links quiet";
  spec.source =
      "source 002 rig (L37, L52); lumped rigid-finite-element chain M(q)qdd + C qd + K q + D qd = "
      "B tau - F - tau_stop (docs/design.md §4.4)";
  spec.dt = 0.01;
  spec.options = PlantOptions();
  // the task sets the default episode length, so it is read before the common options
  const bool reach = [&] {
    const auto it = options.find("task");
    if (it == options.end()) return false;
    const std::string* task = std::get_if<std::string>(&it->second);
    return task != nullptr && *task == "reach";
  }();
  for (OptionSpec& o : CommonOptionSpecs(reach ? kReachSteps : 900, 0.0004)) {
    spec.options.push_back(o);
  }
  const OptionReader reader(spec.id, spec.options, options);
  reader.GetChoice("task", {"excite", "reach"});
  const double segments = reader.GetNumberIn("segments", 2, 16);
  if (segments != std::floor(segments)) {
    throw InvalidArgument("option 'segments' of FlexArm-v0 must be a whole number in [2, 16]");
  }
  const int n = static_cast<int>(segments);
  const bool deflection = reader.GetFlag("observe_deflection");
  const bool estimate = reader.GetFlag("observe_estimate");
  const bool volt = reader.GetChoice("accel_units", {"mps2", "volt"}) == "volt";

  // state [q; qd]
  std::vector<std::string> q_names = {"theta1"};
  for (int j = 1; j <= n; ++j) q_names.push_back("phi" + std::to_string(j));
  q_names.push_back("theta2");
  for (int j = 1; j <= n; ++j) q_names.push_back("psi" + std::to_string(j));
  spec.state_names = q_names;
  for (const std::string& s : q_names) spec.state_names.push_back(s + "_dot");
  if (reach) spec.state_names.insert(spec.state_names.end(), {"theta1_target", "theta2_target"});
  spec.state_dim = static_cast<int>(spec.state_names.size());

  const std::string a_unit = volt ? "V" : "m/s^2";
  spec.observation_space.names = {"theta1", "theta1_dot", "theta2", "theta2_dot", "a1", "a2"};
  spec.observation_space.units = {"rad", "rad/s", "rad", "rad/s", a_unit, a_unit};
  if (deflection) {
    spec.observation_space.names.insert(spec.observation_space.names.end(), {"w1", "w2"});
    spec.observation_space.units.insert(spec.observation_space.units.end(), {"m", "m"});
  }
  if (estimate) {
    // task reach: the hub angles relative to the targets (the goal's error)
    for (int i = 0; i < 2 * (2 * n + 2); ++i) {
      const bool hub_angle = i == 0 || i == n + 1;
      spec.observation_space.names.push_back(spec.state_names[i] +
                                             (reach && hub_angle ? "_error_est" : "_est"));
      spec.observation_space.units.push_back(i < 2 * n + 2 ? "rad" : "rad/s");
    }
  }
  if (reach) {
    spec.observation_space.names.insert(spec.observation_space.names.end(),
                                        {"theta1_target", "theta2_target"});
    spec.observation_space.units.insert(spec.observation_space.units.end(), {"rad", "rad"});
  }
  const int n_obs = static_cast<int>(spec.observation_space.names.size());
  spec.observation_space.low = Eigen::VectorXd::Constant(n_obs, -kInf);
  spec.observation_space.high = Eigen::VectorXd::Constant(n_obs, kInf);
  spec.action_space.low = Eigen::Vector2d::Constant(-kVoltageLimit);
  spec.action_space.high = Eigen::Vector2d::Constant(kVoltageLimit);
  spec.action_space.names = {"u1", "u2"};
  spec.action_space.units = {"V", "V"};
  spec.tasks = {reach ? "reach" : "excite"};
  if (reach) {
    spec.description =
        "Planar double-link flexible manipulator, horizontal, two current-driven hubs, tip "
        "accelerometers; move both hubs to the targets in the observation and leave the links "
        "quiet (source 002 rig)";
  }
  return spec;
}

}  // namespace

FlexArmEnv::FlexArmEnv(const Options& options) : Env(MakeSpec(options), options) {
  // parameters (docs/design.md §4.4)
  const OptionReader& o = this->options();
  FlexArmParams p;
  p.segments = static_cast<int>(o.GetNumber("segments"));
  p.length1 = o.GetNumberIn("link1_length", 1e-3, 1e2);
  p.length2 = o.GetNumberIn("link2_length", 1e-3, 1e2);
  const double width = o.GetNumberIn("link_width", 1e-5, 10);
  const double e = o.GetNumberIn("youngs_modulus", 1e3, 1e13);
  const double rho = o.GetNumberIn("density", 1, 1e5);
  const double h1 = o.GetNumberIn("link1_thickness", 1e-5, 1);
  const double h2 = o.GetNumberIn("link2_thickness", 1e-5, 1);
  p.mass_per_length1 = rho * width * h1;
  p.mass_per_length2 = rho * width * h2;
  p.bending_stiffness1 = e * width * h1 * h1 * h1 / 12;
  p.bending_stiffness2 = e * width * h2 * h2 * h2 / 12;
  p.hub1_inertia = o.GetNumberIn("hub1_inertia", 1e-9, 1e3);
  p.motor2_mass = o.GetNumberIn("motor2_mass", 0, 1e3);
  p.motor2_inertia = o.GetNumberIn("motor2_inertia", 0, 1e3);
  p.hub2_inertia = o.GetNumberIn("hub2_inertia", 1e-9, 1e3);
  p.tip1_mass = p.tip2_mass = o.GetNumberIn("accel_mass", 0, 1e3);
  p.tip2_mass += o.GetNumberIn("payload_mass", 0, 1);
  p.friction1 = o.GetNumberIn("hub1_friction", 0, 1e3);
  p.friction2 = o.GetNumberIn("hub2_friction", 0, 1e3);
  p.coulomb1 = o.GetNumberIn("hub1_coulomb", 0, 1e3);
  p.coulomb2 = o.GetNumberIn("hub2_coulomb", 0, 1e3);
  const double zeta = o.GetNumberIn("damping_ratio", 0, 10);
  const double fd = o.GetNumberIn("damping_frequency_hz", 1e-3, 1e6);
  p.damping_beta = 2 * zeta / (2 * M_PI * fd);
  p.stop_angle = o.GetNumberIn("stop_deg", 1, 180) * M_PI / 180;
  p.stop_stiffness = o.GetNumberIn("stop_stiffness", 0, 1e9);
  p.stop_damping = o.GetNumberIn("stop_damping", 0, 1e9);
  torque_constants_ << o.GetNumberIn("torque_constant1", 0, 1e3),
      o.GetNumberIn("torque_constant2", 0, 1e3);
  const double cpr = o.GetNumberIn("encoder_cpr", 0, 1e9);
  encoder_step_ = cpr > 0 ? 2 * M_PI / cpr : 0.0;
  accel_noise_std_ = o.GetNumberIn("accel_noise_std", 0, 1e6);
  accel_scale_ = o.GetChoice("accel_units", {"mps2", "volt"}) == "volt" ? kVoltPerMps2 : 1.0;
  observe_deflection_ = o.GetFlag("observe_deflection");
  const bool verlet = o.GetChoice("integrator", {"verlet", "semi_implicit_euler"}) == "verlet";
  reach_ = o.GetChoice("task", {"excite", "reach"}) == "reach";
  target_range_ << o.GetNumberIn("target1_range_deg", 0, 180) * kDeg,
      o.GetNumberIn("target2_range_deg", 0, o.GetNumber("stop_deg")) * kDeg;
  model_ = std::make_unique<FlexArmModel>(p);
  n_ = p.dofs();
  set_success_window_steps(reach_ ? std::min(kReachWindowSteps, spec().max_episode_steps)
                                  : spec().max_episode_steps);
  tip_accelerations_.setZero(2, success_window_steps());

  // explicit springs: the stiffest mode must satisfy omega_max h <= 1 with
  // Verlet (stable to 2, and with modal damping ratios up to 1 at 1: see
  // envs/common/multibody_stepper.h), <= 0.5 with semi-implicit Euler
  const double omega_max = model_->MaxAngularFrequency();
  const double limit = verlet ? 1.0 : 0.5;
  if (omega_max * physics_dt() > limit) {
    std::ostringstream msg;
    msg << "FlexArm-v0: physics_dt = " << physics_dt() << " s is too long for the stiffest "
        << "mode omega_max = " << omega_max << " rad/s (segments = " << p.segments
        << "): explicit springs need omega_max * physics_dt <= " << limit << " with integrator "
        << (verlet ? "verlet" : "semi_implicit_euler") << ", so the largest allowed step is "
        << limit / omega_max << " s (and it must divide dt = 0.01 s)";
    throw InvalidArgument(msg.str());
  }

  world_ = MakeFlexArmWorld(*model_);
  stepper_ = std::make_unique<MultibodyStepper>(
      world_.get(), n_, verlet ? MultibodyScheme::kVerlet : MultibodyScheme::kSemiImplicitEuler);
  q_ = qd_ = qdd_ = Eigen::VectorXd::Zero(n_);

  if (o.GetFlag("observe_estimate")) {
    // the filter flex-lqg runs, at its theta2 = 0 design (docs/decisions.md
    // "FlexArm imitation: the observer in the observation")
    FlexArmSampledModel sampled = SampleFlexArm(*model_, torque_constants_, 0.0, spec().dt);
    Eigen::MatrixXd gain = FlexArmKalmanGain(
        sampled.Ad, sampled.Bd, sampled.C,
        FlexArmMeasurementCovariance(encoder_step_, accel_noise_std_), kObserverInputNoise);
    observer_ = std::make_unique<FlexArmObserver>(std::move(sampled), std::move(gain));
  }
}

void FlexArmEnv::SetPlantState(const Eigen::Ref<const Eigen::VectorXd>& state) {
  q_ = state.head(n_);
  qd_ = state.segment(n_, n_);
  if (reach_) targets_ = state.tail<2>();
  world_->SetJointState(q_, qd_);
  // the accelerometers read the unforced acceleration until the first step
  qdd_ = model_->Acceleration(q_, qd_, Eigen::Vector2d::Zero());
  stop_hit_ = std::abs(q_[params().theta2_index()]) > params().stop_angle;
  tip_count_ = tip_next_ = 0;
  observer_started_ = false;
}

void FlexArmEnv::AdvancePlant(const Eigen::Ref<const Eigen::VectorXd>& action) {
  const double h = physics_dt();
  applied_action_ = action.head<2>();
  const Eigen::Vector2d tau = torque_constants_.cwiseProduct(action.head<2>());
  const int i2 = params().theta2_index();
  // springs, dampers, friction, stop and drives as joint torques at every
  // solve of the step (envs/common/multibody_stepper.h)
  const JointTorqueFunction torques = [&](const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                                          Eigen::VectorXd* joint_torques) {
    *joint_torques = model_->AppliedForces(q, qd, tau);
  };
  for (int s = 0; s < substeps(); ++s) {
    stepper_->Step(torques, h);
    world_->GetJointState(q_, qd_);
    stop_hit_ = stop_hit_ || std::abs(q_[i2]) > params().stop_angle;
  }
  qdd_ = stepper_->last_acceleration();
  // the true tip accelerations of the success window (task reach)
  tip_accelerations_.col(tip_next_) =
      FlexArmTipAccelerations(params(), model_->chain(), q_, qd_, qdd_);
  tip_next_ = (tip_next_ + 1) % tip_accelerations_.cols();
  tip_count_ = std::min<int>(tip_count_ + 1, tip_accelerations_.cols());
}

Eigen::Vector2d FlexArmEnv::FinalTipAccelerationRms(int steps) const {
  const int k = std::min(steps, tip_count_);
  if (k == 0) return Eigen::Vector2d::Zero();
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  const int cols = static_cast<int>(tip_accelerations_.cols());
  for (int i = 1; i <= k; ++i) {
    sum += tip_accelerations_.col((tip_next_ - i + cols) % cols).cwiseAbs2();
  }
  return (sum / k).cwiseSqrt();
}

void FlexArmEnv::ReadPlantState(Eigen::Ref<Eigen::VectorXd> state) const {
  Eigen::VectorXd q(n_), qd(n_);
  world_->GetJointState(q, qd);
  state.head(n_) = q;
  state.segment(n_, n_) = qd;
  if (reach_) state.tail<2>() = targets_;
}

void FlexArmEnv::Observe(const Eigen::Ref<const Eigen::VectorXd>& state,
                         Eigen::Ref<Eigen::VectorXd> obs) const {
  const FlexArmParams& p = params();
  const int i1 = p.theta1_index(), i2 = p.theta2_index();
  auto encoder = [&](double angle) {
    return encoder_step_ > 0 ? encoder_step_ * std::round(angle / encoder_step_) : angle;
  };
  const Eigen::VectorXd q = state.head(n_), qd = state.segment(n_, n_);
  obs[0] = encoder(q[i1]);
  obs[1] = qd[i1];
  obs[2] = encoder(q[i2]);
  obs[3] = qd[i2];
  const Eigen::Vector2d a = FlexArmTipAccelerations(p, model_->chain(), q, qd, qdd_);
  for (int k = 0; k < 2; ++k) {
    const double noise = accel_noise_std_ > 0 ? accel_noise_std_ * accel_rng_.Normal() : 0.0;
    obs[4 + k] = accel_scale_ * (a[k] + noise);
  }
  if (observe_deflection_) obs.segment<2>(6) = FlexArmTipDeflections(p, model_->chain(), q);
  if (reach_) obs.tail<2>() = state.tail<2>();
}

void FlexArmEnv::PostprocessObservation(Eigen::Ref<Eigen::VectorXd> obs) const {
  if (reach_) obs.tail<2>() = targets_;  // the command is known exactly
}

void FlexArmEnv::FinishObservation(Eigen::Ref<Eigen::VectorXd> obs) {
  if (observer_ == nullptr) return;
  // the measurements as the noise left them, the accelerations in m/s^2
  const Eigen::Vector4d y(obs[0], obs[2], obs[4] / accel_scale_, obs[5] / accel_scale_);
  if (observer_started_) {
    observer_->Update(y, applied_action_);
  } else {
    observer_->Start(y);
    observer_started_ = true;
  }
  auto estimate = obs.segment(observe_deflection_ ? 8 : 6, 2 * n_);
  estimate = observer_->estimate();
  if (reach_) {
    estimate[params().theta1_index()] -= targets_[0];
    estimate[params().theta2_index()] -= targets_[1];
  }
}

double FlexArmEnv::Reward(const Eigen::Ref<const Eigen::VectorXd>& state,
                          const Eigen::Ref<const Eigen::VectorXd>& /*action*/) const {
  return -std::max(0.0, std::abs(state[params().theta2_index()]) - params().stop_angle);
}

bool FlexArmEnv::IsSuccess(const Eigen::Ref<const Eigen::MatrixXd>& window) const {
  if (window.rows() == 0 || stop_hit_) return false;
  if (reach_) return IsReachSuccess(window);
  const int i1 = n_ + params().theta1_index(), i2 = n_ + params().theta2_index();
  const double peak =
      std::max(window.col(i1).cwiseAbs().maxCoeff(), window.col(i2).cwiseAbs().maxCoeff());
  return peak >= kExcitedRate;
}

bool FlexArmEnv::IsReachSuccess(const Eigen::Ref<const Eigen::MatrixXd>& window) const {
  const int rows = static_cast<int>(window.rows());
  const int hubs[2] = {params().theta1_index(), params().theta2_index()};
  const Eigen::Vector2d accel_rms = FinalTipAccelerationRms(rows);
  for (int k = 0; k < 2; ++k) {
    const Eigen::ArrayXd e = (window.col(hubs[k]) - window.col(2 * n_ + k)).array();
    const double mean = e.mean();
    const double std = std::sqrt((e - mean).square().mean());
    const double rate_rms = std::sqrt(window.col(n_ + hubs[k]).array().square().mean());
    if (std::abs(mean) > kReachErrorDeg * kDeg || std > kReachStdDeg * kDeg ||
        rate_rms > kReachRateDegS * kDeg || accel_rms[k] > kReachAccelRms) {
      return false;
    }
  }
  return true;
}

Eigen::VectorXd FlexArmEnv::SampleInitialState(Rng* rng) const {
  if (reach_) {
    Eigen::VectorXd s = Eigen::VectorXd::Zero(2 * n_ + 2);
    s[2 * n_] = rng->Uniform(-target_range_[0], target_range_[0]);
    s[2 * n_ + 1] = rng->Uniform(-target_range_[1], target_range_[1]);
    return s;
  }
  Eigen::VectorXd s = Eigen::VectorXd::Zero(2 * n_);
  s[params().theta1_index()] = rng->Uniform(-M_PI, M_PI);
  s[params().theta2_index()] = rng->Uniform(-20, 20) * M_PI / 180;
  return s;
}

void FlexArmEnv::OnEpisodeStart(Rng* task_rng) { accel_rng_ = Rng(task_rng->NextU64()); }

Eigen::VectorXd FlexArmEnv::FixedInitialState() const {
  if (!reach_) return Eigen::VectorXd::Zero(2 * n_);
  Eigen::VectorXd s = Eigen::VectorXd::Zero(2 * n_ + 2);
  s[2 * n_] = kFixedTarget1Deg * kDeg;
  s[2 * n_ + 1] = kFixedTarget2Deg * kDeg;
  return s;
}

std::vector<Eigen::VectorXd> FlexArmEnv::ExecutionGrid() const {
  std::vector<Eigen::VectorXd> grid;
  if (reach_) {
    // 6 x 6 targets at +-1/6, +-3/6, +-5/6 of each range's span, from rest at 0
    for (int i = 0; i < 6; ++i) {
      for (int j = 0; j < 6; ++j) {
        Eigen::VectorXd s = Eigen::VectorXd::Zero(2 * n_ + 2);
        s[2 * n_] = (2 * i - 5) / 5.0 * target_range_[0];
        s[2 * n_ + 1] = (2 * j - 5) / 5.0 * target_range_[1];
        grid.push_back(s);
      }
    }
    return grid;
  }
  for (int k = 0; k < 36; ++k) {
    Eigen::VectorXd s = FixedInitialState();
    s[params().theta1_index()] = k * M_PI / 18;
    grid.push_back(s);
  }
  return grid;
}

std::unique_ptr<BulletWorld> MakeFlexArmWorld(const FlexArmModel& model) {
  const std::vector<PlanarBody>& chain = model.chain();
  const int n = static_cast<int>(chain.size());
  auto body = std::make_unique<btMultiBody>(n, 0.0, btVector3(0, 0, 0), true, false);
  body->setBaseWorldTransform(btTransform::getIdentity());
  for (int i = 0; i < n; ++i) {
    const PlanarBody& b = chain[i];
    const double parent_com = i == 0 ? 0.0 : chain[i - 1].com;
    // a planar body: only the z inertia acts; x, y get the same positive value
    const double inertia = std::max(b.inertia, 1e-12);
    body->setupRevolute(i, std::max(b.mass, 1e-9), btVector3(inertia, inertia, inertia), i - 1,
                        btQuaternion::getIdentity(), btVector3(0, 0, 1),
                        btVector3(b.joint_offset - parent_com, 0, 0), btVector3(b.com, 0, 0), true);
  }
  body->finalizeMultiDof();
  auto world = std::make_unique<BulletWorld>(0.0);
  world->AddMultiBody(std::move(body));
  return world;
}

std::unique_ptr<Env> MakeFlexArm(const Options& options) {
  return std::make_unique<FlexArmEnv>(options);
}

}  // namespace demogym
