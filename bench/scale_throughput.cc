// Scale-out (docs/design.md §11.10): Demonstrate throughput of two servers of
// one worker thread each behind one Client, against one such server, in the
// same run. Target: >= 1.8x. The servers are `demogym-server --threads 1`
// processes (the binary next to this one) on free loopback ports, so both
// sides have the same shape (servers as threads of this process gave less
// under load, decisions.md "Streaming"); without that binary they
// run in this process. The ratio needs two free cores.
#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <thread>

#include "bench/bench.h"
#include "clients/cpp/client.h"
#include "clients/cpp/demonstrations.h"
#include "core/status.h"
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

// A `demogym-server --threads 1 --quiet` process on a free loopback port;
// stopped (TERM, then KILL, by its PID) when destroyed, and killed with this
// process if that dies first.
class ServerProcess {
 public:
  explicit ServerProcess(const std::string& binary) {
    const char* argv[] = {binary.c_str(), "--bind", "tcp://127.0.0.1:*", "--threads", "1",
                          "--quiet",      nullptr};
    int fds[2];
    if (pipe(fds) != 0) throw Internal("scale_throughput: pipe failed");
    pid_ = fork();
    if (pid_ == 0) {
      prctl(PR_SET_PDEATHSIG, SIGKILL);
      dup2(fds[1], 2);
      close(fds[0]);
      close(fds[1]);
      execv(binary.c_str(), const_cast<char* const*>(argv));
      _exit(127);
    }
    close(fds[1]);
    // its first line names the endpoint: "demogym-server listening on E"
    std::string text;
    const std::string marker = "listening on ";
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    fcntl(fds[0], F_SETFL, O_NONBLOCK);
    while (pid_ > 0 && text.find('\n', text.find(marker)) == std::string::npos &&
           std::chrono::steady_clock::now() < deadline) {
      char buffer[256];
      const ssize_t n = read(fds[0], buffer, sizeof(buffer));
      if (n > 0) {
        text.append(buffer, n);
      } else if (n == 0) {
        break;  // it exited
      } else {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    }
    close(fds[0]);
    const size_t at = text.find(marker);
    if (pid_ < 0 || at == std::string::npos || text.find('\n', at) == std::string::npos) {
      Stop();
      throw Internal("scale_throughput: " + binary + " did not start: " + text);
    }
    endpoint_ = text.substr(at + marker.size(), text.find('\n', at) - at - marker.size());
  }
  ~ServerProcess() { Stop(); }
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;
  const std::string& endpoint() const { return endpoint_; }

 private:
  void Stop() {
    if (pid_ <= 0) return;
    kill(pid_, SIGTERM);
    int status = 0;
    for (int i = 0; i < 500 && waitpid(pid_, &status, WNOHANG) == 0; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (waitpid(pid_, &status, WNOHANG) == 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, &status, 0);
    }
    pid_ = -1;
  }
  pid_t pid_ = -1;
  std::string endpoint_;
};

}  // namespace

BenchResult RunScaleThroughput(const BenchContext& context) {
  // two loopback servers of one worker thread each, log off: processes
  // when demogym-server is next to this binary, else in this process
  const std::filesystem::path binary =
      std::filesystem::read_symlink("/proc/self/exe").parent_path() / "demogym-server";
  const bool processes = std::filesystem::exists(binary);
  std::unique_ptr<ServerProcess> process[2];
  std::unique_ptr<Server> servers[2];
  std::string endpoints[2];
  for (int i = 0; i < 2; ++i) {
    if (processes) {
      process[i] = std::make_unique<ServerProcess>(binary.string());
      endpoints[i] = process[i]->endpoint();
      continue;
    }
    ServerConfig config;
    config.bind = "tcp://127.0.0.1:*";
    config.log = false;
    config.threads = 1;
    servers[i] = std::make_unique<Server>(config, BuiltinEnvs());
    servers[i]->Start();
    endpoints[i] = servers[i]->endpoint();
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
                        " s demonstrations, 1 server then 2 servers (1 thread each, " +
                        (processes ? "processes)" : "threads of this process)"));
  const double one = CollectSeconds(endpoints[0], context, job);
  const double two = CollectSeconds(endpoints[0] + "," + endpoints[1], context, job);
  for (int i = 0; i < 2; ++i) {
    process[i].reset();
    if (servers[i]) servers[i]->Stop();
  }

  const double simulated = job.episodes * job.duration_s;
  const double ratio = one / two;
  BenchResult result;
  result.json = {{"one_server_sim_s_per_wall_s", simulated / one},
                 {"two_servers_sim_s_per_wall_s", simulated / two},
                 {"ratio", ratio},
                 {"target", ">=1.8"},
                 {"servers", processes ? "processes" : "threads"},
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
