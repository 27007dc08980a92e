#include "envs/common/noise.h"

#include <cmath>

#include "core/status.h"

namespace demogym {

void SensorNoise::Apply(Eigen::Ref<Eigen::VectorXd> obs) {
  for (int i = 0; i < std_.size() && i < obs.size(); ++i) {
    if (std_[i] > 0.0) obs[i] += std_[i] * rng_.Normal();
  }
}

ActuatorDisturbance::ActuatorDisturbance(int dim, double power, double hold_s, double dt)
    : value_(Eigen::VectorXd::Zero(dim)) {
  if (power < 0.0) {
    throw InvalidArgument("actuator_noise_power must be >= 0, got " + std::to_string(power));
  }
  if (!(hold_s > 0.0)) {
    throw InvalidArgument("actuator_noise_hold_s must be > 0, got " + std::to_string(hold_s));
  }
  // the hold is a whole number of control periods (Simulink's sample time)
  const double periods = hold_s / dt;
  hold_steps_ = static_cast<int>(std::lround(periods));
  if (hold_steps_ < 1 || std::abs(periods - hold_steps_) > 1e-6 * periods) {
    throw InvalidArgument(
        "actuator_noise_hold_s = " + std::to_string(hold_s) +
        " must be a whole multiple of the control period dt = " + std::to_string(dt));
  }
  std_ = std::sqrt(power / hold_s);
}

void ActuatorDisturbance::Reset(uint64_t episode_seed) {
  rng_ = Rng(episode_seed, Stream::kActuatorNoise);
  step_ = 0;
  value_.setZero();
}

const Eigen::VectorXd& ActuatorDisturbance::Next() {
  if (std_ > 0.0 && step_ % hold_steps_ == 0) {
    for (int i = 0; i < value_.size(); ++i) value_[i] = std_ * rng_.Normal();
  }
  ++step_;
  return value_;
}

}  // namespace demogym
