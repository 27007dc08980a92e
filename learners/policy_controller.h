// A learned policy as an env's controller (docs/design.md §1.1, §6): the
// learners' Policy behind the teachers' Controller interface, so that
// RunEpisode, the execution protocol and the DAgger mixture run it as they
// run a teacher.
#ifndef DEMOGYM_LEARNERS_POLICY_CONTROLLER_H_
#define DEMOGYM_LEARNERS_POLICY_CONTROLLER_H_

#include <cstdint>

#include <Eigen/Core>

#include "envs/common/env.h"
#include "learners/features.h"
#include "learners/policy_file.h"
#include "teachers/common/teacher.h"

namespace demogym {

// Runs a policy on an env's observations: computes the features named in
// observation_layout (components, or sin/cos of one, optionally k steps
// back), applies the net with its scalings. A policy with lagged inputs keeps
// the episode's last history_steps observations; Reset forgets them, and the
// first observation fills the history (learners/features.h).
class PolicyController : public Controller {
 public:
  // Throws InvalidArgument when the policy was trained for another env, an
  // input name is not in the env's observation, or the output size differs
  // from the env's action size.
  PolicyController(Policy policy, const EnvSpec& env);
  void Reset(uint64_t episode_seed) override;
  void Act(const Eigen::Ref<const Eigen::VectorXd>& obs,
           Eigen::Ref<Eigen::VectorXd> action) override;

 private:
  Policy policy_;
  ObservationFeatures features_;
  ObservationHistory history_;
  Eigen::VectorXd x_;
};

}  // namespace demogym

#endif  // DEMOGYM_LEARNERS_POLICY_CONTROLLER_H_
