// Seeded random streams that give the same numbers on every platform and
// standard library: splitmix64 to derive stream seeds, xoshiro256** for the
// stream itself, and the Marsaglia polar method for normal deviates.
#ifndef DEMOGYM_CORE_RANDOM_H_
#define DEMOGYM_CORE_RANDOM_H_

#include <cstdint>

namespace demogym {

// Fixed stream identifiers; each noise source has its own stream.
enum class Stream : uint64_t {
  kInitialState = 1,
  kSensorNoise = 2,
  kActuatorNoise = 3,
  kEpisodeSeeds = 4,  // the env's own stream of episode seeds
  kTeacher = 5,
  kTask = 6,    // task draws (targets, references)
  kMixing = 7,  // DAgger's teacher-or-pupil draws (teachers/common/mixing.h)
};

uint64_t SplitMix64(uint64_t* state);
// Seed of stream `stream` derived from `seed` (a pure function).
uint64_t DeriveSeed(uint64_t seed, Stream stream);

class Rng {
 public:
  explicit Rng(uint64_t seed = 0) { Seed(seed); }
  Rng(uint64_t seed, Stream stream) { Seed(DeriveSeed(seed, stream)); }
  void Seed(uint64_t seed);

  uint64_t NextU64();
  // Uniform in [0, 1).
  double Uniform();
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Standard normal.
  double Normal();
  double Normal(double mean, double std) { return mean + std * Normal(); }

 private:
  uint64_t s_[4];
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace demogym

#endif  // DEMOGYM_CORE_RANDOM_H_
