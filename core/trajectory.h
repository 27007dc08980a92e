// One recorded episode, as a demonstration records it (docs/design.md §6).
#ifndef DEMOGYM_CORE_TRAJECTORY_H_
#define DEMOGYM_CORE_TRAJECTORY_H_

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace demogym {

struct Trajectory {
  uint64_t seed = 0;
  Eigen::VectorXd initial_state;
  Eigen::MatrixXd observations;        // (T+1) x obs_dim, noisy
  Eigen::MatrixXd actions;             // T x act_dim, applied (clipped + disturbance)
  Eigen::MatrixXd controller_actions;  // (T+1) x act_dim, controller output per observation
  Eigen::VectorXd rewards;             // T
  std::vector<uint8_t> terminations;   // T
  std::vector<uint8_t> truncations;    // T
  Eigen::MatrixXd states;              // (T+1) x state_dim, true states
  // With a pupil in the loop (teachers/common/mixing.h), T entries: 1 = the
  // teacher's action was executed at step t, 0 = the pupil's. Empty when no
  // pupil took part (plain demonstrations and evaluations).
  std::vector<uint8_t> acted_by;
  bool success = false;
  int steps() const { return static_cast<int>(rewards.size()); }
};

}  // namespace demogym

#endif  // DEMOGYM_CORE_TRAJECTORY_H_
