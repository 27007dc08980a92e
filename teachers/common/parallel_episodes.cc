#include "teachers/common/parallel_episodes.h"

#include <algorithm>
#include <exception>
#include <string>
#include <thread>

#include "core/status.h"
#include "teachers/common/mixing.h"
#include "teachers/common/rollout.h"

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

void RunEpisodesEach(const EnvMaker& make_env, const ControllerMaker& make_teacher,
                     const ControllerMaker& make_pupil, double beta,
                     const std::vector<EpisodeStart>& starts, int threads,
                     const std::atomic<bool>* cancel, const EpisodeDone& done) {
  // an invariant: beta was checked where it entered (CheckMixing)
  if (!MixingIsValid(beta, static_cast<bool>(make_pupil))) {
    throw Internal("RunEpisodesEach got beta " + std::to_string(beta) +
                   (make_pupil ? "" : " without a pupil") +
                   ", unchecked where it entered (CheckMixing)");
  }
  const int n = static_cast<int>(starts.size());
  // episodes are independent: hand them out to the threads in order
  std::atomic<int> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr failure;
  auto work = [&] {
    try {
      std::unique_ptr<Env> env = make_env();
      std::unique_ptr<Controller> teacher = make_teacher(*env);
      std::unique_ptr<Controller> pupil = make_pupil ? make_pupil(*env) : nullptr;
      for (int k = next++; k < n && !failed; k = next++) {
        if (cancel != nullptr && cancel->load()) {
          throw FailedPrecondition("the job was cancelled (server shutting down)");
        }
        const EpisodeStart& s = starts[k];
        const Eigen::VectorXd* state = s.has_state ? &s.state : nullptr;
        done(k, pupil ? RunMixedEpisode(env.get(), teacher.get(), pupil.get(), beta, s.seed, state)
                      : RunEpisode(env.get(), teacher.get(), s.seed, state));
      }
    } catch (...) {
      if (!failed.exchange(true)) failure = std::current_exception();
    }
  };
  const int workers = std::max(1, std::min(threads, n));
  std::vector<std::thread> pool;
  for (int i = 1; i < workers; ++i) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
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

EvaluationResult RunExecutionProtocol(
    const EnvMaker& make_env, const ControllerMaker& make_controller,
    const ExecutionProtocol& protocol, uint64_t seed, int threads, bool keep_trajectories,
    const std::atomic<bool>* cancel, EpisodeRange range,
    const std::function<void(int i, const Trajectory& episode)>& on_trajectory) {
  // the episodes k of the range: grid starts seeded seed + k, or random
  // starts seeded SEED + k
  std::unique_ptr<Env> probe = make_env();
  std::vector<Eigen::VectorXd> grid;
  if (protocol.grid) grid = probe->ExecutionGrid();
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

  // run, and score each episode on its thread as it ends
  const int window = probe->success_window_steps();
  probe.reset();
  EvaluationResult result;
  result.outcomes.resize(starts.size());
  RunEpisodesEach(make_env, make_controller, nullptr, 1.0, starts, threads, cancel,
                  [&](int i, Trajectory&& t) {
                    if (on_trajectory) on_trajectory(i, t);
                    EpisodeOutcome& o = result.outcomes[i];
                    o.index = range.first + i;
                    o.seed = starts[i].seed;
                    o.initial_state = t.initial_state;
                    o.success = t.success;
                    o.terminated = !t.terminations.empty() && t.terminations.back();
                    o.steps = t.steps();
                    o.total_reward = t.rewards.sum();
                    const int w = std::max(1, std::min(window, t.steps()));
                    o.final_window_mean = t.states.bottomRows(w).colwise().mean().transpose();
                    if (keep_trajectories) o.trajectory = std::move(t);
                  });
  for (const EpisodeOutcome& o : result.outcomes) result.successes += o.success;
  result.success_rate =
      starts.empty() ? 0.0 : static_cast<double>(result.successes) / starts.size();
  return result;
}

}  // namespace demogym
