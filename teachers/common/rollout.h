// Running a controller on an env for one episode, recording what a
// demonstration records (docs/design.md §6): noisy observations (T+1), applied actions
// (T: controller output clipped + actuator disturbance), the controller's
// own output at every observation (T+1), rewards and flags (T), the true
// states (T+1), the seed, the initial state and the success verdict.
#ifndef DEMOGYM_TEACHERS_COMMON_ROLLOUT_H_
#define DEMOGYM_TEACHERS_COMMON_ROLLOUT_H_

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "core/trajectory.h"
#include "envs/common/env.h"
#include "teachers/common/teacher.h"

namespace demogym {

// Resets `env` with `seed` (and `initial_state` if given) and runs
// `controller` until the episode terminates or is truncated. The env's own
// max_episode_steps bounds the episode.
Trajectory RunEpisode(Env* env, Controller* controller, uint64_t seed,
                      const Eigen::VectorXd* initial_state);

}  // namespace demogym

#endif  // DEMOGYM_TEACHERS_COMMON_ROLLOUT_H_
