#include "experiments/benchmark/cell.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <utility>
#include <vector>

#include "clients/cpp/demonstrations.h"
#include "core/statistics.h"
#include "core/status.h"
#include "experiments/dagger.h"
#include "experiments/imitation.h"
#include "experiments/results_file.h"
#include "learners/behavioural_cloning.h"
#include "learners/dataset.h"
#include "learners/features.h"
#include "learners/mlp_ensemble.h"
#include "learners/policy_controller.h"
#include "learners/policy_file.h"

namespace demogym {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

EnvSpec ListedEnv(Client* client, const std::string& env_id) {
  for (EnvSpec& spec : client->ListEnvs().envs) {
    if (spec.id == env_id) return spec;
  }
  throw InvalidArgument("the server does not list env '" + env_id + "'");
}

// L labels as n = ceil(L / M) episodes of floor(L / n) steps.
struct Split {
  int episodes = 0;
  int steps = 0;
};

Split SplitLabels(int labels, int max_steps, const std::string& what) {
  if (labels < 1 || max_steps < 1) {
    throw InvalidArgument(what + ": a budget of " + std::to_string(labels) +
                          " labels leaves none for this collection; give a larger budget");
  }
  Split s;
  s.episodes = (labels + max_steps - 1) / max_steps;
  s.steps = labels / s.episodes;
  return s;
}

int MaxSteps(double duration_s, double dt) {
  return static_cast<int>(std::lround(std::floor(duration_s / dt + 1e-9)));
}

double NumberParameter(const json& p, const char* name, double fallback) {
  if (!p.contains(name)) return fallback;
  if (!p.at(name).is_number()) {
    throw InvalidArgument(std::string("learner parameter ") + name + " must be a number");
  }
  return p.at(name).get<double>();
}

double OptionNumber(const Options& options, const char* name, double fallback) {
  const auto it = options.find(name);
  if (it == options.end() || !std::holds_alternative<double>(it->second)) return fallback;
  return std::get<double>(it->second);
}

int Labels(const std::vector<Trajectory>& episodes) {
  int n = 0;
  for (const Trajectory& t : episodes) n += t.steps();
  return n;
}

json StepsOf(const std::vector<Trajectory>& episodes) {
  json out = json::array();
  for (const Trajectory& t : episodes) out.push_back(t.steps());
  return out;
}

// One collection of the cell, and its record in run.json.
struct Collection {
  DemonstrationJob job;
  Dataset dataset;
  json record;
};

Collection Collect(Client* client, const BenchmarkTask& task, const Options& options,
                   const std::string& init, uint64_t seed, int first_episode, Split split,
                   double dt, const std::string& what) {
  Collection c;
  c.job.env_id = task.env_id;
  c.job.options = options;
  c.job.teacher_id = task.teacher;
  c.job.teacher_options = task.teacher_options;
  c.job.episodes = split.episodes;
  c.job.first_episode = first_episode;
  c.job.seed = seed;
  c.job.init = init;
  c.job.duration_s = split.steps * dt;
  c.job.progress = false;  // the cell prints one line (RunBenchmarkCell)
  Demonstrations demos = CollectDemonstrations(client, c.job);
  c.dataset = DatasetOfDemonstrations("demogym/benchmark-" + task.name + "-v0", c.job,
                                      std::move(demos), {{"benchmark_task", task.name}});
  c.record = {{"what", what},
              {"episodes", split.episodes},
              {"first_episode", first_episode},
              {"seed", seed},
              {"init", init},
              {"steps_per_episode", split.steps},
              {"labels", Labels(c.dataset.episodes)},
              {"steps", StepsOf(c.dataset.episodes)}};
  return c;
}

BcOptions TaskBc(const BenchmarkTask& task, const CellRunOptions& options, uint64_t seed) {
  BcOptions bc;
  bc.hidden = task.train.hidden;
  bc.inputs = task.train.inputs;
  bc.target = task.train.target;
  bc.goal = task.train.goal;
  bc.epochs = options.epochs > 0 ? options.epochs : task.train.epochs;
  bc.restarts = task.train.restarts;
  bc.net_init = task.train.net_init;
  bc.seed = seed;
  return bc;
}

json TrainingRecord(const BcResult& r) {
  return {{"samples", r.samples},           {"final_mse", r.training.mse_final},
          {"epochs", r.training.epochs},    {"stop_reason", r.training.stop_reason},
          {"best_restart", r.best_restart}, {"restart_mse", r.restart_mse}};
}

// The protocols' outcomes of a policy or a teacher.
json Evaluations(Client* client, const BenchmarkTask& task,
                 const std::shared_ptr<const Policy>& policy, const std::string& teacher,
                 int act_dim) {
  json out = json::object();
  for (const std::string& protocol : task.protocols) {
    EvaluationJob eval;
    eval.env_id = task.env_id;
    eval.options = task.ExecutionOptions();
    eval.policy = policy;
    if (policy == nullptr) eval.teacher_id = teacher;
    if (policy == nullptr && teacher == task.teacher) eval.teacher_options = task.teacher_options;
    eval.protocol = protocol;
    const v1::EvaluateReply r = EvaluateOnServer(client, eval);
    out[protocol] = {{"episodes", r.episodes()},
                     {"successes", r.successes()},
                     {"success_rate", r.success_rate()},
                     {"per_episode", OutcomesToJson(r, 0, act_dim)}};
  }
  return out;
}

// Every axis step's outcomes of a policy or a teacher (RunCellRobustness).
json AxesOutcomes(Client* client, const BenchmarkTask& task,
                  const std::shared_ptr<const Policy>& policy, const std::string& teacher,
                  int act_dim) {
  json axes = json::array();
  for (const BenchmarkAxis& axis : task.robustness.axes) {
    json steps = json::array();
    for (double value : axis.values) {
      EvaluationJob eval;
      eval.env_id = task.env_id;
      eval.options = task.AxisStepOptions(axis, value);
      eval.policy = policy;
      if (policy == nullptr) eval.teacher_id = teacher;
      if (policy == nullptr && teacher == task.teacher) eval.teacher_options = task.teacher_options;
      eval.protocol = task.robustness.protocol;
      const v1::EvaluateReply r = EvaluateOnServer(client, eval);
      steps.push_back({{"value", value},
                       {"episodes", r.episodes()},
                       {"successes", r.successes()},
                       {"success_rate", r.success_rate()},
                       {"per_episode", OutcomesToJson(r, 0, act_dim)}});
    }
    axes.push_back(
        {{"name", axis.name}, {"option", axis.option}, {"values", axis.values}, {"steps", steps}});
  }
  return axes;
}

void RequireRobustness(const BenchmarkTask& task) {
  if (!task.robustness.enabled()) {
    throw InvalidArgument("task " + task.name + " has no robustness axes in its suite");
  }
}

// A policy that always acts 0: one purelin layer with zero weights.
std::shared_ptr<const Policy> ZeroPolicy(const EnvSpec& env) {
  const int act_dim = env.action_space.dim();
  Mlp net({1, act_dim}, {Activation::kPurelin});
  net.set_input_scaling(Scaling::Identity(1));
  net.set_output_scaling(Scaling::Identity(act_dim));
  net.set_weights(Eigen::VectorXd::Zero(net.num_weights()));
  auto policy = std::make_shared<Policy>(std::move(net));
  policy->env_id = env.id;
  policy->observation_layout = {env.observation_space.names.at(0)};
  policy->action_layout = env.action_space.names;
  return policy;
}

// The dataset of one bootstrap resample of `data`'s samples, as one episode.
Dataset Resample(const Dataset& data, uint64_t draw_seed) {
  std::vector<std::pair<int, int>> index;  // (episode, step)
  for (int e = 0; e < static_cast<int>(data.episodes.size()); ++e) {
    for (int t = 0; t < data.episodes[e].steps(); ++t) index.emplace_back(e, t);
  }
  const int n = static_cast<int>(index.size());
  const Trajectory& first = data.episodes.front();
  Trajectory out;
  out.seed = first.seed;
  out.initial_state = first.initial_state;
  out.observations.resize(n + 1, first.observations.cols());
  out.actions.resize(n, first.actions.cols());
  const bool teacher = first.controller_actions.rows() > 0;
  if (teacher) out.controller_actions.resize(n + 1, first.controller_actions.cols());
  out.rewards = Eigen::VectorXd::Zero(n);
  out.terminations.assign(n, 0);
  out.truncations.assign(n, 0);
  for (int i = 0; i < n; ++i) {
    const auto [e, t] = index[BootstrapDraw(draw_seed, i) % static_cast<uint64_t>(n)];
    const Trajectory& src = data.episodes[e];
    out.observations.row(i) = src.observations.row(t);
    out.actions.row(i) = src.actions.row(t);
    if (teacher) out.controller_actions.row(i) = src.controller_actions.row(t);
  }
  out.observations.row(n) = out.observations.row(n - 1);
  if (teacher) out.controller_actions.row(n) = out.controller_actions.row(n - 1);
  Dataset d = data;
  d.episodes = {std::move(out)};
  return d;
}

// The mean over samples and action components of (pupil - teacher label)^2.
double PupilError(const Policy& pupil, const EnvSpec& env, const Dataset& data) {
  // the observation the data was recorded with (the task's options may add
  // components, e.g. FlexArm-v0's observe_estimate), not the default env's
  EnvSpec recorded = env;
  recorded.observation_space = data.observation_space;
  PolicyController controller(pupil, recorded);
  Eigen::VectorXd action(env.action_space.dim());
  double sum = 0;
  long count = 0;
  for (const Trajectory& t : data.episodes) {
    controller.Reset(t.seed);  // a policy with history starts each episode afresh
    for (int s = 0; s < t.steps(); ++s) {
      controller.Act(t.observations.row(s).transpose(), action);
      sum += (action - t.controller_actions.row(s).transpose()).squaredNorm();
      count += action.size();
    }
  }
  return count > 0 ? sum / count : 0.0;
}

struct Learnt {
  std::shared_ptr<const Policy> policy;
  json collections = json::array();
  json record = json::object();
  int labels = 0;
};

Learnt LearnBc(Client* client, const BenchmarkTask& task, const BenchmarkCell& cell,
               const EnvSpec& env, const CellRunOptions& options) {
  Learnt out;
  const Split split =
      SplitLabels(cell.budget, MaxSteps(task.episode_duration_s, env.dt), "demonstrations");
  Collection c = Collect(client, task, task.env_options, task.init, cell.seed, 0, split, env.dt,
                         "demonstrations");
  BcResult trained = TrainBehaviouralCloning(c.dataset, TaskBc(task, options, cell.seed));
  trained.policy.env_id = task.env_id;
  out.labels = c.record["labels"];
  out.collections.push_back(c.record);
  out.record = {{"training", TrainingRecord(trained)}};
  out.policy = std::make_shared<const Policy>(std::move(trained.policy));
  return out;
}

Learnt LearnEnsemble(Client* client, const BenchmarkTask& task, const BenchmarkCell& cell,
                     const EnvSpec& env, const json& p, const CellRunOptions& options) {
  Learnt out;
  const int members = static_cast<int>(NumberParameter(p, "members", 5));
  const int restarts = static_cast<int>(NumberParameter(p, "member_restarts", 1));
  if (members < 1 || members > 9) throw InvalidArgument("bc-ensemble: members must be in [1, 9]");
  if (FeatureHistorySteps(task.train.inputs) > 1) {  // docs/design.md §8.8
    throw InvalidArgument("bc-ensemble resamples single steps, so inputs k steps back (" +
                          task.train.inputs.back() +
                          ", ...) would read random neighbours; use bc or dagger for this task");
  }
  const Split split =
      SplitLabels(cell.budget, MaxSteps(task.episode_duration_s, env.dt), "demonstrations");
  Collection c = Collect(client, task, task.env_options, task.init, cell.seed, 0, split, env.dt,
                         "demonstrations");
  std::vector<Mlp> nets;
  json trainings = json::array();
  std::unique_ptr<Policy> first;
  for (int k = 0; k < members; ++k) {
    BcOptions bc = TaskBc(task, options, cell.seed + 100 * (k + 1));
    bc.restarts = restarts;
    BcResult r = TrainBehaviouralCloning(Resample(c.dataset, cell.seed + 7919 * (k + 1)), bc);
    trainings.push_back(TrainingRecord(r));
    if (!first) first = std::make_unique<Policy>(r.policy);
    nets.push_back(std::move(r.policy.net));
  }
  auto policy = std::make_shared<Policy>(AverageEnsemble(nets));
  policy->env_id = task.env_id;
  policy->observation_layout = first->observation_layout;
  policy->action_layout = first->action_layout;
  out.policy = policy;
  out.labels = c.record["labels"];
  out.collections.push_back(c.record);
  out.record = {{"members", members}, {"member_restarts", restarts}, {"trainings", trainings}};
  return out;
}

Learnt LearnDart(Client* client, const BenchmarkTask& task, const BenchmarkCell& cell,
                 const EnvSpec& env, const json& p, const CellRunOptions& options) {
  Learnt out;
  const double fraction = NumberParameter(p, "probe_fraction", 0.5);
  if (!(fraction > 0 && fraction < 1)) throw InvalidArgument("dart: probe_fraction in (0, 1)");
  const int max_steps = MaxSteps(task.episode_duration_s, env.dt);
  const int probe_labels = static_cast<int>(std::floor(fraction * cell.budget));
  Collection probe =
      Collect(client, task, task.env_options, task.init, cell.seed, 0,
              SplitLabels(probe_labels, max_steps, "dart probe"), env.dt, "probe demonstrations");
  BcResult pupil = TrainBehaviouralCloning(probe.dataset, TaskBc(task, options, cell.seed));
  pupil.policy.env_id = task.env_id;
  const double sigma2 = PupilError(pupil.policy, env, probe.dataset);
  const int used = probe.record["labels"];

  // the rest of the budget under the injected noise
  const double hold = OptionNumber(task.env_options, "actuator_noise_hold_s", 1.0);
  const double base_power = OptionNumber(task.env_options, "actuator_noise_power", 0.0);
  Options noisy = task.env_options;
  noisy["actuator_noise_power"] = base_power + sigma2 * hold;
  noisy["actuator_noise_hold_s"] = hold;
  Collection rest = Collect(client, task, noisy, task.init, cell.seed, probe.job.episodes,
                            SplitLabels(cell.budget - used, max_steps, "dart noisy demonstrations"),
                            env.dt, "noisy demonstrations");
  rest.record["actuator_noise_power"] = base_power + sigma2 * hold;

  Dataset all = probe.dataset;
  all.episodes.insert(all.episodes.end(), rest.dataset.episodes.begin(),
                      rest.dataset.episodes.end());
  BcOptions bc = TaskBc(task, options, cell.seed + 500);
  bc.target = "teacher";  // the supervisor's labels, not the noisy applied actions
  BcResult trained = TrainBehaviouralCloning(all, bc);
  trained.policy.env_id = task.env_id;
  out.labels = used + rest.record["labels"].get<int>();
  out.collections.push_back(probe.record);
  out.collections.push_back(rest.record);
  out.record = {{"probe_training", TrainingRecord(pupil)},
                {"pupil_mse", sigma2},
                {"injected_std", std::sqrt(sigma2)},
                {"injected_hold_s", hold},
                {"training", TrainingRecord(trained)}};
  out.policy = std::make_shared<const Policy>(std::move(trained.policy));
  return out;
}

Learnt LearnDagger(Client* client, const BenchmarkTask& task, const BenchmarkCell& cell,
                   const EnvSpec& env, const json& p, const CellRunOptions& options) {
  Learnt out;
  const double init_fraction = NumberParameter(p, "init_fraction", 0.4);
  const int rounds = static_cast<int>(NumberParameter(p, "rounds", 3));
  if (!(init_fraction > 0 && init_fraction < 1)) {
    throw InvalidArgument("dagger: init_fraction in (0, 1)");
  }
  if (rounds < 1) throw InvalidArgument("dagger: rounds >= 1");
  const int init_labels = static_cast<int>(std::floor(init_fraction * cell.budget));
  const Split init =
      SplitLabels(init_labels, MaxSteps(task.episode_duration_s, env.dt), "dagger round 0");
  const int round_labels = (cell.budget - init.episodes * init.steps) / rounds;
  const Split round = SplitLabels(
      round_labels, MaxSteps(NumberParameter(p, "round_duration_s", 10), env.dt), "dagger round");

  DaggerSpec s;
  s.env_id = task.env_id;
  s.teacher = task.teacher;
  s.env_options = task.env_options;
  s.teacher_options = task.teacher_options;
  s.init_episodes = init.episodes;
  s.init = task.init;
  s.init_duration_s = init.steps * env.dt;
  s.rounds = rounds;
  s.episodes_per_round = round.episodes;
  s.duration_s = round.steps * env.dt;
  s.beta_schedule = p.value("beta_schedule", "linear:3");
  s.hidden = task.train.hidden;
  s.inputs = task.train.inputs;
  s.target = "teacher";
  s.epochs = options.epochs > 0 ? options.epochs : task.train.epochs;
  s.round_epochs =
      options.epochs > 0 ? options.epochs : static_cast<int>(NumberParameter(p, "round_epochs", 0));
  s.restarts = task.train.restarts;
  s.net_init = task.train.net_init;
  s.round_restarts = static_cast<int>(NumberParameter(p, "round_restarts", 1));
  s.goal = 0;
  s.seed = cell.seed;
  s.validation_episodes = static_cast<int>(NumberParameter(p, "validation_episodes", 20));
  s.grid36 = false;
  s.progress = options.progress;
  s.dataset_id = "demogym/benchmark-" + task.name + "-dagger-v0";
  std::error_code ec;
  fs::remove_all(options.work_dir, ec);  // a fresh loop: nothing resumed
  const DaggerResult d = RunDagger(client, s, options.work_dir);
  fs::remove_all(options.work_dir, ec);
  for (const json& r : d.rounds["rounds"]) {
    out.labels += r["samples"].get<int>();
    out.collections.push_back(
        {{"what", r["round"].get<int>() == 0 ? "demonstrations" : "pupil in the loop"},
         {"round", r["round"]},
         {"beta", r["beta"]},
         {"episodes", r["episodes"]},
         {"labels", r["samples"]}});
  }
  json rounds_record = json::array();
  for (const json& r : d.rounds["rounds"]) {
    rounds_record.push_back(
        {{"round", r["round"]}, {"train_mse", r["train_mse"]}, {"validation", r["validation"]}});
  }
  out.record = {{"rounds", rounds_record},          {"chosen_round", d.chosen_round},
                {"chosen_by", "validation"},        {"beta_schedule", s.beta_schedule},
                {"round_episodes", round.episodes}, {"round_steps", round.steps}};
  out.policy = d.policy;
  return out;
}

}  // namespace

