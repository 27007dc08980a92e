// Training speed (docs/design.md §10): Levenberg-Marquardt on cartpole-t2-rand10's
// data (10 energy-lqr demonstrations of 50 s from random starts, about
// 50,000 samples; a 4-5-1 tansig/purelin net, 500 epochs) against
// scikit-learn's MLPRegressor (lbfgs, the same hidden layer) trained until it
// reaches the same training MSE, in the same run. Ratio = sklearn / ours.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <thread>

#include "bench/bench.h"
#include "envs/common/registry.h"
#include "learners/behavioural_cloning.h"
#include "teachers/common/parallel_episodes.h"

namespace demogym {
namespace bench {

BenchResult RunTraining(const BenchContext& context) {
  // the data, recorded in-process (seed 001's teacher-2 job, random starts)
  const int demos = context.quick ? 4 : 10;
  const Options options = {
      {"sensor_noise_deg", 0.1}, {"actuator_noise_power", 0.05}, {"max_episode_steps", 5000.0}};
  std::vector<EpisodeStart> starts;
  for (int k = 0; k < demos; ++k) starts.push_back({static_cast<uint64_t>(k), false, {}});
  Progress(context, "training: recording " + std::to_string(demos) + " demonstrations");
  Dataset d;
  d.env_id = "CartPoleSwingUpHome-v0";
  std::unique_ptr<Env> env = BuiltinEnvs().Make(d.env_id, options);
  d.observation_space = env->spec().observation_space;
  d.action_space = env->spec().action_space;
  d.provenance = {{"observation_names", d.observation_space.names},
                  {"action_names", d.action_space.names}};
  d.episodes = RunEpisodes([&] { return BuiltinEnvs().Make(d.env_id, options); },
                           [](const Env& e) { return BuiltinTeachers().Make("energy-lqr", e, {}); },
                           starts, std::max(1u, std::thread::hardware_concurrency()));

  // ours: 500 epochs of LM
  BcOptions bc;
  bc.epochs = 500;
  bc.goal = 0.05;
  Progress(context, "training: Levenberg-Marquardt, 4-5-1, 500 epochs");
  const BcResult ours = TrainBehaviouralCloning(d, bc);

  // the baseline on the same samples, to the same training MSE
  const std::string data_path = "/tmp/demogym_bench_training_" + std::to_string(getpid()) + ".bin";
  {
    std::ofstream out(data_path, std::ios::binary);
    const int64_t header[3] = {ours.samples, 4, 1};
    out.write(reinterpret_cast<const char*>(header), sizeof(header));
    for (const Trajectory& t : d.episodes) {
      for (int s = 0; s < t.steps(); ++s) {
        out.write(reinterpret_cast<const char*>(t.observations.row(s).eval().data()), 4 * 8);
      }
    }
    for (const Trajectory& t : d.episodes) {
      out.write(reinterpret_cast<const char*>(t.actions.data()), t.steps() * 8);
    }
  }
  Progress(context, "training: scikit-learn MLPRegressor (lbfgs) to MSE " +
                        FormatFixed(ours.training.mse_final, 4));
  const std::string command = "/usr/bin/python3 " + std::string(DEMOGYM_SOURCE_DIR) +
                              "/bench/sklearn_baseline.py " + data_path + " " +
                              std::to_string(ours.training.mse_final) + " 5 " +
                              (context.quick ? "2000" : "20000") + " 2>&1";
  std::string output;
  if (FILE* pipe = popen(command.c_str(), "r")) {
    char buffer[4096];
    size_t n = 0;
    while ((n = fread(buffer, 1, sizeof(buffer), pipe)) > 0) output.append(buffer, n);
    pclose(pipe);
  }
  std::remove(data_path.c_str());

  BenchResult result;
  result.json = {{"samples", ours.samples},
                 {"lm_seconds", ours.train_seconds},
                 {"lm_epochs", ours.training.epochs},
                 {"lm_mse", ours.training.mse_final},
                 {"target", "<= 5 s for about 50,000 samples x 500 epochs"}};
  std::string line = "training: LM " + FormatFixed(ours.train_seconds, 2) + " s for " +
                     std::to_string(ours.samples) + " samples x " +
                     std::to_string(ours.training.epochs) + " epochs (MSE " +
                     FormatFixed(ours.training.mse_final, 4) + ")";
  try {
    const nlohmann::json sk = nlohmann::json::parse(output.substr(output.rfind('{')));
    result.json["sklearn"] = sk;
    result.json["ratio"] = sk["seconds"].get<double>() / ours.train_seconds;
    line += "; sklearn lbfgs " + FormatFixed(sk["seconds"].get<double>(), 2) + " s to MSE " +
            FormatFixed(sk["mse"].get<double>(), 4) +
            (sk["reached"].get<bool>() ? "" : " (not reached)") + ", ratio sklearn/ours " +
            FormatFixed(sk["seconds"].get<double>() / ours.train_seconds, 2);
  } catch (const std::exception&) {
    result.json["sklearn"] = {{"error", "baseline did not run (python3-sklearn missing?)"},
                              {"output", output}};
    line += "; sklearn baseline unavailable";
  }
  result.summary.push_back(line);
  return result;
}

}  // namespace bench
}  // namespace demogym
