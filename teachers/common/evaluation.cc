#include "teachers/common/evaluation.h"

#include <algorithm>

#include "core/status.h"
#include "teachers/common/mixing.h"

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

std::vector<Trajectory> RunEpisodes(const EnvMaker& make_env,
                                    const ControllerMaker& make_controller,
                                    const std::vector<EpisodeStart>& starts, int threads,
                                    const std::atomic<bool>* cancel) {
  // the controller alone: a mixture without a pupil
  return RunMixedEpisodes(make_env, make_controller, nullptr, 1.0, starts, threads, cancel);
}

int ProtocolEpisodes(const ExecutionProtocol& protocol, const Env& env) {
  return protocol.grid ? static_cast<int>(env.ExecutionGrid().size()) : protocol.episodes;
}

EpisodeRange ResolveEpisodeRange(const ExecutionProtocol& protocol, int total, uint64_t first,
                                 uint64_t count) {
  const uint64_t n = static_cast<uint64_t>(std::max(0, total));
  const uint64_t end = count == 0 ? n : first + count;
  if (first >= n || end > n) {
    throw InvalidArgument("the episode range [" + std::to_string(first) + ", " +
                          (count == 0 ? "end" : std::to_string(first + count)) +
                          ") is outside protocol " + protocol.text + "'s " + std::to_string(n) +
                          " episodes (0.." + std::to_string(n == 0 ? 0 : n - 1) + ")");
  }
  return {static_cast<int>(first), static_cast<int>(end - first)};
}

EvaluationResult RunExecutionProtocol(const EnvMaker& make_env,
                                      const ControllerMaker& make_controller,
                                      const ExecutionProtocol& protocol, uint64_t seed, int threads,
                                      bool keep_trajectories, const std::atomic<bool>* cancel,
                                      EpisodeRange range) {
  // the episodes k of the range: grid starts seeded seed + k, or random
  // starts seeded SEED + k
  std::vector<Eigen::VectorXd> grid;
  if (protocol.grid) grid = make_env()->ExecutionGrid();
  const int total = protocol.grid ? static_cast<int>(grid.size()) : protocol.episodes;
  range = ResolveEpisodeRange(protocol, total, static_cast<uint64_t>(range.first),
                              static_cast<uint64_t>(range.count));
  std::vector<EpisodeStart> starts;
  for (int k = range.first; k < range.first + range.count; ++k) {
    if (protocol.grid) {
      starts.push_back({seed + k, true, grid[k]});
    } else {
      starts.push_back({protocol.seed + k, false, {}});
    }
  }
  std::vector<Trajectory> trajectories =
      RunEpisodes(make_env, make_controller, starts, threads, cancel);

  // outcomes
  const int window = make_env()->success_window_steps();
  EvaluationResult result;
  result.outcomes.resize(starts.size());
  for (size_t k = 0; k < starts.size(); ++k) {
    Trajectory& t = trajectories[k];
    EpisodeOutcome& o = result.outcomes[k];
    o.index = range.first + static_cast<int>(k);
    o.seed = starts[k].seed;
    o.initial_state = t.initial_state;
    o.success = t.success;
    o.terminated = !t.terminations.empty() && t.terminations.back();
    o.steps = t.steps();
    o.total_reward = t.rewards.sum();
    const int w = std::max(1, std::min(window, t.steps()));
    o.final_window_mean = t.states.bottomRows(w).colwise().mean().transpose();
    if (keep_trajectories) o.trajectory = std::move(t);
    result.successes += o.success;
  }
  result.success_rate =
      starts.empty() ? 0.0 : static_cast<double>(result.successes) / starts.size();
  return result;
}

}  // namespace demogym
