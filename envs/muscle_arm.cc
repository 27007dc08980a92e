#include "envs/muscle_arm.h"

#include <BulletDynamics/Featherstone/btMultiBody.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/status.h"

namespace demogym {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kDeg = M_PI / 180.0;
const char kId[] = "MuscleArmReach-v0";

EnvSpec MakeSpec() {
  EnvSpec spec;
  spec.id = kId;
  spec.description =
      "antagonistic pneumatic-muscle arm in a horizontal plane: reach and hold a target angle "
      "with one PWM valve input u in [-1, 1] (source 003)";
  spec.source =
      "source 003 2.1.2, 3.5 (PMA model with PWM); Tondu-Lopez force, ISO 6358 valves, "
      "polytropic chambers (docs/design.md §4.3)";
  spec.dt = 0.1;
  spec.state_dim = 5;
  spec.state_names = {"theta", "theta_dot", "p1", "p2", "theta_ref"};
  spec.observation_space.low = Eigen::VectorXd::Constant(5, -kInf);
  spec.observation_space.high = Eigen::VectorXd::Constant(5, kInf);
  spec.observation_space.names = spec.state_names;
  spec.observation_space.units = {"rad", "rad/s", "bar", "bar", "rad"};
  spec.action_space.low = Eigen::VectorXd::Constant(1, -1.0);
  spec.action_space.high = Eigen::VectorXd::Constant(1, 1.0);
  spec.action_space.names = {"u"};
  spec.action_space.units = {"1"};
  spec.tasks = {"reach-hold"};
  spec.options = {
      {"pulley_radius", 0.02, "pulley radius r [m] (docs/design.md §4.3)"},
      {"muscle_length", 0.25, "muscle rest length l0 [m] (FESTO MAS-20-like, docs/design.md §4.3)"},
      {"muscle_radius", 0.01,
       "muscle rest radius r0 [m] (MAS-20: 20 mm bore, docs/design.md §4.3)"},
      {"braid_angle_deg", 25.0,
       "braid angle alpha0 at rest [deg] (docs/design.md §4.3), below 54.7"},
      {"end_effect", 1.45, "Tondu-Lopez end-effect correction k (docs/design.md §4.3)"},
      {"pre_contraction", 0.1,
       "contraction eps0 of both muscles at theta = 0 (docs/design.md §4.3)"},
      {"dead_volume", 1e-5,
       "dead volume V_dead of fittings and tubing per muscle [m^3] (ours: 10 cm^3)"},
      {"arm_inertia", 0.1, "arm inertia J about the joint [kg m^2] (calibrated, see muscle_arm.h)"},
      {"arm_friction", 10.0, "viscous joint friction b [N m s/rad] (calibrated, see muscle_arm.h)"},
      {"sonic_conductance", 1.0,
       "valve sonic conductance C [dm^3/(s bar)] (ISO 6358, docs/design.md §4.3)"},
      {"critical_ratio", 0.3, "valve critical pressure ratio b (ISO 6358, docs/design.md §4.3)"},
      {"laminar_ratio", 0.999,
       "pressure ratio above which the valve flow is laminar (linear; ISO 6358-3, Simscape)"},
      {"supply_pressure_kpa", 600.0, "supply pressure [kPa gauge] (docs/design.md §4.3)"},
      {"atmosphere_kpa", 101.3,
       "atmospheric (exhaust) pressure [kPa absolute] (docs/design.md §4.3)"},
      {"polytropic_n", 1.2, "polytropic exponent n of the chamber ODE (docs/design.md §4.3)"},
      {"gas_constant", 287.0, "specific gas constant of air R [J/(kg K)] (docs/design.md §4.3)"},
      {"temperature", 293.0, "supply and flow temperature T [K] (docs/design.md §4.3)"},
      {"initial_pressure_bar", 3.0,
       "pressure of both muscles at the start [bar gauge] (ours: half the supply)"},
      {"pwm_period", 0.1,
       "PWM period [s] (source 003: = dt); divides dt, a whole multiple of physics_dt"},
      {"target_range_deg", 50.0,
       "random targets theta_ref ~ U(-X, X) [deg] (docs/design.md §8.1: 50)"},
      {"fixed_target_deg", 30.0, "theta_ref of the fixed start (init mode fixed) [deg]"},
      {"success_window_s", 2.0,
       "success is judged over this final window [s] (docs/design.md §4.3)"},
      {"success_tolerance_deg", 1.0,
       "success bound on |mean(theta - theta_ref)| and std(theta - theta_ref) [deg] "
       "(docs/design.md §4.3)"},
  };
  for (OptionSpec& o : CommonOptionSpecs(100, 0.001)) spec.options.push_back(o);
  return spec;
}

}  // namespace

