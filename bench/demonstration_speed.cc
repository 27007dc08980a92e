// Demonstration speed (docs/design.md §10): simulated seconds of teacher
// demonstrations per wall second per core, through the server's Demonstrate
// call, and the same episodes run in-process on the same threads as the
// baseline. Target: >= 500 simulated s per wall s per core.
//
// One round is one Demonstrate request of 4 x threads episodes (about 0.2 s
// wall) and the same episodes in-process; rounds alternate the two sides so
// that drift and the load of other processes hit both alike, and the
// medians are reported.
#include <algorithm>
#include <chrono>
#include <thread>
#include <vector>

#include "bench/bench.h"
#include "clients/cpp/client.h"
#include "clients/cpp/demonstrations.h"
#include "envs/common/registry.h"
#include "teachers/common/parallel_episodes.h"

namespace demogym {
namespace bench {

BenchResult RunDemonstrationSpeed(const BenchContext& context) {
  // seed 001 experiment e1's job: bangbang-pd, 1 deg sensor noise, 0.1 N^2,
  // as many threads as the server runs episodes on
  const double duration_s = context.quick ? 20.0 : 50.0;
  const int rounds = context.quick ? 4 : 9;
  Client client(context.endpoint, context.client);
  int threads = static_cast<int>(client.ListEnvs().limits.threads());
  if (threads <= 0) threads = std::max(1u, std::thread::hardware_concurrency());
  DemonstrationJob job;
  job.env_id = "CartPoleSwingUp-v0";
  job.options = {{"sensor_noise_deg", 1.0}, {"actuator_noise_power", 0.1}};
  job.teacher_id = "bangbang-pd";
  job.episodes = 4 * threads;
  job.duration_s = duration_s;
  job.episodes_per_request = job.episodes;
  job.progress = false;

  // the same episodes in-process: seeds 0.., the fixed start, on `threads` threads
  Options options = job.options;
  options["max_episode_steps"] = duration_s / 0.01;
  std::vector<EpisodeStart> starts;
  for (int k = 0; k < job.episodes; ++k) {
    starts.push_back({static_cast<uint64_t>(k), true, Eigen::Vector4d(0, 0, M_PI, 0)});
  }
  const auto run_local = [&] {
    RunEpisodes([&] { return BuiltinEnvs().Make(job.env_id, options); },
                [&](const Env& env) { return BuiltinTeachers().Make(job.teacher_id, env, {}); },
                starts, threads);
  };

  // warm up both sides, then alternate rounds; speeds in simulated s per
  // wall s per core
  Progress(context, "demonstration_speed: " + std::to_string(rounds) + " rounds of " +
                        std::to_string(job.episodes) + " x " + FormatFixed(duration_s, 0) +
                        " s demonstrations through the server and in-process");
  CollectDemonstrations(&client, job);
  run_local();
  const double simulated = job.episodes * duration_s;
  std::vector<double> server_speeds;
  std::vector<double> local_speeds;
  for (int round = 0; round < rounds; ++round) {
    const auto t0 = std::chrono::steady_clock::now();
    CollectDemonstrations(&client, job);
    server_speeds.push_back(simulated / SecondsSince(t0) / threads);
    const auto t1 = std::chrono::steady_clock::now();
    run_local();
    local_speeds.push_back(simulated / SecondsSince(t1) / threads);
  }

  const double server_speed = Median(server_speeds);
  const double local_speed = Median(local_speeds);
  BenchResult result;
  result.json = {{"server_sim_s_per_wall_s_per_core", server_speed},
                 {"inprocess_sim_s_per_wall_s_per_core", local_speed},
                 {"ratio", server_speed / local_speed},
                 {"target", ">=500 sim s per wall s per core, ratio >=0.9"},
                 {"episodes", job.episodes},
                 {"duration_s", duration_s},
                 {"cores", threads},
                 {"rounds", rounds}};
  result.summary.push_back(
      "demonstration speed: " + FormatFixed(server_speed, 0) +
      " simulated s per wall s per core through the server, " + FormatFixed(local_speed, 0) +
      " in-process, ratio " + FormatFixed(server_speed / local_speed, 2) + " (target >= 500, ratio >= 0.9; " +
      std::to_string(job.episodes) + " x " + FormatFixed(duration_s, 0) + " s, " +
      std::to_string(threads) + " cores, median of " + std::to_string(rounds) + " rounds)");
  return result;
}

}  // namespace bench
}  // namespace demogym
