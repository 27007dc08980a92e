#include "bench/in_process_envs.h"

#include "bench/bench.h"
#include "core/random.h"
#include "envs/common/registry.h"

namespace demogym {
namespace bench {

using Clock = std::chrono::steady_clock;

Eigen::MatrixXd MakeActions(const EnvSpec& spec, int num_envs) {
  Rng rng(12345);
  const BoxSpace& box = spec.action_space;
  Eigen::MatrixXd actions(num_envs, box.dim());
  for (int i = 0; i < num_envs; ++i) {
    for (int j = 0; j < box.dim(); ++j) {
      actions(i, j) = rng.Uniform(box.low[j], box.high[j]);
    }
  }
  return actions;
}

InProcessEnvs::InProcessEnvs(const std::string& env_id, int num_envs, int threads)
    : threads_(threads) {
  const EnvRegistry& registry = BuiltinEnvs();
  for (int i = 0; i < num_envs; ++i) {
    envs_.push_back(registry.Make(env_id, Options()));
  }
  const EnvSpec& spec = envs_.front()->spec();
  obs_.resize(spec.observation_space.dim(), num_envs);  // a column per env
  actions_ = MakeActions(spec, num_envs).transpose();
  infos_.resize(num_envs);
  for (int i = 0; i < num_envs; ++i) {
    envs_[i]->Reset(static_cast<uint64_t>(i), nullptr, obs_.col(i), &infos_[i]);
  }
  for (int t = 1; t < threads_; ++t) {
    helpers_.emplace_back([this, t] { HelperLoop(t); });
  }
}

InProcessEnvs::~InProcessEnvs() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    quit_ = true;
  }
  start_cv_.notify_all();
  for (std::thread& helper : helpers_) helper.join();
}

double InProcessEnvs::Run(double seconds, double* elapsed_s) {
  const Clock::time_point start = Clock::now();
  double env_steps = 0.0;
  do {
    // start the helpers, step our share, wait for theirs
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++generation_;
      pending_ = threads_ - 1;
    }
    start_cv_.notify_all();
    StepShare(0);
    std::unique_lock<std::mutex> lock(mutex_);
    done_cv_.wait(lock, [this] { return pending_ == 0; });
    env_steps += static_cast<double>(envs_.size());
  } while (SecondsSince(start) < seconds);
  *elapsed_s = SecondsSince(start);
  return env_steps;
}

void InProcessEnvs::HelperLoop(int t) {
  uint64_t seen = 0;
  while (true) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      start_cv_.wait(lock, [&] { return quit_ || generation_ != seen; });
      if (quit_) return;
      seen = generation_;
    }
    StepShare(t);
    std::lock_guard<std::mutex> lock(mutex_);
    if (--pending_ == 0) done_cv_.notify_one();
  }
}

void InProcessEnvs::StepShare(int t) {
  const int num_envs = static_cast<int>(envs_.size());
  const int begin = num_envs * t / threads_;
  const int end = num_envs * (t + 1) / threads_;
  double reward = 0.0;
  bool terminated = false;
  bool truncated = false;
  for (int i = begin; i < end; ++i) {
    Env& env = *envs_[i];
    if (env.episode_over()) {
      env.Reset(env.episode_seed() + 1, nullptr, obs_.col(i), &infos_[i]);
    } else {
      env.Step(actions_.col(i), obs_.col(i), &reward, &terminated, &truncated, &infos_[i]);
    }
  }
}

}  // namespace bench
}  // namespace demogym
