// uniform-random: the benchmark's random reference row (docs/design.md §8.8).
// Each step, every action component is drawn uniformly from the env's action
// bounds [low, high], from the teacher stream of the episode's seed, so an
// episode's actions depend only on its seed. The observation is not used.
// It drives every built-in env whose action bounds are finite.
#ifndef DEMOGYM_TEACHERS_UNIFORM_RANDOM_H_
#define DEMOGYM_TEACHERS_UNIFORM_RANDOM_H_

#include <memory>

#include "teachers/common/teacher.h"

namespace demogym {

TeacherSpec UniformRandomSpec();
std::unique_ptr<Controller> MakeUniformRandom(const Env& env, const Options& options);

}  // namespace demogym

#endif  // DEMOGYM_TEACHERS_UNIFORM_RANDOM_H_
