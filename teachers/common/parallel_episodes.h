// Independent episodes on several threads: the demonstrations' runner
// (RunEpisodes, RunEpisodesEach) and the execution protocol (docs/design.md
// §8), which runs a controller from a set of start states and scores the
// task's success predicate:
//   grid36         36 episodes from the env's execution grid (cart-pole:
//                  theta0 = k * 10 deg, other states 0), episode k seeded
//                  seed + k (fresh sensor-noise seeds).
//   random:N,SEED  N episodes from the task's start distribution, episode k
//                  seeded SEED + k.
#ifndef DEMOGYM_TEACHERS_COMMON_PARALLEL_EPISODES_H_
#define DEMOGYM_TEACHERS_COMMON_PARALLEL_EPISODES_H_

#include <Eigen/Core>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "envs/common/env.h"
#include "teachers/common/rollout.h"
#include "teachers/common/teacher.h"

namespace demogym {

struct ExecutionProtocol {
  std::string text;  // as given
  bool grid = true;
  int episodes = 36;  // random only
  uint64_t seed = 0;  // random only
};

// Parses "grid36" or "random:N,SEED"; InvalidArgument names the forms.
ExecutionProtocol ParseExecutionProtocol(const std::string& text);

struct EpisodeOutcome {
  int index = 0;
  uint64_t seed = 0;
  Eigen::VectorXd initial_state;
  bool success = false;
  bool terminated = false;
  int steps = 0;
  double total_reward = 0;
  Eigen::VectorXd final_window_mean;  // mean true state over the success window
  Trajectory trajectory;              // kept only when asked
};

struct EvaluationResult {
  std::vector<EpisodeOutcome> outcomes;
  int successes = 0;
  double success_rate = 0;
};

using EnvMaker = std::function<std::unique_ptr<Env>()>;
using ControllerMaker = std::function<std::unique_ptr<Controller>(const Env& env)>;

// Where one episode starts: its seed and, optionally, an explicit state.
struct EpisodeStart {
  uint64_t seed = 0;
  bool has_state = false;
  Eigen::VectorXd state;
};

// Runs independent episodes on `threads` threads, each with its own env and
// controller; episode k's trajectory does not depend on the thread count.
// Stops early with FailedPrecondition when `cancel` becomes true.
std::vector<Trajectory> RunEpisodes(const EnvMaker& make_env,
                                    const ControllerMaker& make_controller,
                                    const std::vector<EpisodeStart>& starts, int threads,
                                    const std::atomic<bool>* cancel = nullptr);

// Episode k's trajectory, handed over on the thread that ran it.
using EpisodeDone = std::function<void(int k, Trajectory&& episode)>;

// As RunMixedEpisodes (teachers/common/mixing.h: an empty `make_pupil` runs
// the teacher alone, beta 1), but each episode goes to `done` as soon as it
// ends, on the thread that ran it, instead of being returned: episodes end
// in any order and `done` runs on several threads at once (for different k).
// The thread's env and controllers then run its next episode while the
// caller encodes or scores this one. Takes beta and the pupil as CheckMixing
// accepts them, checked where they entered; Internal otherwise.
void RunEpisodesEach(const EnvMaker& make_env, const ControllerMaker& make_teacher,
                     const ControllerMaker& make_pupil, double beta,
                     const std::vector<EpisodeStart>& starts, int threads,
                     const std::atomic<bool>* cancel, const EpisodeDone& done);

// Episodes [first, first + count) of a protocol's episode list (count 0:
// the rest of it, from first).
struct EpisodeRange {
  int first = 0;
  int count = 0;
};

// The episode list's length: the env's grid for grid36, N for random:N,SEED.
int ProtocolEpisodes(const ExecutionProtocol& protocol, const Env& env);

// The range resolved against `total` episodes (count 0 -> total - first);
// InvalidArgument naming the range and the protocol's episode count when it
// is empty or reaches past the list.
EpisodeRange ResolveEpisodeRange(const ExecutionProtocol& protocol, int total, uint64_t first,
                                 uint64_t count);

// Runs the protocol on `threads` threads; the result does not depend on the
// thread count. With a range, only those episodes, each with the seed and
// start it has in the whole run and its global index, so outcomes are the
// same however the list is split (docs/design.md §2, §6.5). Each episode
// is scored on the thread that ran it; `on_trajectory` (if set) sees its
// trajectory there too, with the episode's position in the range (0..).
EvaluationResult RunExecutionProtocol(
    const EnvMaker& make_env, const ControllerMaker& make_controller,
    const ExecutionProtocol& protocol, uint64_t seed, int threads, bool keep_trajectories = false,
    const std::atomic<bool>* cancel = nullptr, EpisodeRange range = EpisodeRange(),
    const std::function<void(int i, const Trajectory& episode)>& on_trajectory = nullptr);

}  // namespace demogym

#endif  // DEMOGYM_TEACHERS_COMMON_PARALLEL_EPISODES_H_
