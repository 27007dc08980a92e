#include "proto/message_conversion.h"

#include <algorithm>
#include <string>
#include <vector>

namespace demogym {
namespace {

// copies a vector into a repeated double field, reusing its capacity
void AssignDoubles(const Eigen::VectorXd& values, google::protobuf::RepeatedField<double>* out) {
  const int n = static_cast<int>(values.size());
  out->Resize(n, 0.0);
  std::copy(values.data(), values.data() + n, out->mutable_data());
}

Eigen::VectorXd VectorFromWire(const google::protobuf::RepeatedField<double>& values) {
  Eigen::VectorXd out(values.size());
  std::copy(values.begin(), values.end(), out.data());
  return out;
}

void AssignStrings(const std::vector<std::string>& values,
                   google::protobuf::RepeatedPtrField<std::string>* out) {
  out->Clear();
  for (const std::string& value : values) out->Add()->assign(value);
}

std::vector<std::string> StringsFromWire(
    const google::protobuf::RepeatedPtrField<std::string>& values) {
  return std::vector<std::string>(values.begin(), values.end());
}

}  // namespace

// ---------------------------------------------------------------- options

OptionValue OptionValueFromWire(const v1::OptionValue& value) {
  switch (value.kind_case()) {
    case v1::OptionValue::kNumber:
      return value.number();
    case v1::OptionValue::kText:
      return value.text();
    case v1::OptionValue::kList:
      return std::vector<double>(value.list().values().begin(), value.list().values().end());
    case v1::OptionValue::kFlag:
      return value.flag();
    case v1::OptionValue::KIND_NOT_SET:
      break;
  }
  throw InvalidArgument("option value is not set: give one of number, text, list or flag");
}

void OptionValueToWire(const OptionValue& value, v1::OptionValue* out) {
  out->Clear();
  if (const double* number = std::get_if<double>(&value)) {
    out->set_number(*number);
  } else if (const std::string* text = std::get_if<std::string>(&value)) {
    out->set_text(*text);
  } else if (const auto* list = std::get_if<std::vector<double>>(&value)) {
    auto* values = out->mutable_list()->mutable_values();
    values->Reserve(static_cast<int>(list->size()));
    for (double v : *list) values->Add(v);
  } else if (const bool* flag = std::get_if<bool>(&value)) {
    out->set_flag(*flag);
  }
}

Options OptionsFromWire(const google::protobuf::Map<std::string, v1::OptionValue>& options) {
  Options out;
  for (const auto& [name, value] : options) {
    if (value.kind_case() == v1::OptionValue::KIND_NOT_SET) {
      throw InvalidArgument("option '" + name +
                            "' has no value: give one of number, text, list or flag");
    }
    out.emplace(name, OptionValueFromWire(value));
  }
  return out;
}

void OptionsToWire(const Options& options,
                   google::protobuf::Map<std::string, v1::OptionValue>* out) {
  out->clear();
  for (const auto& [name, value] : options) OptionValueToWire(value, &(*out)[name]);
}

// ---------------------------------------------------------------- specs

void SpaceToWire(const BoxSpace& space, v1::Space* out) {
  out->Clear();
  out->set_type("Box");
  out->set_dtype("float64");
  out->add_shape(static_cast<uint32_t>(space.dim()));
  AssignDoubles(space.low, out->mutable_low());
  AssignDoubles(space.high, out->mutable_high());
  AssignStrings(space.names, out->mutable_names());
  AssignStrings(space.units, out->mutable_units());
}

BoxSpace SpaceFromWire(const v1::Space& space) {
  // only flat float64 boxes exist in protocol v1
  if (!space.type().empty() && space.type() != "Box") {
    throw InvalidArgument("space type '" + space.type() + "' is not supported; expected Box");
  }
  if (!space.dtype().empty() && space.dtype() != "float64") {
    throw InvalidArgument("space dtype '" + space.dtype() + "' is not supported; expected float64");
  }
  if (space.low_size() != space.high_size()) {
    throw InvalidArgument("space has " + std::to_string(space.low_size()) + " low and " +
                          std::to_string(space.high_size()) + " high bounds");
  }
  if (space.shape_size() > 1 ||
      (space.shape_size() == 1 && static_cast<int>(space.shape(0)) != space.low_size())) {
    throw InvalidArgument("space shape does not match its " + std::to_string(space.low_size()) +
                          " bounds");
  }
  BoxSpace out;
  out.low = VectorFromWire(space.low());
  out.high = VectorFromWire(space.high());
  out.names = StringsFromWire(space.names());
  out.units = StringsFromWire(space.units());
  return out;
}

void EnvSpecToWire(const EnvSpec& spec, v1::EnvSpec* out) {
  out->Clear();
  out->set_id(spec.id);
  out->set_description(spec.description);
  SpaceToWire(spec.observation_space, out->mutable_observation_space());
  SpaceToWire(spec.action_space, out->mutable_action_space());
  out->set_dt(spec.dt);
  out->set_max_episode_steps(static_cast<uint32_t>(std::max(spec.max_episode_steps, 0)));
  AssignStrings(spec.teachers, out->mutable_teachers());
  AssignStrings(spec.tasks, out->mutable_tasks());
  for (const OptionSpec& option : spec.options) {
    v1::OptionSpec* o = out->add_options();
    o->set_name(option.name);
    OptionValueToWire(option.default_value, o->mutable_default_value());
    o->set_description(option.description);
    o->set_observation_convention(option.observation_convention);
  }
  out->set_state_dim(static_cast<uint32_t>(std::max(spec.state_dim, 0)));
  AssignStrings(spec.state_names, out->mutable_state_names());
  out->set_source(spec.source);
  for (const Eigen::VectorXd& state : spec.execution_grid) {
    out->add_execution_grid()->mutable_values()->Assign(state.data(), state.data() + state.size());
  }
}

EnvSpec EnvSpecFromWire(const v1::EnvSpec& spec) {
  EnvSpec out;
  out.id = spec.id();
  out.description = spec.description();
  out.source = spec.source();
  out.observation_space = SpaceFromWire(spec.observation_space());
  out.action_space = SpaceFromWire(spec.action_space());
  out.dt = spec.dt();
  out.max_episode_steps = static_cast<int>(spec.max_episode_steps());
  out.state_dim = static_cast<int>(spec.state_dim());
  out.state_names = StringsFromWire(spec.state_names());
  for (const v1::OptionSpec& option : spec.options()) {
    OptionSpec o;
    o.name = option.name();
    o.default_value = OptionValueFromWire(option.default_value());
    o.description = option.description();
    o.observation_convention = option.observation_convention();
    out.options.push_back(std::move(o));
  }
  out.teachers = StringsFromWire(spec.teachers());
  out.tasks = StringsFromWire(spec.tasks());
  for (const v1::State& state : spec.execution_grid()) {
    out.execution_grid.push_back(
        Eigen::Map<const Eigen::VectorXd>(state.values().data(), state.values_size()));
  }
  return out;
}

// ---------------------------------------------------------------- infos

void InfoToWire(const StepInfo& info, v1::Info* out) {
  // every field is written, so a reused message needs no Clear()
  out->set_action_clipped(info.action_clipped);
  out->set_has_success(info.has_success);
  out->set_success(info.success);
  out->set_autoreset(info.autoreset);
  out->set_episode_seed(info.episode_seed);
  out->set_elapsed_steps(static_cast<uint32_t>(std::max(info.elapsed_steps, 0)));
  AssignDoubles(info.state, out->mutable_state());
  AssignDoubles(info.applied_action, out->mutable_applied_action());
  AssignDoubles(info.teacher_action, out->mutable_teacher_action());
}

StepInfo InfoFromWire(const v1::Info& info) {
  StepInfo out;
  out.action_clipped = info.action_clipped();
  out.has_success = info.has_success();
  out.success = info.success();
  out.autoreset = info.autoreset();
  out.episode_seed = info.episode_seed();
  out.elapsed_steps = static_cast<int>(info.elapsed_steps());
  out.state = VectorFromWire(info.state());
  out.applied_action = VectorFromWire(info.applied_action());
  out.teacher_action = VectorFromWire(info.teacher_action());
  return out;
}

// ---------------------------------------------------------------- episodes

namespace {

void AssignRows(const Eigen::MatrixXd& m, google::protobuf::RepeatedField<double>* out) {
  out->Resize(static_cast<int>(m.size()), 0.0);
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      out->mutable_data(), m.rows(), m.cols()) = m;
}

Eigen::MatrixXd RowsFromWire(const google::protobuf::RepeatedField<double>& values, int rows,
                             int cols, const char* name) {
  if (values.size() != static_cast<int64_t>(rows) * cols) {
    throw InvalidArgument(std::string("episode field '") + name + "' holds " +
                          std::to_string(values.size()) + " values, expected " +
                          std::to_string(rows) + " x " + std::to_string(cols));
  }
  return Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      values.data(), rows, cols);
}

}  // namespace

