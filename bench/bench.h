// Benchmarks of docs/design.md §10. Each entry measures demogym against a baseline
// taken in the same run and reports the ratio, so the numbers compare across
// machines. An entry is one function in its own file plus one line in
// BenchEntries() (bench/bench.cc).
#ifndef DEMOGYM_BENCH_BENCH_H_
#define DEMOGYM_BENCH_BENCH_H_

#include <chrono>
#include <functional>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "clients/cpp/client.h"

namespace demogym {
namespace bench {

struct BenchContext {
  std::string endpoint;              // the server under test
  bool quick = false;                // a shorter run (less stable numbers)
  std::ostream* progress = nullptr;  // progress lines (stderr), may be null
  ClientConfig client;               // timeouts, CURVE keys of the entries' clients
};

struct BenchResult {
  nlohmann::json json;               // the entry's object in the `bench --json` output
  std::vector<std::string> summary;  // human-readable lines
};

struct BenchEntry {
  std::string name;  // key in the JSON output, e.g. "step_latency"
  std::string description;
  std::function<BenchResult(const BenchContext&)> run;
  std::string group;  // --only GROUP runs every entry of the group (e.g. "scale")
};

// True when `--only name` selects `entry`: its name or its group.
bool Selects(const BenchEntry& entry, const std::string& name);
// Every benchmark, in report order.
const std::vector<BenchEntry>& BenchEntries();

// Runs the entries named in `names` (by name or group; all when empty) in report order and
// returns (name, result) pairs. Throws NotFound on an unknown name.
std::vector<std::pair<std::string, BenchResult>> RunBenchmarks(
    const BenchContext& context, const std::vector<std::string>& names = {});

// ---- entries ----
// Single-env Step round trip ÷ raw ZeroMQ DEALER<->ROUTER ping-pong of the
// same payload sizes over the same transport.
BenchResult RunStepLatency(const BenchContext& context);
// Env-steps/s with 256 envs in one vector handle ÷ the same envs stepped
// in-process on as many threads as the server has workers.
BenchResult RunBatchThroughput(const BenchContext& context);
// Env-steps/s of 256 envs stepped as two asynchronous halves of 128
// (RemoteEnvPool) ÷ the same envs in-process (docs/design.md §2.5.1).
BenchResult RunAsyncThroughput(const BenchContext& context);
// 200 µs of client compute per half-step: the double-buffered loop ÷ the
// synchronous one, on 16 and 256 envs.
BenchResult RunAsyncPolicy(const BenchContext& context);
// Simulated seconds of demonstrations per wall second per core through the
// server's Demonstrate call, beside the same episodes run in-process.
BenchResult RunDemonstrationSpeed(const BenchContext& context);
// Levenberg-Marquardt on cartpole-t2-rand10's data beside scikit-learn's
// MLPRegressor (lbfgs) trained to the same training MSE.
BenchResult RunTraining(const BenchContext& context);

// 32 clients, each stepping its own 4-env vector handle for 10 s (2 s
// quick): errors (0 expected), Step p50/p99, and p50 ÷ one client's p50.
BenchResult RunLoad(const BenchContext& context);
// A light client's single-env Step p50/p99 while a heavy client runs the
// largest Step and Demonstrate the default limits allow, and as a ratio to
// its latency alone (target p99 <= 20 ms, no failed light request).
BenchResult RunNoisyNeighbour(const BenchContext& context);
// The C++ client's env-steps/s of 16- and 256-env handles and its single
// Step round trip (the baseline of bench/python_bench.py).
BenchResult RunClientStep(const BenchContext& context);
// bench/python_bench.py: the Python client ÷ the C++ client and Gymnasium.
BenchResult RunPython(const BenchContext& context);

// Demonstrate throughput of 2 servers (1 thread each) behind one client ÷ 1
// server (group "scale").
BenchResult RunScaleThroughput(const BenchContext& context);
// MB/s of MergeDatasets over 4 shards of 200 cart-pole-sized episodes, fsync
// included, beside a plain write + fsync of the same bytes (group "scale").
BenchResult RunMergeSpeed(const BenchContext& context);
// FlexArm-v0 env-steps/s in-process ÷ CartPoleSwingUp-v0's, and the wall
// time of one 900-step episode (target < 0.5 s).
BenchResult RunFlexArmSpeed(const BenchContext& context);

// ---- helpers shared by entries ----
double Median(std::vector<double> values);
// The q-quantile (0..1) of `values` (nearest rank).
double Quantile(std::vector<double> values, double q);
// Writes "bench: <line>" to the progress stream, if any.
void Progress(const BenchContext& context, const std::string& line);
// Fixed-point rendering with `digits` decimals.
std::string FormatFixed(double value, int digits);
// Wall seconds since `start` on the steady clock.
double SecondsSince(std::chrono::steady_clock::time_point start);

}  // namespace bench
}  // namespace demogym

#endif  // DEMOGYM_BENCH_BENCH_H_
