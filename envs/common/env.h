// The environment contract shared by every demogym env (docs/design.md §3).
//
// `Env` implements the Gymnasium semantics once: seeding, the start state,
// sensor noise, the actuator disturbance, clipping, the action delay,
// truncation at `max_episode_steps`, and the success predicate over the
// final window.
//
// Action delay (option `action_delay_steps` = d, a whole number in
// [0, kMaxActionDelaySteps], default 0; docs/design.md §3.2): the action given
// to the k-th Step of an episode is clipped to the action Box at once
// (`info.action_clipped` reports that) and applied to the plant at step
// k + d. During the first d steps of every episode the plant receives
// NeutralAction() (zero force / torque / duty / voltage for every env so far:
// for the muscle arm u = 0 closes all four valves). The actuator disturbance
// is added to the action when it is applied, not when it is given, so an
// episode with delay d and actions a_0..a_T is bit for bit the undelayed
// episode with actions (neutral x d, a_0..a_{T-d}). The queue is a ring
// buffer sized at construction and refilled with the neutral action at every
// Reset; Step allocates nothing for it. `info.applied_action` is the action
// the plant received in that step.
// A concrete env supplies the plant through a handful of hooks (set/read the
// true state, advance one control period, observe, reward, termination,
// success, start distribution) and stays one small file.
#ifndef DEMOGYM_ENVS_COMMON_ENV_H_
#define DEMOGYM_ENVS_COMMON_ENV_H_

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/options.h"
#include "core/random.h"
#include "core/spaces.h"
#include "envs/common/noise.h"

namespace demogym {

struct EnvSpec {
  std::string id;
  std::string description;
  std::string source;  // seed equation the env implements
  BoxSpace observation_space;
  BoxSpace action_space;
  double dt = 0.0;  // control period [s]
  int max_episode_steps = 0;
  int state_dim = 0;
  std::vector<std::string> state_names;
  std::vector<OptionSpec> options;
  std::vector<std::string> teachers;
  std::vector<std::string> tasks;
  // the start states of grid36 (Env::ExecutionGrid), filled by the registry
  // so that clients can run the protocol themselves
  std::vector<Eigen::VectorXd> execution_grid;
};

// What a step or reset reports besides the observation.
struct StepInfo {
  bool action_clipped = false;
  bool has_success = false;  // final step of an episode
  bool success = false;
  bool autoreset = false;  // set by vector handles (NEXT_STEP autoreset)
  uint64_t episode_seed = 0;
  int elapsed_steps = 0;
  Eigen::VectorXd state;           // true (noise-free) state after the step
  Eigen::VectorXd applied_action;  // clipped (delayed) action + disturbance
  Eigen::VectorXd teacher_action;  // set by servers labelling with a teacher
};

// Largest `action_delay_steps` an env accepts (docs/design.md §3.3).
constexpr int kMaxActionDelaySteps = 100;

// Options every env understands (appended to each env's own list).
std::vector<OptionSpec> CommonOptionSpecs(int max_episode_steps, double physics_dt);

// The observation convention of an env made with `options`: the value in
// effect of each option `spec` marks observation_convention (the given one,
// else the default). A policy records it (docs/design.md §7.4).
Options ObservationConvention(const EnvSpec& spec, const Options& options);

class Env {
 public:
  virtual ~Env() = default;
  Env(const Env&) = delete;
  Env& operator=(const Env&) = delete;

  const EnvSpec& spec() const { return spec_; }
  int obs_dim() const { return spec_.observation_space.dim(); }
  int act_dim() const { return spec_.action_space.dim(); }

  // Starts an episode with `episode_seed`. `initial_state` (length
  // state_dim) overrides the start distribution and the `initial_states`
  // option. Writes the (noisy) first observation.
  void Reset(uint64_t episode_seed, const Eigen::VectorXd* initial_state,
             Eigen::Ref<Eigen::VectorXd> obs, StepInfo* info);

  // Applies `action` for one control period. Throws InvalidArgument on a
  // wrong length or a non-finite entry, FailedPrecondition before Reset or
  // after the episode ended; the env is unchanged when it throws.
  void Step(const Eigen::Ref<const Eigen::VectorXd>& action, Eigen::Ref<Eigen::VectorXd> obs,
            double* reward, bool* terminated, bool* truncated, StepInfo* info);

  // Same checks as Step without stepping (used by servers to validate a
  // whole batch before touching any env).
  void CheckAction(const Eigen::Ref<const Eigen::VectorXd>& action) const;

