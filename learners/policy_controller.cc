#include "learners/policy_controller.h"

#include <string>
#include <utility>

#include "core/status.h"

namespace demogym {

PolicyController::PolicyController(Policy policy, const EnvSpec& env)
    : policy_(std::move(policy)),
      features_(policy_.observation_layout, env.observation_space.names),
      history_(features_.history_steps(), env.observation_space.dim()) {
  if (!policy_.env_id.empty() && policy_.env_id != env.id) {
    throw InvalidArgument("the policy was trained on " + policy_.env_id + ", not " + env.id +
                          "; evaluate it on " + policy_.env_id);
  }
  if (features_.size() != policy_.net.num_inputs()) {
    throw InvalidArgument("policy input size " + std::to_string(policy_.net.num_inputs()) +
                          " differs from its observation layout (" +
                          std::to_string(features_.size()) + " names)");
  }
  if (policy_.net.num_outputs() != env.action_space.dim()) {
    throw InvalidArgument("policy output size " + std::to_string(policy_.net.num_outputs()) +
                          " differs from " + env.id + "'s action size " +
                          std::to_string(env.action_space.dim()));
  }
  x_.resize(features_.size());
}

void PolicyController::Act(const Eigen::Ref<const Eigen::VectorXd>& obs,
                           Eigen::Ref<Eigen::VectorXd> action) {
  if (features_.history_steps() == 1) {
    features_.Compute(obs, x_);
  } else {
    history_.Push(obs);
    features_.ComputeAt(history_.rows(), history_.current(), x_);
  }
  action = policy_.net.Predict(x_);
}

void PolicyController::Reset(uint64_t episode_seed) {
  (void)episode_seed;
  history_.Clear();
}

}  // namespace demogym
