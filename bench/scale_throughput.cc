// Scale-out (docs/design.md §11.10): Demonstrate throughput of two servers of
// one worker thread each behind one Client, against one such server, in the
// same run. Target: >= 1.8x. Both servers run in this process on loopback,
// so the ratio also needs two free cores.
#include <chrono>
#include <memory>

#include "bench/bench.h"
#include "clients/cpp/client.h"
#include "clients/cpp/demonstrations.h"
#include "envs/common/registry.h"
#include "server/server.h"

namespace demogym {
namespace bench {
namespace {

// Wall seconds of `job` through a client of `endpoints`, after a warm-up.
double CollectSeconds(const std::string& endpoints, const BenchContext& context,
                      const DemonstrationJob& job) {
  Client client(endpoints, context.client);
  DemonstrationJob warm = job;
  warm.episodes = 2;
  CollectDemonstrations(&client, warm);
  const auto t0 = std::chrono::steady_clock::now();
  CollectDemonstrations(&client, job);
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

BenchResult RunScaleThroughput(const BenchContext& context) {
  // two loopback servers of one worker thread each, log off
  std::unique_ptr<Server> servers[2];
  for (std::unique_ptr<Server>& server : servers) {
    ServerConfig config;
    config.bind = "tcp://127.0.0.1:*";
    config.log = false;
    config.threads = 1;
    server = std::make_unique<Server>(config, BuiltinEnvs());
    server->Start();
  }
  DemonstrationJob job;
  job.env_id = "CartPoleSwingUp-v0";
  job.options = {{"sensor_noise_deg", 1.0}, {"actuator_noise_power", 0.1}};
  job.teacher_id = "bangbang-pd";
  job.episodes = context.quick ? 8 : 16;
  job.duration_s = context.quick ? 10.0 : 25.0;
  job.progress = false;
  Progress(context, "scale_throughput: " + std::to_string(job.episodes) + " x " +
                        FormatFixed(job.duration_s, 0) +
                        " s demonstrations, 1 server then 2 servers (1 thread each)");
  const double one = CollectSeconds(servers[0]->endpoint(), context, job);
  const double two =
      CollectSeconds(servers[0]->endpoint() + "," + servers[1]->endpoint(), context, job);
  for (std::unique_ptr<Server>& server : servers) server->Stop();

  const double simulated = job.episodes * job.duration_s;
  const double ratio = one / two;
  BenchResult result;
  result.json = {{"one_server_sim_s_per_wall_s", simulated / one},
                 {"two_servers_sim_s_per_wall_s", simulated / two},
                 {"ratio", ratio},
                 {"target", ">=1.8"},
                 {"episodes", job.episodes},
                 {"duration_s", job.duration_s}};
  result.summary.push_back(
      "scale-out: 2 servers behind one client " + FormatFixed(ratio, 2) +
      "x the Demonstrate throughput of 1 (target >= 1.8; " + FormatFixed(simulated / one, 0) +
      " vs " + FormatFixed(simulated / two, 0) + " simulated s per wall s, " +
      std::to_string(job.episodes) + " x " + FormatFixed(job.duration_s, 0) + " s, 1 thread each)");
  return result;
}

}  // namespace bench
}  // namespace demogym
