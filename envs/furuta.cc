#include "envs/furuta.h"

#include <BulletDynamics/Featherstone/btMultiBody.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/angles.h"
#include "core/status.h"

namespace demogym {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// default motor torque limit [N m] (see furuta.h)
constexpr double kDefaultTorqueLimit = 0.3;

EnvSpec MakeSpec() {
  EnvSpec spec;
  spec.id = "FurutaSwingUp-v0";
  spec.description =
      "Furuta (rotary inverted) pendulum: swing the pendulum up from any angle with the arm "
      "motor and balance it upright, any arm angle (source 000)";
  spec.source =
      "source 000 eqs. (2)-(25) and Table 1; EOM re-derived from the Lagrangian (docs/design.md "
      "§4.2)";
  spec.dt = 0.02;
  spec.state_dim = 4;
  spec.state_names = {"alpha", "alpha_dot", "beta", "beta_dot"};
  spec.observation_space.low = Eigen::Vector4d(-kInf, -kInf, -M_PI, -kInf);
  spec.observation_space.high = Eigen::Vector4d(kInf, kInf, M_PI, kInf);
  spec.observation_space.names = spec.state_names;
  spec.observation_space.units = {"rad", "rad/s", "rad", "rad/s"};
  spec.action_space.low = Eigen::VectorXd::Constant(1, -kDefaultTorqueLimit);
  spec.action_space.high = Eigen::VectorXd::Constant(1, kDefaultTorqueLimit);
  spec.action_space.names = {"torque"};
  spec.action_space.units = {"N m"};
  spec.tasks = {"swing-up-balance"};
  spec.options = {
      {"motor_inertia", 6.75e-6, "motor-encoder inertia J_me [kg m^2] (source 000 Table 1)"},
      {"arm_mass", 0.27, "arm mass m_l1 [kg], uniform rod about its end (Table 1)"},
      {"arm_length", 0.205, "arm length l1 [m] (Table 1)"},
      {"pendulum_mass", 0.09, "pendulum rod mass m_l2 [kg], uniform rod (Table 1)"},
      {"pendulum_length", 0.208, "pendulum length l2 [m] (Table 1)"},
      {"tip_mass", 0.05, "point mass M at the pendulum tip [kg] (Table 1)"},
      {"gravity", 9.81, "gravitational acceleration g [m/s^2] (Table 1)"},
      {"arm_friction", 0.003, "arm viscous friction b1 [N m s/rad] (Table 1)"},
      {"pendulum_friction", 0.00088, "pendulum viscous friction b2 [N m s/rad] (Table 1)"},
      {"T_max", kDefaultTorqueLimit,
       "motor torque limit [N m], > 0; actions are clipped to +-T_max. Default 0.3: the "
       "furuta-energy-lqr swing-up meets grid36 >= 35/36 from 0.275 up (0.3 with margin), "
       "3.9x the seed motor's 77.1 mN m continuous rating (too weak for the swing-up)"},
      {"start_velocity_std", 0.1,
       "std [rad/s] of alphadot0 and betadot0 in the random start [0, r1, U(-pi, pi), r2]"},
      {"success_window_s", 5.0, "success is judged over this final window [s]"},
      {"integrator", std::string("heun"),
       "internal step: heun -> Heun's second-order method with Bullet's forward dynamics "
       "(two articulated-body solves per step); semi_implicit_euler -> Bullet's own "
       "first-order step (drifts 13 % in energy over 10 s at 1 ms, see furuta.h)"},
  };
  for (OptionSpec& o : CommonOptionSpecs(1000, 0.001)) spec.options.push_back(o);
  return spec;
}

}  // namespace

