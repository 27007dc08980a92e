// muscle-mlprs: open-loop multi-level pseudo-random excitation of
// MuscleArmReach-v0 for identification data (seed 003 section 4: 1,000
// samples of u and theta at 0.1 s; docs/design.md §5's mlprs excitation).
//
// u takes one of `levels` values evenly spaced in [-amplitude, amplitude]
// (levels >= 2; both ends included) and holds it for k control periods, k a
// uniform integer in [hold_min, hold_max]; then the next level and hold are
// drawn. The next level is uniform over the levels other than the current
// one, so every hold ends in a real step of u (the levels stay equally
// frequent: the uniform distribution is the chain's stationary one). Its own RNG stream, seeded by
// Controller::Reset(episode_seed) (Stream::kTeacher): the same seed gives
// the same bytes. The observation is not used.
// Defaults: 7 levels (u in {-1, -2/3, ..., 1}), amplitude 1, holds of 1 to
// 10 periods (0.1-1 s: from faster than the arm's 0.46 s step rise to slow
// enough for the pressures to reach the supply or atmosphere).
#ifndef DEMOGYM_TEACHERS_MUSCLE_MLPRS_H_
#define DEMOGYM_TEACHERS_MUSCLE_MLPRS_H_

#include <memory>

#include "teachers/common/teacher.h"

namespace demogym {

TeacherSpec MuscleMlprsSpec();
std::unique_ptr<Controller> MakeMuscleMlprs(const Env& env, const Options& options);

}  // namespace demogym

#endif  // DEMOGYM_TEACHERS_MUSCLE_MLPRS_H_