void TrajectoryToWire(const Trajectory& t, v1::Episode* out) {
  out->set_seed(t.seed);
  AssignDoubles(t.initial_state, out->mutable_initial_state());
  out->set_steps(static_cast<uint32_t>(t.steps()));
  AssignRows(t.observations, out->mutable_observations());
  AssignRows(t.actions, out->mutable_actions());
  AssignRows(t.controller_actions, out->mutable_teacher_actions());
  AssignDoubles(t.rewards, out->mutable_rewards());
  out->mutable_terminations()->Assign(t.terminations.begin(), t.terminations.end());
  out->mutable_truncations()->Assign(t.truncations.begin(), t.truncations.end());
  out->set_success(t.success);
  AssignRows(t.states, out->mutable_states());
  out->mutable_acted_by()->Assign(t.acted_by.begin(), t.acted_by.end());
}

Trajectory TrajectoryFromWire(const v1::Episode& e, int obs_dim, int act_dim, int state_dim) {
  const int steps = static_cast<int>(e.steps());
  Trajectory t;
  t.seed = e.seed();
  t.initial_state = VectorFromWire(e.initial_state());
  t.observations = RowsFromWire(e.observations(), steps + 1, obs_dim, "observations");
  t.actions = RowsFromWire(e.actions(), steps, act_dim, "actions");
  t.controller_actions = RowsFromWire(e.teacher_actions(), steps + 1, act_dim, "teacher_actions");
  t.rewards = RowsFromWire(e.rewards(), steps, 1, "rewards").col(0);
  if (e.terminations_size() != steps || e.truncations_size() != steps) {
    throw InvalidArgument("episode flags hold " + std::to_string(e.terminations_size()) + " and " +
                          std::to_string(e.truncations_size()) + " values, expected " +
                          std::to_string(steps));
  }
  t.terminations.assign(e.terminations().begin(), e.terminations().end());
  t.truncations.assign(e.truncations().begin(), e.truncations().end());
  t.success = e.success();
  if (e.states_size() > 0) t.states = RowsFromWire(e.states(), steps + 1, state_dim, "states");
  if (e.acted_by_size() != 0 && e.acted_by_size() != steps) {
    throw InvalidArgument("episode field 'acted_by' holds " + std::to_string(e.acted_by_size()) +
                          " values, expected none or " + std::to_string(steps));
  }
  t.acted_by.assign(e.acted_by().begin(), e.acted_by().end());
  return t;
}

