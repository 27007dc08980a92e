#include "teachers/common/evaluation.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <thread>

#include "envs/common/status.h"

namespace demogym {

ExecutionProtocol ParseExecutionProtocol(const std::string& text) {
  ExecutionProtocol p;
  p.text = text;
  if (text == "grid36") return p;
  const std::string prefix = "random:";
  if (text.compare(0, prefix.size(), prefix) == 0) {
    const std::string rest = text.substr(prefix.size());
    const size_t comma = rest.find(',');
    try {
      size_t used = 0;
      const long n = std::stol(rest.substr(0, comma), &used);
      if (used != comma || comma == std::string::npos) throw std::invalid_argument("n");
      const std::string seed_text = rest.substr(comma + 1);
      const unsigned long long seed = std::stoull(seed_text, &used);
      if (used != seed_text.size() || seed_text[0] == '-') throw std::invalid_argument("seed");
      if (n < 1 || n > 100000) {
        throw InvalidArgument("protocol '" + text + "': N must be 1..100000");
      }
      p.grid = false;
      p.episodes = static_cast<int>(n);
      p.seed = seed;
      return p;
    } catch (const std::logic_error&) {
      // fall through to the usage error
    }
  }
  throw InvalidArgument("unknown execution protocol '" + text +
                        "'; use grid36 or random:N,SEED (e.g. random:100,7)");
}

EvaluationResult RunExecutionProtocol(const EnvMaker& make_env,
                                      const ControllerMaker& make_controller,
                                      const ExecutionProtocol& protocol, uint64_t seed, int threads,
                                      bool keep_trajectories) {
  // the episodes: start state (or none) and seed each
  std::unique_ptr<Env> probe = make_env();
  std::vector<Eigen::VectorXd> starts;
  std::vector<uint64_t> seeds;
  if (protocol.grid) {
    starts = probe->ExecutionGrid();
    for (size_t k = 0; k < starts.size(); ++k) seeds.push_back(seed + k);
  } else {
    for (int k = 0; k < protocol.episodes; ++k) seeds.push_back(protocol.seed + k);
  }
  const int n = static_cast<int>(seeds.size());
  EvaluationResult result;
  result.outcomes.resize(n);

  // episodes are independent: hand them out to the threads
  std::atomic<int> next{0};
  std::exception_ptr failure;
  std::atomic<bool> failed{false};
  auto work = [&](std::unique_ptr<Env> env) {
    try {
      if (env == nullptr) env = make_env();
      std::unique_ptr<Controller> controller = make_controller(*env);
      for (int k = next++; k < n && !failed; k = next++) {
        const Eigen::VectorXd* start = protocol.grid ? &starts[k] : nullptr;
        Trajectory t = RunEpisode(env.get(), controller.get(), seeds[k], start);
        EpisodeOutcome& o = result.outcomes[k];
        o.index = k;
        o.seed = seeds[k];
        o.initial_state = t.initial_state;
        o.success = t.success;
        o.terminated = !t.terminations.empty() && t.terminations.back();
        o.steps = t.steps();
        o.total_reward = t.rewards.sum();
        const int w = std::min<int>(env->success_window_steps(), t.steps());
        o.final_window_mean = t.states.bottomRows(std::max(w, 1)).colwise().mean().transpose();
        if (keep_trajectories) o.trajectory = std::move(t);
      }
    } catch (...) {
      if (!failed.exchange(true)) failure = std::current_exception();
    }
  };
  const int workers = std::max(1, std::min(threads, n));
  std::vector<std::thread> pool;
  for (int i = 1; i < workers; ++i) pool.emplace_back(work, nullptr);
  work(std::move(probe));
  for (std::thread& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);

  for (const EpisodeOutcome& o : result.outcomes) result.successes += o.success;
  result.success_rate = n > 0 ? static_cast<double>(result.successes) / n : 0.0;
  return result;
}

}  // namespace demogym
