#include "experiments/imitation.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>
#include <utility>

#include "clients/cpp/demonstrations.h"
#include "core/status.h"
#include "experiments/results_file.h"
#include "learners/behavioural_cloning.h"
#include "learners/dataset.h"
#include "learners/policy_file.h"
#include "proto/message_conversion.h"

namespace demogym {

using nlohmann::json;

json OutcomesToJson(const v1::EvaluateReply& r, int state_dim, int act_dim) {
  json out = json::array();
  for (const v1::EpisodeOutcome& o : r.outcomes()) {
    json e = {
        {"index", o.index()},
        {"seed", o.seed()},
        {"initial_state", std::vector<double>(o.initial_state().begin(), o.initial_state().end())},
        {"success", o.success()},
        {"terminated", o.terminated()},
        {"steps", o.steps()},
        {"final_window_mean",
         std::vector<double>(o.final_window_mean().begin(), o.final_window_mean().end())}};
    if (state_dim > 0 && o.has_trajectory()) {
      const v1::Episode& t = o.trajectory();
      const int steps = static_cast<int>(t.steps());
      e["trajectory"] = {{"states", RoundedRows(t.states().data(), steps + 1, state_dim)},
                         {"actions", RoundedRows(t.actions().data(), steps, act_dim)}};
    }
    out.push_back(std::move(e));
  }
  return out;
}

namespace {

namespace fs = std::filesystem;

constexpr int kMapChunk = 2048;        // envs per Make, within the server's default --max-batch
constexpr double kMapTimeoutS = 60.0;  // one Make or Reset of a chunk

std::string Fraction(const v1::EvaluateReply& r) {
  return std::to_string(r.successes()) + "/" + std::to_string(r.episodes());
}

int StateIndex(const std::vector<std::string>& names, const std::string& name) {
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) throw InvalidArgument("the env's state has no component '" + name + "'");
  return static_cast<int>(it - names.begin());
}

// Every option of the env at its value in `given`, else at its default.
Options InEffect(const EnvSpec& env, const Options& given) {
  Options out;
  for (const OptionSpec& o : env.options) {
    const auto it = given.find(o.name);
    out[o.name] = it != given.end() ? it->second : o.default_value;
  }
  return out;
}

std::vector<double> AxisValues(const MapAxis& axis) {
  std::vector<double> values(axis.points);
  const double step = axis.points > 1 ? (axis.last - axis.first) / (axis.points - 1) : 0.0;
  for (int i = 0; i < axis.points; ++i) values[i] = i * step + axis.first;
  if (axis.points > 1) values.back() = axis.last;
  return values;
}

// The teacher's first action component at every state of the map (rows: y,
// columns: x), from the server: envs made with label_with_teacher, reset at
// the map's states, no noise. `first_start` is the first demonstration's
// initial state.
json TeacherMap(Client* client, const ImitationSpec& spec, const EnvSpec& env,
                const Eigen::Ref<const Eigen::VectorXd>& first_start) {
  const TeacherMapSpec& map = spec.teacher_map;
  const std::vector<std::string>& names = env.state_names;
  Eigen::VectorXd base = Eigen::VectorXd::Zero(env.state_dim);
  for (const auto& [name, value] : map.fixed) base[StateIndex(names, name)] = value;
  for (const std::string& name : map.from_first_start) {
    const int i = StateIndex(names, name);
    base[i] = first_start[i];
  }
  const int xi = StateIndex(names, map.x.name);
  const int yi = StateIndex(names, map.y.name);
  json state = json::object();
  for (int i = 0; i < env.state_dim; ++i) {
    if (i != xi && i != yi) state[names[i]] = base[i];
  }
  const std::vector<double> xs = AxisValues(map.x), ys = AxisValues(map.y);
  std::vector<Eigen::VectorXd> states;
  for (double y : ys) {
    for (double x : xs) {
      states.push_back(base);
      states.back()[xi] = x;
      states.back()[yi] = y;
    }
  }

  // one vector env per chunk, reset at the chunk's states
  std::vector<double> values;
  for (size_t first = 0; first < states.size(); first += kMapChunk) {
    const int n = static_cast<int>(std::min<size_t>(kMapChunk, states.size() - first));
    v1::Request make;
    make.mutable_make()->set_env_id(spec.env_id);
    make.mutable_make()->set_num_envs(n);
    make.mutable_make()->set_seed(0);
    make.mutable_make()->set_label_with_teacher(spec.teacher);
    OptionsToWire(spec.teacher_options, make.mutable_make()->mutable_teacher_options());
    // the env as the experiment makes it (a task chosen by option), without noise
    OptionsToWire(spec.env_options, make.mutable_make()->mutable_options());
    const uint64_t handle = client->Call(make, kMapTimeoutS).make().handle();
    try {
      v1::Request reset;
      reset.mutable_reset()->set_handle(handle);
      for (int i = 0; i < n; ++i) {
        const Eigen::VectorXd& s = states[first + i];
        reset.mutable_reset()->add_initial_states()->mutable_values()->Assign(s.data(),
                                                                              s.data() + s.size());
      }
      const v1::Reply reply = client->Call(reset, kMapTimeoutS);
      for (const v1::Info& info : reply.reset().infos()) values.push_back(info.teacher_action(0));
    } catch (...) {
      client->CloseHandle(handle);
      throw;
    }
    client->CloseHandle(handle);
  }
  return {{"teacher", spec.teacher},
          {"action", env.action_space.names.at(0)},
          {"x", {{"name", map.x.name}, {"values", xs}}},
          {"y", {{"name", map.y.name}, {"values", ys}}},
          {"state", state},
          {"values",
           RoundedRows(values.data(), static_cast<int>(ys.size()), static_cast<int>(xs.size()))}};
}

}  // namespace

