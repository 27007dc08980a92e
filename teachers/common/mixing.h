// A pupil in the loop: DAgger's mixture policy (Ross, Gordon & Bagnell 2011,
// Algorithm 3.1), pi_i = beta pi* + (1 - beta) pi^_i, executed per step.
//
// At step t (t = 0..T-1) the env receives
//   u_t = teacher(o_t)  if U_t < beta,   pupil(o_t) otherwise,
//   U_t ~ Uniform[0, 1) from Rng(episode seed, Stream::kMixing),
// one draw per observation. The mixing stream is a stream of its own: the
// env's start, sensor and actuator streams and the teacher's own stream are
// untouched, so beta = 1 executes the teacher-only episode bit for bit and
// beta = 0 the pupil-only one (U_t < 0 never holds, U_t < 1 always does).
//
// Both controllers are stepped (Act called) on every observation, whoever
// acts: a stateful teacher's integrators, modes and step counters evolve as
// if it had run the episode on this observation sequence, so its label at t
// is a function of o_0..o_t alone (a fresh teacher replayed over the stored
// observations gives the stored labels); a stateful pupil likewise sees the
// whole history.
//
// Recorded (core/trajectory.h): observations (T+1) noisy, as the pupil saw
// them; actions (T) applied (u_t clipped + actuator disturbance);
// controller_actions (T+1) ALWAYS the teacher's action at each observation
// (the DAgger label); acted_by (T): 1 = teacher, 0 = pupil.
#ifndef DEMOGYM_TEACHERS_COMMON_MIXING_H_
#define DEMOGYM_TEACHERS_COMMON_MIXING_H_

#include <Eigen/Core>
#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "core/random.h"
#include "core/trajectory.h"
#include "envs/common/env.h"
#include "teachers/common/parallel_episodes.h"
#include "teachers/common/teacher.h"

namespace demogym {

// True when beta is a finite number in [0, 1] and, below 1, a pupil
// executes the other steps.
bool MixingIsValid(double beta, bool has_pupil);
// The check where beta enters (the server's request decoding; the CLI and
// Python check their own parse): InvalidArgument naming `field` (e.g.
// "Demonstrate.beta"), its range and the fix when !MixingIsValid. The
// library below takes beta as checked (RunEpisodesEach: Internal otherwise).
void CheckMixing(const std::string& field, double beta, bool has_pupil);

// The mixture as one controller: Act returns the executed action u_t and
// keeps the teacher's label and who acted. Neither controller is owned.
// Takes beta and the pupil as CheckMixing accepts them: they are checked
// once where they enter (the server's request decoding), not again here.
class MixedController : public Controller {
 public:
  MixedController(Controller* teacher, Controller* pupil, double beta, int act_dim);
  // Resets both controllers and seeds the mixing stream from episode_seed.
  void Reset(uint64_t episode_seed) override;
  void Act(const Eigen::Ref<const Eigen::VectorXd>& obs,
           Eigen::Ref<Eigen::VectorXd> action) override;
  // Writes the episode's labels (rows 0..T) into t->controller_actions and
  // the first T draws into t->acted_by (T = t->steps()).
  void Record(Trajectory* t) const;

 private:
  Controller* teacher_;
  Controller* pupil_;
  double beta_;
  int act_dim_;
  Rng rng_;
  Eigen::VectorXd label_;
  std::vector<double> labels_;  // one act_dim row per Act since Reset
  std::vector<uint8_t> acted_;  // one draw per Act since Reset
};

// One episode of the mixture (RunEpisode with a MixedController; beta and
// the pupil as CheckMixing accepts them).
Trajectory RunMixedEpisode(Env* env, Controller* teacher, Controller* pupil, double beta,
                           uint64_t seed, const Eigen::VectorXd* initial_state);

// Independent episodes on `threads` threads, each thread with its own env,
// teacher and pupil; episode k does not depend on the thread count. An empty
// `make_pupil` runs the teacher alone (beta must be 1): RunEpisode's
// episodes, without acted_by. Takes beta as CheckMixing accepts it; stops
// with FailedPrecondition when `cancel` becomes true.
std::vector<Trajectory> RunMixedEpisodes(const EnvMaker& make_env,
                                         const ControllerMaker& make_teacher,
                                         const ControllerMaker& make_pupil, double beta,
                                         const std::vector<EpisodeStart>& starts, int threads,
                                         const std::atomic<bool>* cancel = nullptr);

}  // namespace demogym

#endif  // DEMOGYM_TEACHERS_COMMON_MIXING_H_
