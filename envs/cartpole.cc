#include "envs/cartpole.h"

#include <BulletDynamics/Featherstone/btMultiBody.h>

#include <cmath>
#include <limits>

#include "core/angles.h"

namespace demogym {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

EnvSpec MakeSpec(CartPoleEnv::Task task) {
  const bool home = task == CartPoleEnv::Task::kSwingUpHome;
  EnvSpec spec;
  spec.id = home ? "CartPoleSwingUpHome-v0" : "CartPoleSwingUp-v0";
  spec.description =
      home ? "cart-pole swing-up and balance on a finite track (|x| <= 2.4 m), returning "
             "the cart home (source 001 teacher 2's task)"
           : "cart-pole swing-up and balance on an infinite track (source 001 teacher 1's task)";
  spec.source = "source 001 appendix A.1, eq. (4.1)";
  spec.dt = 0.01;
  spec.state_dim = 4;
  spec.state_names = {"x", "x_dot", "theta", "theta_dot"};
  spec.observation_space.low = Eigen::Vector4d(-kInf, -kInf, 0.0, -kInf);
  spec.observation_space.high = Eigen::Vector4d(kInf, kInf, 2 * M_PI, kInf);
  spec.observation_space.names = spec.state_names;
  spec.observation_space.units = {"m", "m/s", "rad", "rad/s"};
  spec.action_space.low = Eigen::VectorXd::Constant(1, -20.0);
  spec.action_space.high = Eigen::VectorXd::Constant(1, 20.0);
  spec.action_space.names = {"force"};
  spec.action_space.units = {"N"};
  spec.tasks = {home ? "swing-up-balance-home" : "swing-up-balance"};
  spec.options = {
      {"cart_mass", 1.0, "cart mass M [kg]"},
      {"pole_mass", 0.1, "bar mass m [kg] (uniform bar)"},
      {"pole_length", 1.0, "bar length L [m]; COM at L/2, I = m L^2 / 12"},
      {"gravity", 9.81, "gravitational acceleration g [m/s^2]"},
      {"force_limit", 20.0, "actuator limit [N]; actions are clipped to +-force_limit"},
      {"angle_wrap", std::string("two_pi"),
       "theta in the observation: two_pi -> [0, 2pi), pi -> (-pi, pi], none -> unwrapped",
       /*observation_convention=*/true},
      {"start_noise_std", 1.0,
       "std of r in the start state [r3, r4, pi + r1, r2] (source 001 random starts)"},
      {"success_window_s", 10.0, "success is judged over this final window [s]"},
  };
  if (home)
    spec.options.push_back({"track_limit", 2.4,
                            "track half-length [m]; beyond it the "
                            "episode terminates"});
  for (OptionSpec& o : CommonOptionSpecs(home ? 4000 : 3000, 0.001)) spec.options.push_back(o);
  return spec;
}

}  // namespace

CartPoleEnv::CartPoleEnv(Task task, const Options& options)
    : Env(MakeSpec(task), options), task_(task) {
  // parameters
  params_.cart_mass = this->options().GetNumberIn("cart_mass", 1e-6, 1e6);
  params_.pole_mass = this->options().GetNumberIn("pole_mass", 1e-6, 1e6);
  params_.pole_length = this->options().GetNumberIn("pole_length", 1e-6, 1e6);
  params_.gravity = this->options().GetNumberIn("gravity", 0, 1e3);
  const double force_limit = this->options().GetNumberIn("force_limit", 1e-9, 1e9);
  start_noise_std_ = this->options().GetNumberIn("start_noise_std", 0, 1e3);
  if (task_ == Task::kSwingUpHome)
    track_limit_ = this->options().GetNumberIn("track_limit", 1e-6, 1e6);
  const std::string wrap = this->options().GetChoice("angle_wrap", {"two_pi", "pi", "none"});
  wrap_ = wrap == "two_pi" ? AngleWrap::kTwoPi : wrap == "pi" ? AngleWrap::kPi : AngleWrap::kNone;

  // spaces follow the options
  EnvSpec& s = mutable_spec();
  s.action_space.low[0] = -force_limit;
  s.action_space.high[0] = force_limit;
  s.observation_space.low[2] = wrap_ == AngleWrap::kTwoPi ? 0.0
                               : wrap_ == AngleWrap::kPi  ? -M_PI
                                                          : -kInf;
  s.observation_space.high[2] = wrap_ == AngleWrap::kTwoPi ? 2 * M_PI
                                : wrap_ == AngleWrap::kPi  ? M_PI
                                                           : kInf;
  set_success_window_steps(static_cast<int>(
      std::lround(this->options().GetNumberIn("success_window_s", 0.01, 1e6) / s.dt)));

  // bullet model: fixed base, prismatic cart along +x, revolute bar about +y
  // whose COM sits l above the pivot, so theta > 0 tilts it towards +x
  const double M = params_.cart_mass, m = params_.pole_mass, l = params_.com();
  const double I = params_.inertia();
  auto body = std::make_unique<btMultiBody>(2, 0.0, btVector3(0, 0, 0), true, false);
  body->setBaseWorldTransform(btTransform::getIdentity());
  body->setupPrismatic(0, M, btVector3(1e-3, 1e-3, 1e-3), -1, btQuaternion::getIdentity(),
                       btVector3(1, 0, 0), btVector3(0, 0, 0), btVector3(0, 0, 0), true);
  body->setupRevolute(1, m, btVector3(I, I, 1e-3 * I), 0, btQuaternion::getIdentity(),
                      btVector3(0, 1, 0), btVector3(0, 0, 0), btVector3(0, 0, l), true);
  body->finalizeMultiDof();
  world_ = std::make_unique<BulletWorld>(params_.gravity);
  world_->AddMultiBody(std::move(body));
  tau_ = Eigen::VectorXd::Zero(2);
}

