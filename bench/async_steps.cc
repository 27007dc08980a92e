// Asynchronous steps (docs/design.md §2.5.1, §10), two entries:
// - async_throughput: env-steps/s of 256 cart-pole envs stepped as two
//   halves of 128 through RemoteEnvPool (a half is sent again as soon as
//   its reply comes, so one half is always in flight while the other's
//   reply is read) ÷ the same 256 envs stepped in-process on as many
//   threads as the server's workers (bench/in_process_envs.h); the
//   synchronous one-handle rate beside it.
// - async_policy: a caller's policy in the loop, a fixed 200 µs of client
//   compute (a busy-wait) per half-step: the double-buffered loop (Recv a
//   half, compute, Send it) ÷ the synchronous loop (compute both halves,
//   Step all envs), on 16 envs (2 × 8, where the round trip is most of a
//   step) and 256 (2 × 128, where the physics is).
#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <numeric>
#include <string>
#include <thread>
#include <vector>

#include "bench/bench.h"
#include "bench/in_process_envs.h"
#include "clients/cpp/client.h"

namespace demogym {
namespace bench {
namespace {

using Clock = std::chrono::steady_clock;

constexpr char kEnvId[] = "CartPoleSwingUp-v0";
constexpr std::chrono::microseconds kPolicyTime{200};

// The caller's policy: `time` of busy CPU on this thread.
void BusyWait(std::chrono::microseconds time) {
  const Clock::time_point end = Clock::now() + time;
  while (Clock::now() < end) {
  }
}

// The double-buffered loop for about `seconds`: both halves sent, then
// Recv a half, `policy` compute, Send it again. Returns env-steps of the
// halves received within the time; both halves are received after it.
double RunPool(RemoteEnvPool* pool, const Eigen::MatrixXd& actions,
               std::chrono::microseconds policy, double seconds, double* elapsed_s) {
  const int half = pool->batch_size();
  std::vector<int> all(pool->num_envs());
  std::iota(all.begin(), all.end(), 0);
  pool->Send(actions, all);
  const Eigen::MatrixXd half_actions = actions.topRows(half);
  const Clock::time_point start = Clock::now();
  double env_steps = 0.0;
  do {
    const RemoteEnvPool::Batch& got = pool->Recv();
    env_steps += half;
    if (policy.count() > 0) BusyWait(policy);
    pool->Send(half_actions, got.env_ids);
  } while (SecondsSince(start) < seconds);
  *elapsed_s = SecondsSince(start);
  pool->Recv();
  pool->Recv();
  return env_steps;
}

// The synchronous loop: `policy` compute per half, then one Step of all.
double RunSync(RemoteVectorEnv* envs, const Eigen::MatrixXd& actions,
               std::chrono::microseconds policy, double seconds, double* elapsed_s) {
  const Clock::time_point start = Clock::now();
  double env_steps = 0.0;
  do {
    if (policy.count() > 0) {
      BusyWait(policy);
      BusyWait(policy);
    }
    envs->Step(actions);
    env_steps += envs->num_envs();
  } while (SecondsSince(start) < seconds);
  *elapsed_s = SecondsSince(start);
  return env_steps;
}

int ServerThreads(Client* client) {
  const int threads = static_cast<int>(client->ListEnvs().limits.threads());
  return threads > 0 ? threads
                     : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

// Median rates of the pool and the one-handle env of `num_envs`, `rounds`
// alternating rounds of `seconds` each.
struct PolicyRates {
  double async_rate = 0.0;
  double sync_rate = 0.0;
};
PolicyRates MeasurePolicyLoop(const BenchContext& context, Client* client, int num_envs, int rounds,
                              double seconds) {
  RemoteEnvPool pool(client, kEnvId, num_envs, num_envs / 2);
  RemoteVectorEnv sync(client, kEnvId, num_envs);
  pool.Reset({0});
  sync.Reset({0});
  const Eigen::MatrixXd actions = MakeActions(sync.spec(), num_envs);
  double elapsed = 0.0;
  RunPool(&pool, actions, kPolicyTime, 0.05, &elapsed);  // warm up
  RunSync(&sync, actions, kPolicyTime, 0.05, &elapsed);
  std::vector<double> async_rates, sync_rates;
  for (int round = 0; round < rounds; ++round) {
    async_rates.push_back(RunPool(&pool, actions, kPolicyTime, seconds, &elapsed) / elapsed);
    sync_rates.push_back(RunSync(&sync, actions, kPolicyTime, seconds, &elapsed) / elapsed);
  }
  PolicyRates out{Median(async_rates), Median(sync_rates)};
  Progress(context, "async_policy: " + std::to_string(num_envs) + " envs: async " +
                        FormatFixed(out.async_rate, 0) + ", sync " + FormatFixed(out.sync_rate, 0) +
                        " env-steps/s");
  return out;
}

}  // namespace

BenchResult RunAsyncThroughput(const BenchContext& context) {
  constexpr int kNumEnvs = 256;
  const double seconds_per_round = context.quick ? 0.15 : 0.25;
  const int rounds = context.quick ? 4 : 10;
  Client client(context.endpoint, context.client);
  const int threads = ServerThreads(&client);
  Progress(context, "async_throughput: 2 x 128 envs on the server, 256 in-process on " +
                        std::to_string(threads) + " threads");
  RemoteEnvPool pool(&client, kEnvId, kNumEnvs, kNumEnvs / 2);
  RemoteVectorEnv sync(&client, kEnvId, kNumEnvs);
  pool.Reset({0});
  sync.Reset({0});
  const Eigen::MatrixXd actions = MakeActions(sync.spec(), kNumEnvs);
  InProcessEnvs local(kEnvId, kNumEnvs, threads);

  // warm up, then alternate short rounds (drift and other load hit all
  // sides alike); report the medians
  double elapsed = 0.0;
  RunPool(&pool, actions, std::chrono::microseconds(0), 0.1, &elapsed);
  RunSync(&sync, actions, std::chrono::microseconds(0), 0.1, &elapsed);
  local.Run(0.1, &elapsed);
  std::vector<double> async_rates, sync_rates, local_rates;
  for (int round = 0; round < rounds; ++round) {
    async_rates.push_back(
        RunPool(&pool, actions, std::chrono::microseconds(0), seconds_per_round, &elapsed) /
        elapsed);
    local_rates.push_back(local.Run(seconds_per_round, &elapsed) / elapsed);
    sync_rates.push_back(
        RunSync(&sync, actions, std::chrono::microseconds(0), seconds_per_round, &elapsed) /
        elapsed);
  }
  const double async_rate = Median(async_rates);
  const double sync_rate = Median(sync_rates);
  const double local_rate = Median(local_rates);
  const double ratio = async_rate / local_rate;
  BenchResult result;
  result.json = {
      {"async_steps_per_s", async_rate},
      {"sync_steps_per_s", sync_rate},
      {"inprocess_steps_per_s", local_rate},
      {"ratio", ratio},
      {"sync_ratio", sync_rate / local_rate},
      {"target", ">=0.95"},
      {"num_envs", kNumEnvs},
      {"batch_size", kNumEnvs / 2},
      {"env_id", kEnvId},
      {"threads", threads},
      {"rounds", rounds},
  };
  result.summary = {"async throughput: 2 x 128 halves " + FormatFixed(async_rate, 0) +
                    " env-steps/s, in-process 256 " + FormatFixed(local_rate, 0) + ", ratio " +
                    FormatFixed(ratio, 2) +
                    " (target >= 0.95; one handle of 256: " + FormatFixed(sync_rate, 0) +
                    ", ratio " + FormatFixed(sync_rate / local_rate, 2) + ")"};
  return result;
}

BenchResult RunAsyncPolicy(const BenchContext& context) {
  const double seconds_per_round = context.quick ? 0.15 : 0.25;
  const int rounds = context.quick ? 3 : 8;
  Client client(context.endpoint, context.client);
  BenchResult result;
  result.json = {{"policy_us_per_half_step", kPolicyTime.count()},
                 {"target", ">=1.3"},
                 {"env_id", kEnvId},
                 {"rounds", rounds}};
  for (const int num_envs : {16, 256}) {
    const PolicyRates rates =
        MeasurePolicyLoop(context, &client, num_envs, rounds, seconds_per_round);
    const double ratio = rates.async_rate / rates.sync_rate;
    const std::string key = "envs_" + std::to_string(num_envs);
    result.json[key] = {{"async_steps_per_s", rates.async_rate},
                        {"sync_steps_per_s", rates.sync_rate},
                        {"ratio", ratio}};
    result.summary.push_back("async policy loop, " + std::to_string(num_envs) + " envs (2 x " +
                             std::to_string(num_envs / 2) + "), 200 us per half-step: async " +
                             FormatFixed(rates.async_rate, 0) + " env-steps/s, sync " +
                             FormatFixed(rates.sync_rate, 0) + ", ratio " + FormatFixed(ratio, 2) +
                             (num_envs == 16 ? " (target >= 1.3)" : ""));
  }
  result.json["ratio"] = result.json["envs_16"]["ratio"];
  return result;
}

}  // namespace bench
}  // namespace demogym
