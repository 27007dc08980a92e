#include "bench/bench.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "core/status.h"

namespace demogym {
namespace bench {

bool Selects(const BenchEntry& entry, const std::string& name) {
  return entry.name == name || (!entry.group.empty() && entry.group == name);
}

const std::vector<BenchEntry>& BenchEntries() {
  // one line per benchmark
  static const std::vector<BenchEntry>* const entries = new std::vector<BenchEntry>{
      {"step_latency",
       "single-env Step round trip / raw ZeroMQ ping-pong of the same "
       "payload",
       RunStepLatency, ""},
      {"batch_throughput",
       "env-steps/s of 256 envs through the server / the same envs "
       "in-process",
       RunBatchThroughput, ""},
      {"async_throughput",
       "env-steps/s of 256 envs as two asynchronous halves of 128 / the same envs in-process",
       RunAsyncThroughput, ""},
      {"async_policy",
       "200 us of client compute per half-step: double-buffered halves / synchronous steps",
       RunAsyncPolicy, ""},
      {"demonstration_speed",
       "simulated seconds of teacher demonstrations per wall second per core",
       RunDemonstrationSpeed, ""},
      {"training",
       "LM on cartpole-t2-rand10's data / scikit-learn MLPRegressor (lbfgs) to the same MSE",
       RunTraining, ""},
      {"load", "32 concurrent clients stepping their own vector envs: errors, p50/p99 latency",
       RunLoad, ""},
      {"noisy_neighbour",
       "a light client's single Step p50/p99 while a heavy client runs the largest Step and "
       "Demonstrate / alone",
       RunNoisyNeighbour, ""},
      {"scale_throughput", "Demonstrate throughput of 2 servers behind one client / 1 server",
       RunScaleThroughput, "scale"},
      {"merge_speed", "demogym merge of 4 shards in MB/s, fsync included / a plain write + fsync",
       RunMergeSpeed, "scale"},
      {"client_step", "the C++ client's env-steps/s of 16 and 256 envs, single Step", RunClientStep,
       ""},
      {"python", "the Python client / the C++ client and Gymnasium (bench/python_bench.py)",
       RunPython, ""},
      {"flexarm_speed",
       "FlexArm-v0 env-steps/s in-process beside the cart-pole's, 900-step episode wall time",
       RunFlexArmSpeed, ""},
  };
  return *entries;
}

std::vector<std::pair<std::string, BenchResult>> RunBenchmarks(
    const BenchContext& context, const std::vector<std::string>& names) {
  // check the names first so that a typo fails before any work
  const std::vector<BenchEntry>& entries = BenchEntries();
  for (const std::string& name : names) {
    const bool known = std::any_of(entries.begin(), entries.end(),
                                   [&](const BenchEntry& entry) { return Selects(entry, name); });
    if (!known) {
      std::string list;
      for (const BenchEntry& entry : entries) list += " " + entry.name;
      throw NotFound("unknown benchmark '" + name + "'; known:" + list);
    }
  }
  std::vector<std::pair<std::string, BenchResult>> results;
  for (const BenchEntry& entry : entries) {
    if (!names.empty() && std::none_of(names.begin(), names.end(), [&](const std::string& name) {
          return Selects(entry, name);
        })) {
      continue;
    }
    Progress(context, "running " + entry.name + " (" + entry.description + ")");
    results.emplace_back(entry.name, entry.run(context));
  }
  return results;
}

double Median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const std::size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + mid, values.end());
  const double upper = values[mid];
  if (values.size() % 2 == 1) return upper;
  const double lower = *std::max_element(values.begin(), values.begin() + mid);
  return 0.5 * (lower + upper);
}

double Quantile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  const std::size_t k =
      std::min(values.size() - 1, static_cast<std::size_t>(std::ceil(q * values.size())) - 1);
  std::nth_element(values.begin(), values.begin() + k, values.end());
  return values[k];
}

void Progress(const BenchContext& context, const std::string& line) {
  if (context.progress != nullptr) {
    *context.progress << "bench: " << line << std::endl;
  }
}

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::string FormatFixed(double value, int digits) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(digits) << value;
  return out.str();
}

}  // namespace bench
}  // namespace demogym
