// Batch throughput (docs/design.md §10): env-steps/s of 256 envs in one vector handle
// stepped through the server, divided by env-steps/s of the same 256 envs
// stepped in-process by as many threads as the server has workers, each
// thread stepping a contiguous share, synchronized per step as a vector env.
// Both sides autoreset in NEXT_STEP mode (a reset counts as the env's step)
// and use the same actions.
#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "bench/bench.h"
#include "clients/cpp/client.h"
#include "core/random.h"
#include "envs/common/env.h"
#include "envs/common/registry.h"

namespace demogym {
namespace bench {
namespace {

using Clock = std::chrono::steady_clock;

constexpr char kEnvId[] = "CartPoleSwingUp-v0";
constexpr int kNumEnvs = 256;

// Fixed pseudo-random actions inside the action box, one row per env.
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

// Steps the server's vector handle for about `seconds`; returns env-steps.
double RunServer(RemoteVectorEnv* envs, const Eigen::MatrixXd& actions, double seconds,
                 double* elapsed_s) {
  const Clock::time_point start = Clock::now();
  double env_steps = 0.0;
  do {
    envs->Step(actions);
    env_steps += envs->num_envs();
  } while (SecondsSince(start) < seconds);
  *elapsed_s = SecondsSince(start);
  return env_steps;
}

// The in-process baseline, stepped like a vector env: per step, `threads`
// threads (the caller and threads - 1 helpers) each step a contiguous share
// of the envs and the step ends when all shares are done.
class InProcessEnvs {
 public:
  InProcessEnvs(int num_envs, int threads) : threads_(threads) {
    const EnvRegistry& registry = BuiltinEnvs();
    for (int i = 0; i < num_envs; ++i) {
      envs_.push_back(registry.Make(kEnvId, Options()));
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

  ~InProcessEnvs() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      quit_ = true;
    }
    start_cv_.notify_all();
    for (std::thread& helper : helpers_) helper.join();
  }

  InProcessEnvs(const InProcessEnvs&) = delete;
  InProcessEnvs& operator=(const InProcessEnvs&) = delete;

  // Steps all envs, one synchronized step after another, for about
  // `seconds`; returns env-steps.
  double Run(double seconds, double* elapsed_s) {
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

 private:
  void HelperLoop(int t) {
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

  // Steps share `t`; an ended episode is reset in place of its next step
  // (NEXT_STEP autoreset), as the server does.
  void StepShare(int t) {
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

  int threads_;
  std::vector<std::unique_ptr<Env>> envs_;
  Eigen::MatrixXd obs_;      // obs_dim x num_envs
  Eigen::MatrixXd actions_;  // act_dim x num_envs
  std::vector<StepInfo> infos_;

  std::mutex mutex_;
  std::condition_variable start_cv_;
  std::condition_variable done_cv_;
  uint64_t generation_ = 0;
  int pending_ = 0;
  bool quit_ = false;
  std::vector<std::thread> helpers_;
};

}  // namespace

BenchResult RunBatchThroughput(const BenchContext& context) {
  const double seconds_per_round = context.quick ? 0.15 : 0.25;
  const int rounds = context.quick ? 4 : 10;

  // the server side: one vector handle; its worker count sets ours
  Client client(context.endpoint, context.client);
  const EnvList list = client.ListEnvs();
  int threads = static_cast<int>(list.limits.threads());
  if (threads <= 0) {
    threads = std::max(1u, std::thread::hardware_concurrency());
  }
  Progress(context, "batch_throughput: making " + std::to_string(kNumEnvs) +
                        " envs on the server and " + std::to_string(kNumEnvs) +
                        " in-process envs on " + std::to_string(threads) + " threads");
  RemoteVectorEnv remote(&client, kEnvId, kNumEnvs);
  remote.Reset({0});
  const Eigen::MatrixXd actions = MakeActions(remote.spec(), kNumEnvs);
  InProcessEnvs local(kNumEnvs, threads);

  // warm up, then alternate short rounds so that drift and the load of
  // other processes hit both sides alike; report the medians
  double elapsed = 0.0;
  RunServer(&remote, actions, 0.1, &elapsed);
  local.Run(0.1, &elapsed);
  std::vector<double> server_rates;
  std::vector<double> local_rates;
  for (int round = 0; round < rounds; ++round) {
    const double server_steps = RunServer(&remote, actions, seconds_per_round, &elapsed);
    server_rates.push_back(server_steps / elapsed);
    const double local_steps = local.Run(seconds_per_round, &elapsed);
    local_rates.push_back(local_steps / elapsed);
  }
  remote.Close();

  const double server_rate = Median(server_rates);
  const double local_rate = Median(local_rates);
  const double ratio = server_rate / local_rate;
  BenchResult result;
  result.json = {
      {"server_steps_per_s", server_rate},
      {"inprocess_steps_per_s", local_rate},
      {"ratio", ratio},
      {"target", ">=0.9"},
      {"num_envs", kNumEnvs},
      {"env_id", kEnvId},
      {"threads", threads},
      {"rounds", rounds},
  };
  result.summary = {
      "batch throughput: server " + FormatFixed(server_rate, 0) + " env-steps/s, in-process " +
          FormatFixed(local_rate, 0) + " env-steps/s, ratio " + FormatFixed(ratio, 2) +
          " (target >= 0.9; " + std::to_string(kNumEnvs) + " envs, " + std::to_string(threads) +
          " threads)",
  };
  return result;
}

}  // namespace bench
}  // namespace demogym