MuscleArmEnv::MuscleArmEnv(const Options& options) : Env(MakeSpec(), options) {
  // parameters (docs/design.md §4.3 defaults; ranges keep the model physical)
  const OptionReader& o = this->options();
  MuscleParams& m = params_.pneumatic.muscle;
  ValveParams& v = params_.pneumatic.valve;
  GasParams& g = params_.pneumatic.gas;
  params_.pulley_radius = o.GetNumberIn("pulley_radius", 1e-4, 1.0);
  m.rest_length = o.GetNumberIn("muscle_length", 1e-3, 10.0);
  m.rest_radius = o.GetNumberIn("muscle_radius", 1e-4, 1.0);
  m.braid_angle = o.GetNumberIn("braid_angle_deg", 1.0, 54.0) * kDeg;
  m.end_effect = o.GetNumberIn("end_effect", 0.0, 10.0);
  m.dead_volume = o.GetNumberIn("dead_volume", 0.0, 1.0);
  const double eps_max = m.max_contraction();
  params_.pre_contraction = o.GetNumberIn("pre_contraction", 0.0, 1.0);
  if (!(params_.pre_contraction < eps_max)) {
    throw InvalidArgument("option 'pre_contraction' of " + std::string(kId) +
                          " must lie in [0, eps_max) = [0, " + std::to_string(eps_max) +
                          ") for the braid angle and end effect given, got " +
                          std::to_string(params_.pre_contraction));
  }
  params_.inertia = o.GetNumberIn("arm_inertia", 1e-6, 1e6);
  params_.friction = o.GetNumberIn("arm_friction", 0.0, 1e6);
  v.sonic_conductance = o.GetNumberIn("sonic_conductance", 1e-6, 1e3) * 1e-3 / kBar;
  v.critical_ratio = o.GetNumberIn("critical_ratio", 0.0, 0.99);
  v.laminar_ratio = o.GetNumberIn("laminar_ratio", 0.9, 0.999999);
  if (!(v.laminar_ratio > v.critical_ratio)) {
    throw InvalidArgument("option 'laminar_ratio' of " + std::string(kId) +
                          " must exceed 'critical_ratio'");
  }
  g.supply_gauge = o.GetNumberIn("supply_pressure_kpa", 1.0, 1e4) * 1e3;
  g.atmosphere = o.GetNumberIn("atmosphere_kpa", 1.0, 1e4) * 1e3;
  g.polytropic_n = o.GetNumberIn("polytropic_n", 1.0, 1.4);
  g.gas_constant = o.GetNumberIn("gas_constant", 1.0, 1e5);
  g.temperature = o.GetNumberIn("temperature", 1.0, 1e4);
  initial_pressure_bar_ =
      o.GetNumberIn("initial_pressure_bar", 0.0, o.GetNumber("supply_pressure_kpa") / 100.0);
  target_range_ = o.GetNumberIn("target_range_deg", 0.0, params_.theta_max() / kDeg) * kDeg;
  fixed_target_ =
      o.GetNumberIn("fixed_target_deg", -params_.theta_max() / kDeg, params_.theta_max() / kDeg) *
      kDeg;
  success_tolerance_ = o.GetNumberIn("success_tolerance_deg", 0.0, 360.0) * kDeg;

  // pwm period: divides dt, whole internal steps
  const double dt = spec().dt;
  pwm_period_ = o.GetNumberIn("pwm_period", physics_dt(), dt);
  const double per_dt = dt / pwm_period_, per_step = pwm_period_ / physics_dt();
  if (std::abs(per_dt - std::round(per_dt)) > 1e-9 * per_dt ||
      std::abs(per_step - std::round(per_step)) > 1e-9 * per_step) {
    throw InvalidArgument(
        "option 'pwm_period' = " + std::to_string(pwm_period_) + " of " + std::string(kId) +
        " must divide dt = " + std::to_string(dt) +
        " and be a whole multiple of physics_dt = " + std::to_string(physics_dt()));
  }
  set_success_window_steps(
      static_cast<int>(std::lround(o.GetNumberIn("success_window_s", dt, 1e6) / dt)));

  // bullet model: one link about +z through its centre of mass, inertia J
  const double j = params_.inertia;
  auto body = std::make_unique<btMultiBody>(1, 0.0, btVector3(0, 0, 0), true, false);
  body->setBaseWorldTransform(btTransform::getIdentity());
  body->setupRevolute(0, 1.0, btVector3(j, j, j), -1, btQuaternion::getIdentity(),
                      btVector3(0, 0, 1), btVector3(0, 0, 0), btVector3(0, 0, 0), true);
  body->finalizeMultiDof();
  world_ = std::make_unique<BulletWorld>(9.81);
  world_->AddMultiBody(std::move(body));
  q_ = Eigen::VectorXd::Zero(1);
  qdot_ = Eigen::VectorXd::Zero(1);
  tau_ = Eigen::VectorXd::Zero(1);
}

