#include "envs/common/env.h"

#include <cmath>
#include <string>

#include "core/status.h"

namespace demogym {

std::vector<OptionSpec> CommonOptionSpecs(int max_episode_steps, double physics_dt) {
  return {
      {"max_episode_steps", static_cast<double>(max_episode_steps),
       "episode length in control steps; the episode is truncated after it"},
      {"physics_dt", physics_dt,
       "internal Bullet step [s]; the control period must be a whole multiple of it"},
      {"sensor_noise_std", std::vector<double>{},
       "Gaussian sensor noise std per observation component, in each component's unit"},
      {"sensor_noise_deg", 0.0,
       "sensor noise std X*pi/180 on every observation component (source 001 uses one "
       "sigma for every measured signal); exclusive with sensor_noise_std"},
      {"actuator_noise_power", 0.0,
       "actuator disturbance noise power [unit^2 s]: band-limited white noise of std "
       "sqrt(power/hold) added to the action"},
      {"actuator_noise_hold_s", 1.0,
       "actuator disturbance sample time [s], a whole multiple of the control period"},
      {"action_delay_steps", 0.0,
       "the action given to Step reaches the plant this many control periods later, a whole "
       "number in [0, 100]; until then the env's neutral action (zero) is applied"},
      {"initial_states", std::vector<double>{},
       "explicit start states, state_dim numbers per episode, used in turn (episode k "
       "takes row k mod rows); empty = the task's start distribution"},
  };
}

Options ObservationConvention(const EnvSpec& spec, const Options& options) {
  Options out;
  for (const OptionSpec& o : spec.options) {
    if (!o.observation_convention) continue;
    const auto given = options.find(o.name);
    out[o.name] = given != options.end() ? given->second : o.default_value;
  }
  return out;
}

Env::Env(EnvSpec spec, const Options& options)
    : spec_(std::move(spec)), options_(options), reader_(spec_.id, spec_.options, options_) {
  // episode length and integration step
  const double steps = reader_.GetNumberIn("max_episode_steps", 1, 1e9);
  if (steps != std::floor(steps)) {
    throw InvalidArgument("option 'max_episode_steps' of " + spec_.id +
                          " must be a whole number of steps");
  }
  spec_.max_episode_steps = static_cast<int>(steps);
  physics_dt_ = reader_.GetNumberIn("physics_dt", 1e-6, spec_.dt);
  const double ratio = spec_.dt / physics_dt_;
  substeps_ = static_cast<int>(std::lround(ratio));
  if (std::abs(ratio - substeps_) > 1e-9 * ratio) {
    throw InvalidArgument(
        "option 'physics_dt' = " + std::to_string(physics_dt_) + " of " + spec_.id +
        " must divide the control period dt = " + std::to_string(spec_.dt) + " into whole steps");
  }

  // noise sources
  const int n_obs = spec_.observation_space.dim();
  if (reader_.IsSet("sensor_noise_std") && reader_.IsSet("sensor_noise_deg")) {
    throw InvalidArgument("set either 'sensor_noise_std' or 'sensor_noise_deg' for " + spec_.id +
                          ", not both");
  }
  Eigen::VectorXd sensor_std = Eigen::VectorXd::Zero(n_obs);
  if (reader_.IsSet("sensor_noise_std")) {
    const std::vector<double> list = reader_.GetList("sensor_noise_std");
    if (static_cast<int>(list.size()) != n_obs) {
      throw InvalidArgument("option 'sensor_noise_std' of " + spec_.id + " needs " +
                            std::to_string(n_obs) +
                            " values (one per observation "
                            "component), got " +
                            std::to_string(list.size()));
    }
    sensor_std = Eigen::Map<const Eigen::VectorXd>(list.data(), n_obs);
  } else {
    sensor_std.setConstant(reader_.GetNumberIn("sensor_noise_deg", 0, 360) * M_PI / 180.0);
  }
  if ((sensor_std.array() < 0).any()) {
    throw InvalidArgument("option 'sensor_noise_std' of " + spec_.id + " must be >= 0");
  }
  sensor_noise_ = SensorNoise(sensor_std);
  actuator_noise_ = ActuatorDisturbance(spec_.action_space.dim(),
                                        reader_.GetNumberIn("actuator_noise_power", 0, 1e12),
                                        reader_.GetNumber("actuator_noise_hold_s"), spec_.dt);

  // action delay: a ring buffer of delay_steps_ actions
  const double delay = reader_.GetNumber("action_delay_steps");
  if (!(delay >= 0 && delay <= kMaxActionDelaySteps) || delay != std::floor(delay)) {
    throw InvalidArgument("option 'action_delay_steps' of " + spec_.id +
                          " must be a whole number of control periods in [0, " +
                          std::to_string(kMaxActionDelaySteps) + "], got " +
                          FormatOptionValue(delay));
  }
  delay_steps_ = static_cast<int>(delay);
  delay_queue_ = Eigen::MatrixXd::Zero(spec_.action_space.dim(), delay_steps_);
  delayed_action_ = Eigen::VectorXd::Zero(spec_.action_space.dim());

  // explicit start states
  const std::vector<double> starts = reader_.GetList("initial_states");
  if (starts.size() % spec_.state_dim != 0) {
    throw InvalidArgument("option 'initial_states' of " + spec_.id + " needs a multiple of " +
                          std::to_string(spec_.state_dim) +
                          " numbers (state_dim per "
                          "episode), got " +
                          std::to_string(starts.size()));
  }
  const int rows = static_cast<int>(starts.size()) / spec_.state_dim;
  initial_states_.resize(rows, spec_.state_dim);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < spec_.state_dim; ++c)
      initial_states_(r, c) = starts[r * spec_.state_dim + c];
  }

  state_ = Eigen::VectorXd::Zero(spec_.state_dim);
  action_buffer_ = Eigen::VectorXd::Zero(spec_.action_space.dim());
  set_success_window_steps(1);
}