Experiment ImitationExperiment(std::string name, std::string source, std::string seed_result,
                               std::string target_result, ImitationSpec spec) {
  Experiment e = NewExperiment(std::move(name), ExperimentKind::kImitation, std::move(source),
                               std::move(seed_result), std::move(target_result));
  std::ostringstream summary;
  summary << spec.env_id << " " << spec.teacher << ", " << spec.demos << " x "
          << spec.demo_duration_s << " s " << spec.init << ", noise " << spec.sensor_noise_deg
          << " deg / " << spec.actuator_noise_power << " (action unit)^2";
  e.summary = summary.str();
  std::ostringstream collect, train;
  collect << "collect " << spec.demos << " x " << spec.demo_duration_s << " s demonstrations of "
          << spec.teacher << " on " << spec.env_id;
  train << "train an MLP (hidden";
  for (int h : spec.hidden) train << " " << h;
  train << ") by behavioural cloning, Levenberg-Marquardt, best of " << spec.restarts;
  e.steps = {collect.str(), train.str(), "evaluate on grid36 and random:100,7"};
  e.pipeline = [spec](Client* client, const Experiment& experiment, const ExperimentRun& run,
                      const std::string& out_dir) {
    return RunImitation(client, experiment, spec, run, out_dir);
  };
  return e;
}

