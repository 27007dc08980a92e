// Load (docs/design.md §11): 32 concurrent clients, each with its own Client (its own
// socket) and its own vector env, step as fast as they can for 10 s (2 s
// with --quick). Reports the errors (expected: none), the p50/p99 Step round
// trip under load and, as the same-run baseline, the p50 of one client
// stepping the same kind of handle alone.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "bench/bench.h"
#include "clients/cpp/client.h"
#include "core/status.h"

namespace demogym {
namespace bench {
namespace {

using Clock = std::chrono::steady_clock;

constexpr char kEnvId[] = "CartPoleSwingUp-v0";
constexpr int kClients = 32;
constexpr int kEnvsPerClient = 4;

struct ClientRun {
  std::vector<double> step_us;
  int errors = 0;
  std::string first_error;
};

// One client: Make, Reset, then Steps until `stop`, timing each Step.
void RunClient(const BenchContext& context, uint64_t seed, const std::atomic<bool>* start,
               const std::atomic<bool>* stop, ClientRun* out) {
  try {
    Client client(context.endpoint, context.client);
    RemoteVectorEnv env(&client, kEnvId, kEnvsPerClient, Options(), seed);
    env.Reset({seed});
    const Eigen::MatrixXd actions = Eigen::MatrixXd::Zero(kEnvsPerClient, env.act_dim());
    while (!start->load()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    out->step_us.reserve(200000);
    while (!stop->load(std::memory_order_relaxed)) {
      const Clock::time_point begin = Clock::now();
      try {
        env.Step(actions);
      } catch (const Error& e) {
        if (out->errors++ == 0) out->first_error = e.what();
        continue;
      }
      out->step_us.push_back(
          std::chrono::duration<double, std::micro>(Clock::now() - begin).count());
    }
  } catch (const std::exception& e) {
    if (out->errors++ == 0) out->first_error = e.what();
  }
}

// Runs `clients` clients for `seconds` and returns their runs.
std::vector<ClientRun> RunClients(const BenchContext& context, int clients, double seconds) {
  std::vector<ClientRun> runs(clients);
  std::atomic<bool> start{false};
  std::atomic<bool> stop{false};
  std::vector<std::thread> threads;
  for (int c = 0; c < clients; ++c) {
    threads.emplace_back(RunClient, std::cref(context), static_cast<uint64_t>(100 + c), &start,
                         &stop, &runs[c]);
  }
  // let every client make and reset its env before the clock starts
  std::this_thread::sleep_for(std::chrono::milliseconds(200 + 20 * clients));
  start = true;
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  stop = true;
  for (std::thread& t : threads) t.join();
  return runs;
}

}  // namespace

BenchResult RunLoad(const BenchContext& context) {
  const double seconds = context.quick ? 2.0 : 10.0;
  const double baseline_seconds = context.quick ? 0.5 : 2.0;

  Progress(context, "load: baseline, 1 client for " + FormatFixed(baseline_seconds, 1) + " s");
  const std::vector<ClientRun> alone = RunClients(context, 1, baseline_seconds);
  Progress(context,
           "load: " + std::to_string(kClients) + " clients for " + FormatFixed(seconds, 1) + " s");
  const std::vector<ClientRun> loaded = RunClients(context, kClients, seconds);

  std::vector<double> all;
  int errors = 0;
  std::string first_error;
  int slowest_client_steps = -1;
  for (const ClientRun& run : loaded) {
    all.insert(all.end(), run.step_us.begin(), run.step_us.end());
    if (run.errors > 0 && first_error.empty()) first_error = run.first_error;
    errors += run.errors;
    const int steps = static_cast<int>(run.step_us.size());
    slowest_client_steps = slowest_client_steps < 0 ? steps : std::min(slowest_client_steps, steps);
  }
  errors += alone[0].errors;
  if (first_error.empty()) first_error = alone[0].first_error;
  const double p50 = Quantile(all, 0.50);
  const double p99 = Quantile(all, 0.99);
  const double single_p50 = Quantile(alone[0].step_us, 0.50);
  const double ratio = single_p50 > 0 ? p50 / single_p50 : 0.0;
  const double steps_per_s = all.size() / seconds;

  BenchResult result;
  result.json = {
      {"clients", kClients},
      {"envs_per_client", kEnvsPerClient},
      {"env_id", kEnvId},
      {"seconds", seconds},
      {"errors", errors},
      {"steps", all.size()},
      {"steps_per_s", steps_per_s},
      {"env_steps_per_s", steps_per_s * kEnvsPerClient},
      {"slowest_client_steps", slowest_client_steps},
      {"p50_us", p50},
      {"p99_us", p99},
      {"single_client_p50_us", single_p50},
      {"ratio_p50_vs_single", ratio},
      {"target", "errors == 0"},
  };
  if (!first_error.empty()) result.json["first_error"] = first_error;
  result.summary = {
      "load: " + std::to_string(kClients) + " clients x " + std::to_string(kEnvsPerClient) +
          " envs for " + FormatFixed(seconds, 0) + " s: " + std::to_string(errors) +
          " errors, Step p50 " + FormatFixed(p50, 1) + " us, p99 " + FormatFixed(p99, 1) +
          " us; one client alone p50 " + FormatFixed(single_p50, 1) + " us, ratio " +
          FormatFixed(ratio, 2) + "; " + FormatFixed(steps_per_s, 0) + " Steps/s in all" +
          (first_error.empty() ? "" : "; first error: " + first_error),
  };
  return result;
}

}  // namespace bench
}  // namespace demogym
