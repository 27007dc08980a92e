// Noisy neighbour (docs/design.md §2.9, §10): a light client's single-env
// Step round trip while a heavy client saturates the server with the
// largest Step and Demonstrate requests the default limits allow, as a
// ratio to the same client's round trip alone, measured just before on
// the same server. The heavy Step: 4,096 MuscleArmReach-v0 envs (409,600
// physics substeps, within --max-batch and --max-step-substeps); the heavy
// Demonstrate: 256 cart-pole episodes of 10 s (--max-episodes), back to
// back. Target: light p99 <= 20 ms, no failed light request.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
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

constexpr char kLightEnv[] = "CartPoleSwingUp-v0";
constexpr char kHeavyStepEnv[] = "MuscleArmReach-v0";
constexpr int kHeavyStepEnvs = 4096;
constexpr int kHeavyEpisodes = 256;
constexpr double kHeavyDurationS = 10.0;
constexpr double kTargetP99Ms = 20.0;

v1::Request MakeRequest(const std::string& env_id, int num_envs, uint64_t seed) {
  v1::Request request;
  v1::Make* make = request.mutable_make();
  make->set_env_id(env_id);
  make->set_num_envs(static_cast<uint32_t>(num_envs));
  make->set_seed(seed);
  return request;
}

v1::Request ResetRequest(uint64_t handle) {
  v1::Request request;
  request.mutable_reset()->set_handle(handle);
  return request;
}

v1::Request StepRequest(uint64_t handle, int actions) {
  v1::Request request;
  request.mutable_step()->set_handle(handle);
  request.mutable_step()->mutable_actions()->Resize(actions, 0.0);
  return request;
}

struct LightRun {
  std::vector<double> step_us;
  int errors = 0;
  std::string first_error;
};

// The light client: Steps of its one env for `seconds`, each timed; an
// episode that ends is reset (not timed).
void RunLight(Client* client, uint64_t handle, int act_dim, double seconds, LightRun* out) {
  v1::Request step = StepRequest(handle, act_dim);
  const auto end = Clock::now() + std::chrono::duration<double>(seconds);
  out->step_us.reserve(100000);
  while (Clock::now() < end) {
    const Clock::time_point begin = Clock::now();
    try {
      const v1::Reply reply = client->Call(step);
      out->step_us.push_back(
          std::chrono::duration<double, std::micro>(Clock::now() - begin).count());
      const v1::StepReply& r = reply.step();
      if ((r.terminated_size() > 0 && r.terminated(0)) ||
          (r.truncated_size() > 0 && r.truncated(0))) {
        client->Call(ResetRequest(handle));
      }
    } catch (const Error& e) {
      if (out->errors++ == 0) out->first_error = e.what();
    }
  }
}

struct HeavyRun {
  std::atomic<int> steps{0};
  std::atomic<int> demonstrations{0};
  std::atomic<int> errors{0};
  std::string first_error;  // written by the Step thread only
};

}  // namespace

