// FlexArm-v0 speed (docs/design.md §4.4, §10): in-process env-steps/s of the
// flexible arm (14 joints, 25 Verlet substeps of two Bullet solves per 10 ms step) beside the
// cart-pole's, and the wall time of one 900-step `excite` episode (target
// < 0.5 s). Both envs run in this process on one thread, so the ratio
// compares across machines.
#include <Eigen/Core>
#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "bench/bench.h"
#include "envs/common/env.h"
#include "envs/common/registry.h"

namespace demogym {
namespace bench {
namespace {

using Clock = std::chrono::steady_clock;

// Steps `id` for about `seconds` with a slow sine on every action
// (resetting at the episode end); returns env-steps/s.
double StepsPerSecond(const std::string& id, double seconds) {
  std::unique_ptr<Env> env = BuiltinEnvs().Make(id, {});
  Eigen::VectorXd obs(env->obs_dim());
  const Eigen::VectorXd half = 0.5 * (env->spec().action_space.high - env->spec().action_space.low);
  StepInfo info;
  double reward;
  bool terminated = false, truncated = false;
  env->Reset(0, nullptr, obs, &info);
  long steps = 0;
  const Clock::time_point start = Clock::now();
  do {
    for (int k = 0; k < 100; ++k, ++steps) {
      if (terminated || truncated) {
        env->Reset(steps, nullptr, obs, &info);
        terminated = truncated = false;
      }
      env->Step(0.3 * std::sin(0.05 * steps) * half, obs, &reward, &terminated, &truncated, &info);
    }
  } while (SecondsSince(start) < seconds);
  return steps / SecondsSince(start);
}

// Wall time of one whole FlexArm-v0 episode from rest under a doublet [s].
double EpisodeSeconds() {
  std::unique_ptr<Env> env = BuiltinEnvs().Make("FlexArm-v0", {});
  Eigen::VectorXd obs(env->obs_dim()), start = env->FixedInitialState();
  StepInfo info;
  double reward;
  bool terminated = false, truncated = false;
  const Clock::time_point t0 = Clock::now();
  env->Reset(0, &start, obs, &info);
  for (int k = 0; !terminated && !truncated; ++k) {
    const double u = k >= 50 && k < 100 ? 0.7 : (k >= 100 && k < 150 ? -0.7 : 0.0);
    env->Step(Eigen::Vector2d(u, 0.0), obs, &reward, &terminated, &truncated, &info);
  }
  return SecondsSince(t0);
}

}  // namespace

BenchResult RunFlexArmSpeed(const BenchContext& context) {
  const double seconds = context.quick ? 0.5 : 3.0;
  const double flexarm = StepsPerSecond("FlexArm-v0", seconds);
  const double cartpole = StepsPerSecond("CartPoleSwingUp-v0", seconds);
  std::vector<double> episodes;
  for (int i = 0; i < (context.quick ? 1 : 5); ++i) episodes.push_back(EpisodeSeconds());
  const double episode = Median(episodes);
  BenchResult r;
  r.json = {{"flexarm_steps_per_s", flexarm}, {"cartpole_steps_per_s", cartpole},
            {"ratio", flexarm / cartpole},    {"episode_900_steps_s", episode},
            {"episode_target_s", 0.5},        {"episode_within_target", episode < 0.5}};
  r.summary = {"FlexArm-v0 " + FormatFixed(flexarm, 0) + " env-steps/s, cart-pole " +
                   FormatFixed(cartpole, 0) + " (ratio " + FormatFixed(flexarm / cartpole, 3) + ")",
               "FlexArm-v0 900-step episode: " + FormatFixed(episode, 3) + " s (target < 0.5 s)"};
  return r;
}

}  // namespace bench
}  // namespace demogym
