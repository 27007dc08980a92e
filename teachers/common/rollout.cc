#include "teachers/common/rollout.h"

namespace demogym {

Trajectory RunEpisode(Env* env, Controller* controller, uint64_t seed,
                      const Eigen::VectorXd* initial_state) {
  const int obs_dim = env->obs_dim(), act_dim = env->act_dim();
  const int state_dim = env->spec().state_dim, max_steps = env->spec().max_episode_steps;
  Trajectory t;
  t.seed = seed;
  t.observations.resize(max_steps + 1, obs_dim);
  t.actions.resize(max_steps, act_dim);
  t.controller_actions.resize(max_steps + 1, act_dim);
  t.rewards.resize(max_steps);
  t.terminations.reserve(max_steps);
  t.truncations.reserve(max_steps);
  t.states.resize(max_steps + 1, state_dim);

  // reset
  Eigen::VectorXd obs(obs_dim), action(act_dim);
  StepInfo info;
  env->Reset(seed, initial_state, obs, &info);
  controller->Reset(seed);
  t.initial_state = info.state;
  t.observations.row(0) = obs.transpose();
  t.states.row(0) = info.state.transpose();

  // act, step, record
  int steps = 0;
  bool terminated = false, truncated = false;
  while (!terminated && !truncated && steps < max_steps) {
    controller->Act(obs, action);
    t.controller_actions.row(steps) = action.transpose();
    double reward = 0;
    env->Step(action, obs, &reward, &terminated, &truncated, &info);
    t.actions.row(steps) = info.applied_action.transpose();
    t.rewards[steps] = reward;
    t.terminations.push_back(terminated);
    t.truncations.push_back(truncated);
    ++steps;
    t.observations.row(steps) = obs.transpose();
    t.states.row(steps) = info.state.transpose();
  }
  controller->Act(obs, action);
  t.controller_actions.row(steps) = action.transpose();
  t.success = info.has_success && info.success;

  // trim to the episode's length
  t.observations.conservativeResize(steps + 1, Eigen::NoChange);
  t.actions.conservativeResize(steps, Eigen::NoChange);
  t.controller_actions.conservativeResize(steps + 1, Eigen::NoChange);
  t.rewards.conservativeResize(steps);
  t.states.conservativeResize(steps + 1, Eigen::NoChange);
  return t;
}

}  // namespace demogym
