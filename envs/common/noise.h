// The noise model of seed 001 (docs/design.md §3): Gaussian sensor noise with a
// per-component std, and an actuator disturbance that is band-limited white
// noise: a Gaussian of std sqrt(power / hold) held for `hold` seconds.
// Each source draws from its own stream derived from the episode seed.
#ifndef DEMOGYM_ENVS_COMMON_NOISE_H_
#define DEMOGYM_ENVS_COMMON_NOISE_H_

#include <Eigen/Core>
#include <cstdint>

#include "core/random.h"

namespace demogym {

class SensorNoise {
 public:
  SensorNoise() = default;
  explicit SensorNoise(Eigen::VectorXd std) : std_(std::move(std)) {}
  void Reset(uint64_t episode_seed) { rng_ = Rng(episode_seed, Stream::kSensorNoise); }
  // Adds one draw per component with non-zero std.
  void Apply(Eigen::Ref<Eigen::VectorXd> obs);
  bool enabled() const { return std_.size() > 0 && std_.cwiseAbs().maxCoeff() > 0.0; }
  const Eigen::VectorXd& std() const { return std_; }

 private:
  Eigen::VectorXd std_;
  Rng rng_;
};

class ActuatorDisturbance {
 public:
  ActuatorDisturbance() = default;
  // power [unit²·s], held for hold_steps control periods of length dt.
  ActuatorDisturbance(int dim, double power, double hold_s, double dt);
  void Reset(uint64_t episode_seed);
  // The disturbance for the next control period (advances the hold clock).
  const Eigen::VectorXd& Next();
  bool enabled() const { return std_ > 0.0; }
  double std() const { return std_; }
  int hold_steps() const { return hold_steps_; }

 private:
  double std_ = 0.0;
  int hold_steps_ = 1;
  int step_ = 0;
  Eigen::VectorXd value_;
  Rng rng_;
};

}  // namespace demogym

#endif  // DEMOGYM_ENVS_COMMON_NOISE_H_