void MuscleArmEnv::SetPlantState(const Eigen::Ref<const Eigen::VectorXd>& state) {
  // validate before touching the plant
  const double theta_max = params_.theta_max();
  if (std::abs(state[0]) > theta_max) {
    throw InvalidArgument(std::string(kId) + " start angle theta = " + std::to_string(state[0]) +
                          " rad is beyond the joint stops +-" + std::to_string(theta_max) + " rad");
  }
  const GasParams& g = params_.pneumatic.gas;
  for (int i : {2, 3}) {
    if (!(state[i] * kBar + g.atmosphere > 0.0)) {
      throw InvalidArgument(std::string(kId) + " start pressure p" + std::to_string(i - 1) + " = " +
                            std::to_string(state[i]) + " bar gauge is at or below vacuum (" +
                            std::to_string(-g.atmosphere / kBar) + " bar gauge)");
    }
  }
  // joint, chambers (mass from the ideal gas law at T), target
  q_[0] = state[0];
  qdot_[0] = state[1];
  world_->SetJointState(q_, qdot_);
  const MuscleParams& m = params_.pneumatic.muscle;
  const double eps[2] = {params_.contraction1(state[0]), params_.contraction2(state[0])};
  for (int i = 0; i < 2; ++i) {
    chambers_[i].p = state[2 + i] * kBar + g.atmosphere;
    chambers_[i].m = chambers_[i].p * MuscleVolume(m, eps[i]) / (g.gas_constant * g.temperature);
    mass_in_[i] = inlet_open_[i] = exhaust_open_[i] = 0.0;
  }
  theta_ref_ = state[4];
}

void MuscleArmEnv::FlowChambers(double theta, ValveCommand v1, ValveCommand v2, double h) {
  const MuscleParams& m = params_.pneumatic.muscle;
  const double volume[2] = {MuscleVolume(m, params_.contraction1(theta)),
                            MuscleVolume(m, params_.contraction2(theta))};
  const ValveCommand* v[2] = {&v1, &v2};
  for (int i = 0; i < 2; ++i) {
    mass_in_[i] += ChamberRk4Step(params_.pneumatic, volume[i], 0.0, *v[i], h, &chambers_[i]);
    if (v[i]->inlet) inlet_open_[i] += h;
    if (v[i]->exhaust) exhaust_open_[i] += h;
  }
}