BenchResult RunNoisyNeighbour(const BenchContext& context) {
  const double alone_s = context.quick ? 1.0 : 3.0;
  const double loaded_s = context.quick ? 3.0 : 10.0;

  Client light(context.endpoint, context.client);
  const v1::Reply made = light.Call(MakeRequest(kLightEnv, 1, 1));
  const uint64_t handle = made.make().handle();
  const int act_dim = static_cast<int>(made.make().spec().action_space().shape(0));
  light.Call(ResetRequest(handle));

  Progress(context,
           "noisy_neighbour: the light client alone for " + FormatFixed(alone_s, 0) + " s");
  LightRun alone;
  RunLight(&light, handle, act_dim, alone_s, &alone);

  // the heavy client: one socket for its Steps, one for its Demonstrates
  Progress(context, "noisy_neighbour: a heavy client (" + std::to_string(kHeavyStepEnvs) + " " +
                        kHeavyStepEnv + " envs a Step, Demonstrate of " +
                        std::to_string(kHeavyEpisodes) + " x " + FormatFixed(kHeavyDurationS, 0) +
                        " s) beside it for " + FormatFixed(loaded_s, 0) + " s");
  HeavyRun heavy;
  std::atomic<bool> stop{false};
  std::atomic<bool> heavy_ready{false};
  std::thread stepper([&] {
    try {
      Client client(context.endpoint, context.client);
      const v1::Reply big = client.Call(MakeRequest(kHeavyStepEnv, kHeavyStepEnvs, 2), 120.0);
      const uint64_t h = big.make().handle();
      const int n = kHeavyStepEnvs * static_cast<int>(big.make().spec().action_space().shape(0));
      client.Call(ResetRequest(h), 120.0);
      heavy_ready = true;
      v1::Request step = StepRequest(h, n);
      v1::Reply reply;
      while (!stop.load()) {
        client.CallInto(&step, &reply, 120.0);
        ++heavy.steps;
      }
      client.CloseHandle(h);
    } catch (const Error& e) {
      if (heavy.errors++ == 0) heavy.first_error = e.what();
      heavy_ready = true;
    }
  });
  std::thread demonstrator([&] {
    try {
      Client client(context.endpoint, context.client);
      v1::Request request;
      v1::Demonstrate* d = request.mutable_demonstrate();
      d->set_env_id(kLightEnv);
      d->set_teacher_id("bangbang-pd");
      d->set_episodes(kHeavyEpisodes);
      d->set_duration_s(kHeavyDurationS);
      d->set_seed(3);
      while (!stop.load()) {
        client.Call(request, 600.0);
        ++heavy.demonstrations;
      }
    } catch (const Error&) {
      ++heavy.errors;
    }
  });
  while (!heavy_ready.load()) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // both heavy requests run
  LightRun loaded;
  RunLight(&light, handle, act_dim, loaded_s, &loaded);
  stop = true;
  stepper.join();
  demonstrator.join();
  light.CloseHandle(handle);

  const double p50_alone = Quantile(alone.step_us, 0.50);
  const double p99_alone = Quantile(alone.step_us, 0.99);
  const double p50 = Quantile(loaded.step_us, 0.50);
  const double p99 = Quantile(loaded.step_us, 0.99);
  const double max_us = loaded.step_us.empty()
                            ? 0.0
                            : *std::max_element(loaded.step_us.begin(), loaded.step_us.end());
  const int errors = alone.errors + loaded.errors;
  const std::string first_error =
      !alone.first_error.empty() ? alone.first_error : loaded.first_error;
  BenchResult result;
  result.json = {
      {"light_env_id", kLightEnv},
      {"heavy_step", std::to_string(kHeavyStepEnvs) + " x " + kHeavyStepEnv},
      {"heavy_demonstrate", std::to_string(kHeavyEpisodes) + " x " +
                                FormatFixed(kHeavyDurationS, 0) + " s of " + kLightEnv},
      {"seconds", loaded_s},
      {"light_steps", loaded.step_us.size()},
      {"light_errors", errors},
      {"alone_p50_us", p50_alone},
      {"alone_p99_us", p99_alone},
      {"p50_us", p50},
      {"p99_us", p99},
      {"max_us", max_us},
      {"ratio_p50", p50_alone > 0 ? p50 / p50_alone : 0.0},
      {"ratio_p99", p99_alone > 0 ? p99 / p99_alone : 0.0},
      {"heavy_steps", heavy.steps.load()},
      {"heavy_demonstrations", heavy.demonstrations.load()},
      {"heavy_errors", heavy.errors.load()},
      {"target", "light p99 <= 20 ms, 0 light errors"},
      {"meets_target", errors == 0 && p99 <= kTargetP99Ms * 1000.0},
  };
  if (!first_error.empty()) result.json["first_error"] = first_error;
  if (!heavy.first_error.empty()) result.json["heavy_first_error"] = heavy.first_error;
  result.summary = {
      "noisy_neighbour: light Step p50 " + FormatFixed(p50 / 1000.0, 2) + " ms, p99 " +
          FormatFixed(p99 / 1000.0, 2) + " ms (alone " + FormatFixed(p50_alone / 1000.0, 2) +
          " / " + FormatFixed(p99_alone / 1000.0, 2) + " ms: ratio " +
          FormatFixed(p50_alone > 0 ? p50 / p50_alone : 0.0, 1) + " / " +
          FormatFixed(p99_alone > 0 ? p99 / p99_alone : 0.0, 1) + "), " + std::to_string(errors) +
          " light errors, while the heavy client ran " + std::to_string(heavy.steps.load()) +
          " Steps and " + std::to_string(heavy.demonstrations.load()) +
          " Demonstrates (target p99 <= 20 ms)" +
          (first_error.empty() ? "" : "; first error: " + first_error),
  };
  return result;
}

}  // namespace bench
}  // namespace demogym