// ---------------------------------------------------------------- errors

v1::Error::Code ErrorCodeToWire(ErrorCode code) {
  switch (code) {
    case ErrorCode::kOk:
      return v1::Error::OK;
    case ErrorCode::kInvalidArgument:
      return v1::Error::INVALID_ARGUMENT;
    case ErrorCode::kNotFound:
      return v1::Error::NOT_FOUND;
    case ErrorCode::kResourceExhausted:
      return v1::Error::RESOURCE_EXHAUSTED;
    case ErrorCode::kFailedPrecondition:
      return v1::Error::FAILED_PRECONDITION;
    case ErrorCode::kInternal:
      return v1::Error::INTERNAL;
  }
  return v1::Error::INTERNAL;
}

ErrorCode ErrorCodeFromWire(v1::Error::Code code) {
  switch (code) {
    case v1::Error::OK:
      return ErrorCode::kOk;
    case v1::Error::INVALID_ARGUMENT:
      return ErrorCode::kInvalidArgument;
    case v1::Error::NOT_FOUND:
      return ErrorCode::kNotFound;
    case v1::Error::RESOURCE_EXHAUSTED:
      return ErrorCode::kResourceExhausted;
    case v1::Error::FAILED_PRECONDITION:
      return ErrorCode::kFailedPrecondition;
    case v1::Error::INTERNAL:
      return ErrorCode::kInternal;
    default:
      break;
  }
  // codes from a newer protocol read as INTERNAL
  return ErrorCode::kInternal;
}

}  // namespace demogym