void MuscleArmEnv::AdvancePlant(const Eigen::Ref<const Eigen::VectorXd>& action) {
  const double h = physics_dt(), u = action[0];
  const double theta_max = params_.theta_max();
  const MuscleParams& m = params_.pneumatic.muscle;
  ValveCommand open1, open2;
  PwmValves(u, &open1, &open2);
  const ValveCommand closed;
  for (int i = 0; i < substeps(); ++i) {
    // joint: muscle torque and friction at the step's start
    world_->GetJointState(q_, qdot_);
    const double theta = q_[0], theta_dot = qdot_[0];
    tau_[0] =
        params_.MuscleTorque(theta, chambers_[0].p, chambers_[1].p) - params_.friction * theta_dot;
    world_->Step(tau_, h);

    // plastic joint stops where a muscle reaches eps_max
    world_->GetJointState(q_, qdot_);
    if (q_[0] > theta_max || q_[0] < -theta_max) {
      q_[0] = std::clamp(q_[0], -theta_max, theta_max);
      qdot_[0] = q_[0] > 0 ? std::min(qdot_[0], 0.0) : std::max(qdot_[0], 0.0);
      world_->SetJointState(q_, qdot_);
    }

    // chambers over the same step: flow at the step's volume, valves open for
    // the PWM's part, then closed; then the polytropic change to the new volume
    const double open = std::min(h, PwmOpenTime(u, pwm_period_, i * h, (i + 1) * h));
    if (open > 0.0) FlowChambers(theta, open1, open2, open);
    if (h - open > 0.0) FlowChambers(theta, closed, closed, h - open);
    ChamberVolumeChange(params_.pneumatic, MuscleVolume(m, params_.contraction1(theta)),
                        MuscleVolume(m, params_.contraction1(q_[0])), &chambers_[0]);
    ChamberVolumeChange(params_.pneumatic, MuscleVolume(m, params_.contraction2(theta)),
                        MuscleVolume(m, params_.contraction2(q_[0])), &chambers_[1]);
  }
}

void MuscleArmEnv::ReadPlantState(Eigen::Ref<Eigen::VectorXd> state) const {
  Eigen::VectorXd q(1), qdot(1);
  world_->GetJointState(q, qdot);
  const double pa = params_.pneumatic.gas.atmosphere;
  state << q[0], qdot[0], (chambers_[0].p - pa) / kBar, (chambers_[1].p - pa) / kBar, theta_ref_;
}

void MuscleArmEnv::Observe(const Eigen::Ref<const Eigen::VectorXd>& state,
                           Eigen::Ref<Eigen::VectorXd> obs) const {
  obs = state;
}

void MuscleArmEnv::PostprocessObservation(Eigen::Ref<Eigen::VectorXd> obs) const {
  obs[4] = theta_ref_;  // the command is known exactly
}

double MuscleArmEnv::Reward(const Eigen::Ref<const Eigen::VectorXd>& state,
                            const Eigen::Ref<const Eigen::VectorXd>& /*action*/) const {
  const double e = state[0] - state[4];
  return -e * e;
}

bool MuscleArmEnv::IsSuccess(const Eigen::Ref<const Eigen::MatrixXd>& window) const {
  if (window.rows() == 0) return false;
  const Eigen::VectorXd e = window.col(0) - window.col(4);
  const double mean = e.mean();
  const double var = (e.array() - mean).square().mean();
  return std::abs(mean) <= success_tolerance_ && std::sqrt(var) <= success_tolerance_;
}

Eigen::VectorXd MuscleArmEnv::SampleInitialState(Rng* rng) const {
  Eigen::VectorXd s = FixedInitialState();
  s[4] = rng->Uniform(-target_range_, target_range_);
  return s;
}

Eigen::VectorXd MuscleArmEnv::FixedInitialState() const {
  Eigen::VectorXd s(5);
  s << 0.0, 0.0, initial_pressure_bar_, initial_pressure_bar_, fixed_target_;
  return s;
}

std::vector<Eigen::VectorXd> MuscleArmEnv::ExecutionGrid() const {
  std::vector<Eigen::VectorXd> grid;
  Eigen::VectorXd s = FixedInitialState();
  for (int k = 0; k < 36; ++k) {
    s[4] = (-50.0 + 100.0 * k / 35.0) * kDeg;
    grid.push_back(s);
  }
  return grid;
}

std::unique_ptr<Env> MakeMuscleArmReach(const Options& options) {
  return std::make_unique<MuscleArmEnv>(options);
}

}  // namespace demogym