void Env::set_success_window_steps(int steps) {
  // the ring buffer grows with the steps taken (Step), so that a long window
  // (success_window_s up to 1e6 s) costs memory only for steps really run
  window_steps_ = std::max(1, steps);
  window_.setZero(std::min(window_steps_, 1024), spec_.state_dim);
  window_count_ = 0;
  window_next_ = 0;
}

void Env::Reset(uint64_t episode_seed, const Eigen::VectorXd* initial_state,
                Eigen::Ref<Eigen::VectorXd> obs, StepInfo* info) {
  // validate before touching anything
  if (initial_state != nullptr) {
    if (initial_state->size() != spec_.state_dim) {
      throw InvalidArgument(spec_.id + " initial state needs " + std::to_string(spec_.state_dim) +
                            " values, got " + std::to_string(initial_state->size()));
    }
    if (!initial_state->allFinite()) {
      throw InvalidArgument(spec_.id + " initial state has a NaN or Inf entry");
    }
  }
  if (obs.size() != obs_dim()) throw Internal("observation buffer of wrong size");

  // seed every stream from the episode seed
  episode_seed_ = episode_seed;
  initial_rng_ = Rng(episode_seed, Stream::kInitialState);
  task_rng_ = Rng(episode_seed, Stream::kTask);
  sensor_noise_.Reset(episode_seed);
  actuator_noise_.Reset(episode_seed);

  // start state: explicit, the option's list, or the task's distribution
  Eigen::VectorXd start;
  if (initial_state != nullptr) {
    start = *initial_state;
  } else if (initial_states_.rows() > 0) {
    start = initial_states_.row(episodes_started_ % initial_states_.rows()).transpose();
  } else {
    start = SampleInitialState(&initial_rng_);
  }
  SetPlantState(start);
  OnEpisodeStart(&task_rng_);
  if (delay_steps_ > 0) {
    Eigen::VectorXd neutral = NeutralAction();
    if (neutral.size() != act_dim()) throw Internal(spec_.id + ": NeutralAction of wrong size");
    spec_.action_space.Clip(neutral);
    delay_queue_.colwise() = neutral;
    delay_next_ = 0;
  }
  ReadPlantState(state_);

  window_count_ = 0;
  window_next_ = 0;
  elapsed_steps_ = 0;
  ++episodes_started_;
  has_reset_ = true;
  episode_over_ = false;

  WriteObservation(obs);
  if (info != nullptr) {
    *info = StepInfo();
    info->episode_seed = episode_seed_;
    info->state = state_;
    info->applied_action = Eigen::VectorXd::Zero(act_dim());
  }
}

