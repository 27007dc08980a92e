// Client step (docs/design.md §10): the C++ client's side of the Python client's
// benchmark (bench/python_bench.py): env-steps/s of 16- and 256-env vector
// handles and the median single-env Step round trip, through the C++ client
// on the server under test. `python` runs bench/python_bench.py, which runs
// this entry (`demogym bench --only client_step --json`) between its own
// rounds and reports Python ÷ C++ on the same handle shapes.
#include <Eigen/Core>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "bench/bench.h"
#include "clients/cpp/client.h"
#include "core/random.h"

namespace demogym {
namespace bench {
namespace {

using Clock = std::chrono::steady_clock;

constexpr char kEnvId[] = "CartPoleSwingUp-v0";

// Env-steps/s of `num_envs` envs in one handle stepped for about `seconds`,
// with fixed uniform actions inside the action box.
double VectorRate(Client* client, int num_envs, double seconds) {
  RemoteVectorEnv envs(client, kEnvId, num_envs);
  envs.Reset({0});
  Rng rng(12345);
  const BoxSpace& box = envs.spec().action_space;
  Eigen::MatrixXd actions(num_envs, box.dim());
  for (int i = 0; i < num_envs; ++i) {
    for (int j = 0; j < box.dim(); ++j) actions(i, j) = rng.Uniform(box.low[j], box.high[j]);
  }
  for (int i = 0; i < 10; ++i) envs.Step(actions);  // warm-up
  const Clock::time_point start = Clock::now();
  double env_steps = 0.0;
  do {
    envs.Step(actions);
    env_steps += num_envs;
  } while (SecondsSince(start) < seconds);
  return env_steps / SecondsSince(start);
}

// The median single-env Step round trip in µs over `count` steps (an ended
// episode is reset, untimed).
double SingleStepUs(Client* client, int count) {
  RemoteEnv env(client, kEnvId);
  env.Reset(0);
  const Eigen::VectorXd action = Eigen::VectorXd::Zero(env.act_dim());
  std::vector<double> samples;
  for (int i = 0; i < count + 200; ++i) {
    const Clock::time_point start = Clock::now();
    const RemoteEnv::StepResult result = env.Step(action);
    if (i >= 200) samples.push_back(1e6 * SecondsSince(start));
    if (result.terminated || result.truncated) env.Reset();
  }
  return Median(samples);
}

}  // namespace

BenchResult RunClientStep(const BenchContext& context) {
  const double seconds = context.quick ? 0.3 : 1.0;
  Client client(context.endpoint, context.client);
  const double vec16 = VectorRate(&client, 16, seconds);
  const double vec256 = VectorRate(&client, 256, seconds);
  const double single_us = SingleStepUs(&client, context.quick ? 500 : 2000);
  BenchResult result;
  result.json = {{"vec16_steps_per_s", vec16},
                 {"vec256_steps_per_s", vec256},
                 {"single_step_us", single_us},
                 {"env_id", kEnvId}};
  result.summary = {"client step (C++ client): make_vec(16) " + FormatFixed(vec16, 0) +
                    " env-steps/s, make_vec(256) " + FormatFixed(vec256, 0) +
                    " env-steps/s, single step " + FormatFixed(single_us, 1) + " us"};
  return result;
}

BenchResult RunPython(const BenchContext& context) {
  // bench/python_bench.py against the same server, with this binary as its
  // C++ side; it prints its JSON object last
  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  const std::string command = "/usr/bin/python3 " + std::string(DEMOGYM_SOURCE_DIR) +
                              "/bench/python_bench.py --json --demogym '" + self +
                              "' --endpoint '" + context.endpoint + "'" +
                              (context.quick ? " --quick" : "") + " 2>&1";
  std::string output;
  if (FILE* pipe = popen(command.c_str(), "r")) {
    char buffer[4096];
    std::size_t n = 0;
    while ((n = fread(buffer, 1, sizeof(buffer), pipe)) > 0) output.append(buffer, n);
    pclose(pipe);
  }
  BenchResult result;
  try {
    result.json = nlohmann::json::parse(output.substr(output.rfind("\n{") + 1));
    for (const nlohmann::json& line : result.json["summary"]) {
      result.summary.push_back(line.get<std::string>());
    }
  } catch (const std::exception&) {
    result.json = {{"error", "bench/python_bench.py did not run"}, {"output", output}};
    result.summary = {"python: bench/python_bench.py did not run: " + output};
  }
  return result;
}

}  // namespace bench
}  // namespace demogym