  bool has_reset() const { return has_reset_; }
  bool episode_over() const { return episode_over_; }
  int elapsed_steps() const { return elapsed_steps_; }
  uint64_t episode_seed() const { return episode_seed_; }
  // Number of episodes started so far (indexes the `initial_states` option).
  int episodes_started() const { return episodes_started_; }
  const Eigen::VectorXd& state() const { return state_; }
  // Length of the final window the success predicate looks at [steps].
  int success_window_steps() const { return window_steps_; }
  // Physics substeps of one control period (dt / physics_dt).
  int physics_substeps() const { return substeps_; }
  // Control periods between a Step's action and the plant receiving it.
  int action_delay_steps() const { return delay_steps_; }
  // What the plant receives before the first delayed action arrives (inside
  // the action Box; Reset clips it there). Default: zeros.
  virtual Eigen::VectorXd NeutralAction() const { return Eigen::VectorXd::Zero(act_dim()); }

  // The task's nominal start (init mode "fixed"), e.g. hanging at rest.
  virtual Eigen::VectorXd FixedInitialState() const = 0;
  // The execution grid of docs/design.md §8 ("grid36"): the start state of each episode.
  virtual std::vector<Eigen::VectorXd> ExecutionGrid() const = 0;
  // Copies ExecutionGrid() into spec().execution_grid (the registry calls it
  // after making an env, when the options are known).
  void PublishExecutionGrid() { spec_.execution_grid = ExecutionGrid(); }

 protected:
  // `spec` must carry the options declared by the env (CommonOptionSpecs
  // included); `options` are the user's. Reads the common options.
  Env(EnvSpec spec, const Options& options);

  // ---- plant hooks ----
  // Puts the plant into the full state `state` (length state_dim).
  virtual void SetPlantState(const Eigen::Ref<const Eigen::VectorXd>& state) = 0;
  // Advances the plant one control period with `action` held constant.
  virtual void AdvancePlant(const Eigen::Ref<const Eigen::VectorXd>& action) = 0;
  // Current full state of the plant.
  virtual void ReadPlantState(Eigen::Ref<Eigen::VectorXd> state) const = 0;
  // Noise-free observation of `state` (e.g. wrapped angles).
  virtual void Observe(const Eigen::Ref<const Eigen::VectorXd>& state,
                       Eigen::Ref<Eigen::VectorXd> obs) const = 0;
  // Called after noise has been added to `obs` (e.g. to re-wrap angles).
  virtual void PostprocessObservation(Eigen::Ref<Eigen::VectorXd> obs) const { (void)obs; }
  // Called last on every observation, noise included, once per Reset and
  // Step: an env's built-in filter reads the measurements here and writes
  // its output into `obs` (FlexArm-v0's observe_estimate).
  virtual void FinishObservation(Eigen::Ref<Eigen::VectorXd> obs) { (void)obs; }
  virtual double Reward(const Eigen::Ref<const Eigen::VectorXd>& state,
                        const Eigen::Ref<const Eigen::VectorXd>& action) const = 0;
  virtual bool IsTerminal(const Eigen::Ref<const Eigen::VectorXd>& state) const {
    (void)state;
    return false;
  }
  // Success predicate over the true states of the final window, one row per
  // control step (at most success_window_steps() rows).
  virtual bool IsSuccess(const Eigen::Ref<const Eigen::MatrixXd>& window) const = 0;
  // Draws a start state from the task's start distribution.
  virtual Eigen::VectorXd SampleInitialState(Rng* rng) const = 0;
  // Called at the start of every episode after the start state is set.
  virtual void OnEpisodeStart(Rng* task_rng) { (void)task_rng; }

  // Reading helpers for derived constructors.
  const OptionReader& options() const { return reader_; }
  EnvSpec& mutable_spec() { return spec_; }
  double physics_dt() const { return physics_dt_; }
  int substeps() const { return substeps_; }
  void set_success_window_steps(int steps);

 private:
  void WriteObservation(Eigen::Ref<Eigen::VectorXd> obs);
  bool EvaluateSuccess() const;

  EnvSpec spec_;
  Options options_;
  OptionReader reader_;
  double physics_dt_ = 0.001;
  int substeps_ = 1;

  SensorNoise sensor_noise_;
  ActuatorDisturbance actuator_noise_;
  Eigen::MatrixXd initial_states_;  // rows from the `initial_states` option

  Rng initial_rng_;
  Rng task_rng_;
  Eigen::VectorXd state_;
  Eigen::VectorXd action_buffer_;
  // action delay: column k of delay_queue_ is applied delay_steps_ steps
  // after it was queued; delay_next_ is the oldest column
  int delay_steps_ = 0;
  int delay_next_ = 0;
  Eigen::MatrixXd delay_queue_;     // act_dim x delay_steps_
  Eigen::VectorXd delayed_action_;  // the column leaving the queue this step
  Eigen::MatrixXd window_;          // ring buffer of true states, grown up to window_steps_ rows
  int window_steps_ = 1;
  int window_count_ = 0;
  int window_next_ = 0;
  uint64_t episode_seed_ = 0;
  int elapsed_steps_ = 0;
  int episodes_started_ = 0;
  bool has_reset_ = false;
  bool episode_over_ = false;
};

}  // namespace demogym

#endif  // DEMOGYM_ENVS_COMMON_ENV_H_
