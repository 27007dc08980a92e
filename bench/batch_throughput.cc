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
#include "bench/in_process_envs.h"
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
  InProcessEnvs local(kEnvId, kNumEnvs, threads);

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