json RunImitation(Client* client, const Experiment& experiment, const ImitationSpec& spec,
                  const ExperimentRun& run, const std::string& out_dir) {
  Options noise = spec.env_options;
  noise["sensor_noise_deg"] = spec.sensor_noise_deg;
  noise["actuator_noise_power"] = spec.actuator_noise_power;
  noise["actuator_noise_hold_s"] = spec.actuator_noise_hold_s;

  // 1. demonstrations
  DemonstrationJob job;
  job.env_id = spec.env_id;
  job.options = noise;
  job.teacher_id = spec.teacher;
  job.teacher_options = spec.teacher_options;
  job.episodes = spec.demos;
  job.seed = run.seed;
  job.init = spec.init;
  job.duration_s = spec.demo_duration_s;
  job.progress = run.progress;
  Demonstrations demos = CollectDemonstrations(client, job);
  const EnvSpec env = demos.spec;
  const Dataset dataset = DatasetOfDemonstrations(
      "demogym/" + experiment.name + "-v0", job, std::move(demos),
      {{"experiment", experiment.name}, {"env_options", OptionsToJson(noise)}});
  WriteDataset((fs::path(out_dir) / "dataset").string(), dataset);

  // 2. behavioural cloning
  BcOptions bc;
  bc.hidden = spec.hidden;
  bc.inputs = spec.inputs;
  bc.epochs = run.epochs > 0 ? run.epochs : spec.epochs;
  bc.target = spec.target;
  bc.goal = spec.goal >= 0 ? spec.goal : spec.actuator_noise_power;
  bc.seed = run.seed;
  bc.restarts = spec.restarts;
  bc.net_init = spec.net_init;
  if (run.progress) {
    bc.on_epoch = [](int epoch, double mse, double, double mu, double) {
      if (epoch % 50 == 0)
        std::fprintf(stderr, "train: epoch %d mse %.6g mu %.3g\n", epoch, mse, mu);
    };
  }
  BcResult trained = TrainBehaviouralCloning(dataset, bc);
  trained.policy.observation_options = ObservationConvention(env, noise);  // docs/design.md §7.4
  SavePolicy((fs::path(out_dir) / "policy.json").string(), trained.policy);
  if (run.progress) {
    std::fprintf(stderr, "train: %d samples, %d epochs, mse %.6g (%s), %.2f s\n", trained.samples,
                 trained.training.epochs, trained.training.mse_final,
                 trained.training.stop_reason.c_str(), trained.train_seconds);
  }

  // 3. execution: sensor noise at the demonstration level, fresh seeds, no
  // disturbance; grid36 with its trajectories for the pictures
  auto policy = std::make_shared<const Policy>(trained.policy);
  Options eval_options = spec.env_options;
  eval_options["sensor_noise_deg"] = spec.sensor_noise_deg;
  json evaluations = json::object();
  TrainingRow t;
  t.teacher = spec.teacher;
  t.demos = std::to_string(spec.demos) + " x " +
            std::to_string(static_cast<int>(spec.demo_duration_s)) + " s";
  t.init = spec.init;
  t.sensor_noise_deg = spec.sensor_noise_deg;
  t.actuator_noise_power = spec.actuator_noise_power;
  t.hidden = spec.hidden;
  t.target = spec.target;
  t.inputs = spec.inputs;
  t.goal = bc.goal;
  t.final_mse = trained.training.mse_final;
  t.epochs = trained.training.epochs;
  t.train_seconds = trained.train_seconds;
  t.restarts = spec.restarts;
  t.samples = trained.samples;
  json row = ResultsRow(experiment, t);
  row["stop_reason"] = trained.training.stop_reason;
  if (spec.seed_train_seconds > 0) row["seed_train_seconds"] = spec.seed_train_seconds;
  for (const std::string& protocol : run.protocols) {
    EvaluationJob eval;
    eval.env_id = spec.env_id;
    eval.options = eval_options;
    eval.policy = policy;
    eval.protocol = protocol;
    eval.return_trajectories = protocol == "grid36";
    eval.duration_s = spec.eval_duration_s;
    const v1::EvaluateReply r = EvaluateOnServer(client, eval);
    evaluations[protocol] = {
        {"episodes", r.episodes()},
        {"successes", r.successes()},
        {"success_rate", r.success_rate()},
        {"per_episode",
         OutcomesToJson(r, eval.return_trajectories ? env.state_dim : 0, env.action_space.dim())}};
    row[protocol] = Fraction(r);
    if (run.progress)
      std::fprintf(stderr, "evaluate %s: %s\n", protocol.c_str(), Fraction(r).c_str());
  }

  // 4. the teacher's map for the report, then results.json
  const json teacher_map = TeacherMap(client, spec, env, dataset.episodes.at(0).initial_state);
  json results = ResultsHeader("imitation", experiment, spec.env_id, env);
  results["env"]["options"] = OptionsToJson(InEffect(env, eval_options));
  results["row"] = row;
  results["evaluations"] = evaluations;
  results["teacher_map"] = teacher_map;
  results["training"] = {{"mse_history", trained.training.mse},
                         {"mu_history", trained.training.mu},
                         {"stop_reason", trained.training.stop_reason}};
  results["files"] = {{"dataset", "dataset"}, {"policy", "policy.json"}};
  WriteResults((fs::path(out_dir) / "results.json").string(), results);
  return results;
}

}  // namespace demogym