void Env::CheckAction(const Eigen::Ref<const Eigen::VectorXd>& action) const {
  if (action.size() != act_dim()) {
    throw InvalidArgument(spec_.id + " takes an action of " + std::to_string(act_dim()) +
                          " values, got " + std::to_string(action.size()));
  }
  for (int i = 0; i < action.size(); ++i) {
    if (!std::isfinite(action[i])) {
      throw InvalidArgument(
          spec_.id + " action component " + std::to_string(i) + " (" + spec_.action_space.names[i] +
          ") is " + (std::isnan(action[i]) ? "NaN" : "infinite") + "; actions must be finite");
    }
  }
  if (!has_reset_) throw FailedPrecondition(spec_.id + ": step before reset; call Reset first");
  if (episode_over_) {
    throw FailedPrecondition(spec_.id + ": the episode is over; call Reset to start a new one");
  }
}

void Env::Step(const Eigen::Ref<const Eigen::VectorXd>& action, Eigen::Ref<Eigen::VectorXd> obs,
               double* reward, bool* terminated, bool* truncated, StepInfo* info) {
  CheckAction(action);

  // clip to the actuator limits, add the disturbance, clip again
  action_buffer_ = action;
  const bool clipped = spec_.action_space.Clip(action_buffer_);
  if (delay_steps_ > 0) {
    // queue the clipped action, take the one given delay_steps_ steps ago
    delayed_action_ = delay_queue_.col(delay_next_);
    delay_queue_.col(delay_next_) = action_buffer_;
    action_buffer_ = delayed_action_;
    delay_next_ = (delay_next_ + 1) % delay_steps_;
  }
  if (actuator_noise_.enabled()) {
    action_buffer_ += actuator_noise_.Next();
    spec_.action_space.Clip(action_buffer_);
  }

  AdvancePlant(action_buffer_);
  ReadPlantState(state_);
  ++elapsed_steps_;
  if (window_next_ == window_.rows()) {  // not yet wrapped: room for one more
    window_.conservativeResize(std::min<Eigen::Index>(2 * window_.rows(), window_steps_),
                               Eigen::NoChange);
  }
  window_.row(window_next_) = state_.transpose();
  window_next_ = (window_next_ + 1) % window_steps_;
  window_count_ = std::min(window_count_ + 1, window_steps_);

  // reward, termination, truncation, success at the end
  *reward = Reward(state_, action_buffer_);
  *terminated = !state_.allFinite() || IsTerminal(state_);
  *truncated = !*terminated && elapsed_steps_ >= spec_.max_episode_steps;
  episode_over_ = *terminated || *truncated;

  WriteObservation(obs);
  if (info != nullptr) {
    info->action_clipped = clipped;
    info->has_success = episode_over_;
    info->success = episode_over_ && !*terminated && EvaluateSuccess();
    info->autoreset = false;
    info->episode_seed = episode_seed_;
    info->elapsed_steps = elapsed_steps_;
    info->state = state_;
    info->applied_action = action_buffer_;
  }
}

void Env::WriteObservation(Eigen::Ref<Eigen::VectorXd> obs) {
  Observe(state_, obs);
  if (sensor_noise_.enabled()) {
    sensor_noise_.Apply(obs);
    PostprocessObservation(obs);
  }
  FinishObservation(obs);
}

bool Env::EvaluateSuccess() const {
  // the window in time order
  Eigen::MatrixXd window(window_count_, spec_.state_dim);
  const int first = window_count_ < window_steps_ ? 0 : window_next_;
  for (int i = 0; i < window_count_; ++i) {
    window.row(i) = window_.row((first + i) % window_steps_);
  }
  return IsSuccess(window);
}

}  // namespace demogym