std::string BenchmarkCell::Path() const {
  return task + "/" + learner + "/b" + std::to_string(budget) + "/seed_" + std::to_string(seed);
}

CellResult RunBenchmarkCell(Client* client, const BenchmarkSuite& suite, const BenchmarkCell& cell,
                            const CellRunOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const BenchmarkTask& task = suite.Task(cell.task);
  const BenchmarkLearner& learner = suite.Learner(cell.learner);
  const json p = suite.CellParameters(learner, task, options.quick);
  const EnvSpec env = ListedEnv(client, task.env_id);
  Learnt l;
  if (learner.kind == "bc") {
    l = LearnBc(client, task, cell, env, options);
  } else if (learner.kind == "bc-ensemble") {
    l = LearnEnsemble(client, task, cell, env, p, options);
  } else if (learner.kind == "dart") {
    l = LearnDart(client, task, cell, env, p, options);
  } else if (learner.kind == "dagger") {
    l = LearnDagger(client, task, cell, env, p, options);
  } else {
    throw InvalidArgument("unknown learner kind '" + learner.kind + "'");
  }
  json policy = PolicyToJson(*l.policy);
  if (policy.contains("training") && policy["training"].is_object()) {
    policy["training"].erase("train_seconds");  // run.json holds no wall times
  }
  if (l.labels > cell.budget) {
    throw Internal(cell.Path() + " used " + std::to_string(l.labels) +
                   " teacher labels, over its " + "budget of " + std::to_string(cell.budget));
  }
  json run = {
      {"format", "demogym-benchmark-run"},
      {"suite", suite.name},
      {"suite_version", suite.version},
      {"task", task.name},
      {"env_id", task.env_id},
      {"teacher", task.teacher},
      {"learner", learner.name},
      {"learner_kind", learner.kind},
      {"parameters", p},
      {"budget_index", cell.budget_index},
      {"budget", cell.budget},
      {"seed_index", cell.seed_index},
      {"seed", cell.seed},
      {"epochs_override", options.epochs},
      {"labels", {{"budget", cell.budget}, {"used", l.labels}, {"collections", l.collections}}},
      {"learner_record", l.record},
      {"policy", policy},
      {"evaluations", Evaluations(client, task, l.policy, "", env.action_space.dim())}};
  if (options.progress) {
    std::string line;
    for (const std::string& protocol : task.protocols) {
      const json& e = run["evaluations"][protocol];
      line += " " + protocol + " " + std::to_string(e["successes"].get<int>()) + "/" +
              std::to_string(e["episodes"].get<int>());
    }
    std::fprintf(stderr, "benchmark: %s: %d labels,%s\n", cell.Path().c_str(), l.labels,
                 line.c_str());
  }
  CellResult result;
  result.run = std::move(run);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

json RunReferenceRows(Client* client, const BenchmarkTask& task) {
  const EnvSpec env = ListedEnv(client, task.env_id);
  const int act_dim = env.action_space.dim();
  const json teacher = Evaluations(client, task, nullptr, task.teacher, act_dim);
  const json zero = Evaluations(client, task, ZeroPolicy(env), "", act_dim);
  const json random = Evaluations(client, task, nullptr, "uniform-random", act_dim);
  json protocols = json::object();
  for (const std::string& protocol : task.protocols) {
    protocols[protocol] = {
        {"teacher", teacher[protocol]}, {"zero", zero[protocol]}, {"random", random[protocol]}};
  }
  return {{"format", "demogym-benchmark-reference"},
          {"task", task.name},
          {"env_id", task.env_id},
          {"teacher", task.teacher},
          {"execution_options", OptionsToJson(task.ExecutionOptions())},
          {"protocols", protocols}};
}

bool RobustnessMatches(const json& document, const BenchmarkTask& task) {
  if (!document.is_object() || document.value("protocol", "") != task.robustness.protocol) {
    return false;
  }
  const auto axes_match = [&](const json& axes) {
    if (!axes.is_array() || axes.size() != task.robustness.axes.size()) return false;
    for (size_t i = 0; i < axes.size(); ++i) {
      const BenchmarkAxis& a = task.robustness.axes[i];
      if (axes[i].value("name", "") != a.name || axes[i].value("option", "") != a.option ||
          axes[i].value("values", json()) != json(a.values)) {
        return false;
      }
    }
    return true;
  };
  if (document.contains("rows")) {
    for (const char* who : {"teacher", "zero", "random"}) {
      if (!document["rows"].contains(who) ||
          !axes_match(document["rows"][who].value("axes", json()))) {
        return false;
      }
    }
    return true;
  }
  return axes_match(document.value("axes", json()));
}

json RunCellRobustness(Client* client, const BenchmarkTask& task, const json& run) {
  RequireRobustness(task);
  const std::string source = "run.json of " + run.value("task", std::string("?")) + "/" +
                             run.value("learner", std::string("?")) + " seed " +
                             std::to_string(run.value("seed", 0));
  if (!run.contains("policy")) throw InvalidArgument(source + " holds no policy");
  const auto policy = std::make_shared<const Policy>(PolicyFromJson(run.at("policy"), source));
  const EnvSpec env = ListedEnv(client, task.env_id);
  return {{"format", "demogym-benchmark-robustness"},
          {"task", task.name},
          {"learner", run.at("learner")},
          {"budget", run.at("budget")},
          {"seed", run.at("seed")},
          {"protocol", task.robustness.protocol},
          {"axes", AxesOutcomes(client, task, policy, "", env.action_space.dim())}};
}

json RunReferenceRobustness(Client* client, const BenchmarkTask& task) {
  RequireRobustness(task);
  const EnvSpec env = ListedEnv(client, task.env_id);
  const int act_dim = env.action_space.dim();
  return {
      {"format", "demogym-benchmark-reference-robustness"},
      {"task", task.name},
      {"protocol", task.robustness.protocol},
      {"rows",
       {{"teacher", {{"axes", AxesOutcomes(client, task, nullptr, task.teacher, act_dim)}}},
        {"zero", {{"axes", AxesOutcomes(client, task, ZeroPolicy(env), "", act_dim)}}},
        {"random", {{"axes", AxesOutcomes(client, task, nullptr, "uniform-random", act_dim)}}}}}};
}

}  // namespace demogym