FurutaEnv::FurutaEnv(const Options& options) : Env(MakeSpec(), options) {
  // parameters
  const OptionReader& o = this->options();
  params_.motor_inertia = o.GetNumberIn("motor_inertia", 0, 1e3);
  params_.arm_mass = o.GetNumberIn("arm_mass", 1e-6, 1e3);
  params_.arm_length = o.GetNumberIn("arm_length", 1e-4, 1e2);
  params_.pendulum_mass = o.GetNumberIn("pendulum_mass", 1e-6, 1e3);
  params_.pendulum_length = o.GetNumberIn("pendulum_length", 1e-4, 1e2);
  params_.tip_mass = o.GetNumberIn("tip_mass", 0, 1e3);
  params_.gravity = o.GetNumberIn("gravity", 0, 1e3);
  params_.arm_friction = o.GetNumberIn("arm_friction", 0, 1e3);
  params_.pendulum_friction = o.GetNumberIn("pendulum_friction", 0, 1e3);
  torque_limit_ = o.GetNumber("T_max");
  if (!(torque_limit_ > 0 && torque_limit_ <= 1e6)) {
    throw InvalidArgument(
        "option 'T_max' of FurutaSwingUp-v0 must be a positive torque limit in "
        "(0, 1e6] N m (default 0.3), got " +
        FormatOptionValue(torque_limit_));
  }
  start_velocity_std_ = o.GetNumberIn("start_velocity_std", 0, 1e3);
  const bool heun = o.GetChoice("integrator", {"heun", "semi_implicit_euler"}) == "heun";

  // spaces follow the options
  EnvSpec& s = mutable_spec();
  s.action_space.low[0] = -torque_limit_;
  s.action_space.high[0] = torque_limit_;
  set_success_window_steps(
      static_cast<int>(std::lround(o.GetNumberIn("success_window_s", 0.02, 1e6) / s.dt)));

  // bullet model (see the header): arm about +z, pendulum about the arm's +x
  const double l1 = params_.arm_length, l2 = params_.pendulum_length;
  const double m1 = params_.arm_mass, m2 = params_.pendulum_mass, tip = params_.tip_mass;
  const double mp = m2 + tip;
  const double lc = (0.5 * m2 * l2 + tip * l2) / mp;
  const double i_perp = params_.b() - mp * lc * lc;
  const double arm_com = m1 * l1 * l1 / 12.0;
  const double eps = 1e-3 * std::min(i_perp, arm_com);
  auto body = std::make_unique<btMultiBody>(2, 0.0, btVector3(0, 0, 0), true, false);
  body->setBaseWorldTransform(btTransform::getIdentity());
  body->setupRevolute(0, m1,
                      btVector3(1e-3 * arm_com, arm_com, arm_com + params_.motor_inertia - eps), -1,
                      btQuaternion::getIdentity(), btVector3(0, 0, 1), btVector3(0, 0, 0),
                      btVector3(0.5 * l1, 0, 0), true);
  body->setupRevolute(1, mp, btVector3(i_perp, i_perp + eps, eps), 0, btQuaternion::getIdentity(),
                      btVector3(1, 0, 0), btVector3(0.5 * l1, 0, 0), btVector3(0, 0, lc), true);
  body->finalizeMultiDof();
  world_ = std::make_unique<BulletWorld>(params_.gravity);
  world_->AddMultiBody(std::move(body));
  stepper_ = std::make_unique<MultibodyStepper>(
      world_.get(), 2, heun ? MultibodyScheme::kHeun : MultibodyScheme::kSemiImplicitEuler);
}

void FurutaEnv::SetPlantState(const Eigen::Ref<const Eigen::VectorXd>& state) {
  world_->SetInterleavedJointState(state);
}

void FurutaEnv::AdvancePlant(const Eigen::Ref<const Eigen::VectorXd>& action) {
  const double h = physics_dt(), torque = action[0];
  const Eigen::Vector2d friction(params_.arm_friction, params_.pendulum_friction);
  const Eigen::Vector2d drive(torque, 0.0);
  // friction evaluated at each stage's velocity (envs/common/multibody_stepper.h)
  const JointTorqueFunction torques = [&](const Eigen::VectorXd& /*q*/, const Eigen::VectorXd& qdot,
                                          Eigen::VectorXd* tau) {
    *tau = drive - friction.cwiseProduct(qdot);
  };
  for (int i = 0; i < substeps(); ++i) stepper_->Step(torques, h);
}

void FurutaEnv::ReadPlantState(Eigen::Ref<Eigen::VectorXd> state) const {
  world_->GetInterleavedJointState(state);
}

void FurutaEnv::Observe(const Eigen::Ref<const Eigen::VectorXd>& state,
                        Eigen::Ref<Eigen::VectorXd> obs) const {
  obs = state;
  obs[2] = WrapPi(state[2]);
}

void FurutaEnv::PostprocessObservation(Eigen::Ref<Eigen::VectorXd> obs) const {
  obs[2] = WrapPi(obs[2]);
}

double FurutaEnv::Reward(const Eigen::Ref<const Eigen::VectorXd>& state,
                         const Eigen::Ref<const Eigen::VectorXd>& /*action*/) const {
  return std::cos(state[2]);
}

bool FurutaEnv::IsSuccess(const Eigen::Ref<const Eigen::MatrixXd>& window) const {
  if (window.rows() == 0) return false;
  double sum_abs_beta = 0;
  for (int i = 0; i < window.rows(); ++i) sum_abs_beta += std::abs(WrapPi(window(i, 2)));
  const double mean_abs_beta = sum_abs_beta / window.rows();
  return mean_abs_beta <= 0.1 && std::abs(window.col(3).mean()) <= 0.2;
}

Eigen::VectorXd FurutaEnv::SampleInitialState(Rng* rng) const {
  const double beta0 = rng->Uniform(-M_PI, M_PI);
  const double r1 = rng->Normal(), r2 = rng->Normal();
  const double s = start_velocity_std_;
  return Eigen::Vector4d(0.0, s * r1, beta0, s * r2);
}

Eigen::VectorXd FurutaEnv::FixedInitialState() const { return Eigen::Vector4d(0, 0, M_PI, 0); }

std::vector<Eigen::VectorXd> FurutaEnv::ExecutionGrid() const {
  std::vector<Eigen::VectorXd> grid;
  for (int k = 0; k < 36; ++k) grid.push_back(Eigen::Vector4d(0, 0, k * M_PI / 18, 0));
  return grid;
}

std::unique_ptr<Env> MakeFurutaSwingUp(const Options& options) {
  return std::make_unique<FurutaEnv>(options);
}

}  // namespace demogym