void CartPoleEnv::SetPlantState(const Eigen::Ref<const Eigen::VectorXd>& state) {
  world_->SetInterleavedJointState(state);
}

void CartPoleEnv::AdvancePlant(const Eigen::Ref<const Eigen::VectorXd>& action) {
  tau_ << action[0], 0.0;
  for (int i = 0; i < substeps(); ++i) world_->Step(tau_, physics_dt());
}

void CartPoleEnv::ReadPlantState(Eigen::Ref<Eigen::VectorXd> state) const {
  world_->GetInterleavedJointState(state);
}

double CartPoleEnv::WrapAngle(double theta) const {
  switch (wrap_) {
    case AngleWrap::kTwoPi:
      return WrapTwoPi(theta);
    case AngleWrap::kPi:
      return WrapPi(theta);
    case AngleWrap::kNone:
      break;
  }
  return theta;
}

void CartPoleEnv::Observe(const Eigen::Ref<const Eigen::VectorXd>& state,
                          Eigen::Ref<Eigen::VectorXd> obs) const {
  obs = state;
  obs[2] = WrapAngle(state[2]);
}

void CartPoleEnv::PostprocessObservation(Eigen::Ref<Eigen::VectorXd> obs) const {
  obs[2] = WrapAngle(obs[2]);
}

double CartPoleEnv::Reward(const Eigen::Ref<const Eigen::VectorXd>& state,
                           const Eigen::Ref<const Eigen::VectorXd>& /*action*/) const {
  const double upright = std::cos(state[2]);
  if (task_ == Task::kSwingUp) return upright;
  const double x = state[0] / track_limit_;
  return upright - x * x;
}

bool CartPoleEnv::IsTerminal(const Eigen::Ref<const Eigen::VectorXd>& state) const {
  return task_ == Task::kSwingUpHome && std::abs(state[0]) > track_limit_;
}

bool CartPoleEnv::IsSuccess(const Eigen::Ref<const Eigen::MatrixXd>& window) const {
  if (window.rows() == 0) return false;
  const double mean_cos_err = (window.col(2).array().cos() - 1.0).mean();
  const double mean_theta_dot = window.col(3).mean();
  if (task_ == Task::kSwingUp) {
    return std::abs(mean_cos_err) <= 0.01 && std::abs(mean_theta_dot) <= 0.1;
  }
  return std::abs(mean_cos_err) <= 0.05 && std::abs(mean_theta_dot) <= 0.05 &&
         std::abs(window.col(0).mean()) <= 0.05 && std::abs(window.col(1).mean()) <= 0.05;
}

Eigen::VectorXd CartPoleEnv::SampleInitialState(Rng* rng) const {
  const double r1 = rng->Normal(), r2 = rng->Normal(), r3 = rng->Normal(), r4 = rng->Normal();
  const double s = start_noise_std_;
  return Eigen::Vector4d(s * r3, s * r4, M_PI + s * r1, s * r2);
}

Eigen::VectorXd CartPoleEnv::FixedInitialState() const { return Eigen::Vector4d(0, 0, M_PI, 0); }

std::vector<Eigen::VectorXd> CartPoleEnv::ExecutionGrid() const {
  std::vector<Eigen::VectorXd> grid;
  for (int k = 0; k < 36; ++k) grid.push_back(Eigen::Vector4d(0, 0, k * M_PI / 18, 0));
  return grid;
}

std::unique_ptr<Env> MakeCartPoleSwingUp(const Options& options) {
  return std::make_unique<CartPoleEnv>(CartPoleEnv::Task::kSwingUp, options);
}

std::unique_ptr<Env> MakeCartPoleSwingUpHome(const Options& options) {
  return std::make_unique<CartPoleEnv>(CartPoleEnv::Task::kSwingUpHome, options);
}

}  // namespace demogym
