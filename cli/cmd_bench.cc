// `demogym bench`: the benchmarks of docs/design.md §10 as ratios against baselines
// measured in the same run.
#include <iostream>
#include <thread>

#include "bench/bench.h"
#include "cli/cli.h"

namespace demogym {
namespace cli {

extern const char kBenchUsage[] =
    "usage: demogym bench [--quick] [--only NAME ...] [common flags]\n"
    "\n"
    "Runs the benchmarks (a few seconds; --quick for a shorter run) against\n"
    "the embedded server or --endpoint and reports each as a ratio against a\n"
    "baseline measured in the same run:\n"
    "  step_latency      single-env Step round trip / raw ZeroMQ ping-pong\n"
    "                    of the same payload (target <= 1.15)\n"
    "  batch_throughput  env-steps/s of 256 envs through the server / the\n"
    "                    same envs in-process (target >= 0.9)\n"
    "  async_throughput  env-steps/s of 256 envs as two asynchronous halves of\n"
    "                    128 / the same envs in-process (target >= 0.95)\n"
    "  async_policy      200 us of client compute per half-step: the double-\n"
    "                    buffered loop / synchronous steps (target >= 1.3)\n"
    "  load              32 clients each stepping its own 4-env vector handle\n"
    "                    for 10 s (2 s with --quick): errors (target 0), Step\n"
    "                    p50/p99, p50 / one client's p50 in the same run\n"
    "  noisy_neighbour   a light client's single Step p50/p99 while a heavy\n"
    "                    client runs the largest Step and Demonstrate the\n"
    "                    default limits allow / alone (target p99 <= 20 ms)\n"
    "  scale_throughput  Demonstrate throughput of 2 servers (1 thread each)\n"
    "                    behind one client / 1 server (target >= 1.8)\n"
    "  python            the Python client / the C++ client (client_step) and\n"
    "                    Gymnasium's SyncVectorEnv (bench/python_bench.py)\n"
    "  --quick           a shorter run (default: the full one)\n"
    "  --only NAME       run only this benchmark or group, e.g. scale\n"
    "                    (repeatable; default: all)\n"
    "Common flags (--endpoint, --threads, --timeout, --tries, --curve-*, --json):\n"
    "demogym --help.\n";

int RunBench(const std::vector<std::string>& argv) {
  std::vector<FlagSpec> flags = SessionFlags();
  flags.push_back({"quick", false, false});
  flags.push_back({"only", true, true});
  const Args args(argv, flags);
  if (!args.positional().empty()) {
    throw UsageError("unexpected argument '" + args.positional().front() + "'");
  }
  const std::vector<std::string> only = args.GetAll("only");
  for (const std::string& name : only) {
    bool known = false;
    for (const bench::BenchEntry& entry : bench::BenchEntries()) {
      known = known || bench::Selects(entry, name);
    }
    if (!known) throw UsageError("--only: unknown benchmark '" + name + "'");
  }

  Session session(args);
  bench::BenchContext context;
  context.endpoint = session.endpoint();
  context.quick = args.Has("quick");
  context.progress = &std::cerr;
  context.client = session.client_config();
  bench::Progress(context, std::string("server ") + (session.embedded() ? "embedded at " : "at ") +
                               session.endpoint() + ", " +
                               std::to_string(std::thread::hardware_concurrency()) +
                               " hardware threads" + (context.quick ? ", quick" : ""));
  const std::vector<std::pair<std::string, bench::BenchResult>> results =
      bench::RunBenchmarks(context, only);

  if (args.Has("json")) {
    nlohmann::json out = nlohmann::json::object();
    for (const auto& [name, result] : results) {
      out[name] = result.json;
      out[name]["quick"] = context.quick;
    }
    std::cout << out.dump(2) << std::endl;
    return 0;
  }
  for (const auto& [name, result] : results) {
    (void)name;
    for (const std::string& line : result.summary) std::cout << line << "\n";
  }
  return 0;
}

}  // namespace cli
}  // namespace demogym
