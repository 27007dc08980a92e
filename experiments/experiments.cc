#include "experiments/experiments.h"

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "clients/cpp/demonstrations.h"
#include "learners/behavioural_cloning.h"
#include "learners/dataset.h"
#include "learners/policy_file.h"

namespace demogym {
namespace {

nlohmann::json OutcomesToJson(const v1::EvaluateReply& r) {
  nlohmann::json out = nlohmann::json::array();
  for (const v1::EpisodeOutcome& o : r.outcomes()) {
    out.push_back(
        {{"index", o.index()},
         {"seed", o.seed()},
         {"initial_state", std::vector<double>(o.initial_state().begin(), o.initial_state().end())},
         {"success", o.success()},
         {"terminated", o.terminated()},
         {"steps", o.steps()},
         {"final_window_mean",
          std::vector<double>(o.final_window_mean().begin(), o.final_window_mean().end())}});
  }
  return out;
}

std::string Fraction(const v1::EvaluateReply& r) {
  return std::to_string(r.successes()) + "/" + std::to_string(r.episodes());
}

}  // namespace

namespace {

// one row of SPEC §8's table; one tansig hidden layer of 5, 500 epochs
ExperimentSpec Row(const char* name, int teacher, int demos, const char* init,
                   double sensor_noise_deg, double actuator_noise_power, const char* seed_result,
                   double seed_train_seconds = 0) {
  ExperimentSpec s;
  s.name = name;
  s.env_id = teacher == 1 ? "CartPoleSwingUp-v0" : "CartPoleSwingUpHome-v0";
  s.teacher = teacher == 1 ? "bangbang-pd" : "energy-lqr";
  s.demos = demos;
  s.init = init;
  s.sensor_noise_deg = sensor_noise_deg;
  s.actuator_noise_power = actuator_noise_power;
  // teacher 1's nets see (theta, thetadot), teacher 2's the whole observation
  if (teacher == 1) s.inputs = {"theta", "theta_dot"};
  s.seed_result = seed_result;
  s.seed_train_seconds = seed_train_seconds;
  return s;
}

// Issue 6: imitation of furuta-energy-lqr. Seed 000 identifies the Furuta
// pendulum but has no imitation experiment, so the recipe follows seed 001:
// 10 demonstrations from random starts (beta0 ~ U(-pi, pi), rates ~ N(0,
// 0.1^2)), 15 s each, 1 deg sensor noise, an actuator disturbance of std
// 0.02 N m held 1 s (power 4e-4 N^2 m^2, about 10 % of the teacher's RMS
// torque of 0.19 N m over such demonstrations), goal = that power, one
// tansig layer of 10, LM, 500 epochs, best of 5 restarts. Choices, measured
// on grid36 over collect/training seeds (docs/decisions.md):
// - the net imitates the teacher's own output, which the dataset records
//   beside the applied torque; imitating the applied torque, as seed 001,
//   gives 24-30/36 (30 s demos, seeds 0-2): the held disturbance is
//   correlated with the state and blurs the law;
// - 15 s demos (35, 34, 33, 31, 33 for seeds 0-4): with 30 s, 85 % of the
//   samples are balancing and the swing from near hanging is learnt by
//   chance (36 and 10 for seeds 0, 1; 20 s: 27, 36);
// - 10 hidden units (5 reach 0-28/36); alpha and the rates as they are and
//   beta as sin/cos (beta wraps at hanging, where the swing law is smooth in
//   sin/cos).
ExperimentSpec FurutaBc() {
  ExperimentSpec s;
  s.name = "furuta-bc";
  s.env_id = "FurutaSwingUp-v0";
  s.teacher = "furuta-energy-lqr";
  s.demos = 10;
  s.demo_duration_s = 15;
  s.init = "random";
  s.sensor_noise_deg = 1.0;
  s.actuator_noise_power = 4e-4;
  s.hidden = {10};
  s.inputs = {"alpha", "alpha_dot", "sin(beta)", "cos(beta)", "beta_dot"};
  s.target = "teacher";
  s.source = "issue 6 (seed 000 system, seed 001 recipe)";
  s.seed_result = "";
  s.target_result = ">= 30/36";
  return s;
}

// Issue 7: imitation of muscle-pid on MuscleArmReach-v0. Seed 003 identifies
// the PWM-driven muscle arm but has no imitation experiment, so the recipe
// follows seed 001: 10 demonstrations from random targets (theta_ref ~
// U(-50, 50) deg, start at rest), 20 s each, the demonstration sensor noise
// of 0.5 deg (docs/decisions.md), an actuator disturbance of std 0.005 held
// 1 s (power 2.5e-5, about 10 % of the teacher's RMS u of 0.048 over such
// demonstrations; 1 s as seed 001). The net sees the whole observation
// [theta, thetadot, p1, p2, theta_ref] (static: the PID's integral is not
// observed; the plant integrates u, so the P and D parts carry the task and
// the pressures hold the integrated history), 5 tansig units, and imitates
// the teacher's own output with goal 0 (the 500 epochs run out: the clean
// teacher output has no noise floor to stop at). Over demonstration seeds
// 0-2: 36, 35, 35 of 36 on grid36 (imitating the applied u with goal = the
// power: 35, 34, 34; the other configurations tried are in
// docs/decisions.md).
ExperimentSpec MuscleBc() {
  ExperimentSpec s;
  s.name = "muscle-bc";
  s.env_id = "MuscleArmReach-v0";
  s.teacher = "muscle-pid";
  s.demos = 10;
  s.demo_duration_s = 20;
  s.init = "random";
  s.sensor_noise_deg = 0.5;
  s.actuator_noise_power = 2.5e-5;
  s.actuator_noise_hold_s = 1.0;
  s.hidden = {5};
  s.target = "teacher";
  s.goal = 0;
  s.source = "issue 7 (seed 003 system, seed 001 recipe)";
  s.seed_result = "";
  s.target_result = ">= 30/36";
  return s;
}

}  // namespace

const std::vector<ExperimentSpec>& SeedExperiments() {
  // SPEC §8, seed 001 tables 5.2 and 5.3
  static const std::vector<ExperimentSpec>* const specs = new std::vector<ExperimentSpec>{
      Row("cartpole-t1-e1", 1, 5, "fixed", 1.0, 0.1, "36/36"),
      Row("cartpole-t1-e2", 1, 5, "fixed", 3.0, 0.9, "36/36"),
      Row("cartpole-t1-e3", 1, 2, "fixed", 1.0, 0.1, "36/36"),
      Row("cartpole-t2-fixed5", 2, 5, "fixed", 0.1, 0.05, "low (fails)"),
      Row("cartpole-t2-rand5", 2, 5, "random", 0.1, 0.05, "~2/36"),
      Row("cartpole-t2-rand10", 2, 10, "random", 0.1, 0.05, "36/36", 46),
      FurutaBc(),
      MuscleBc(),
  };
  return *specs;
}

const ExperimentSpec& FindExperiment(const std::string& name) {
  std::string known;
  for (const ExperimentSpec& s : SeedExperiments()) {
    if (s.name == name) return s;
    known += (known.empty() ? "" : ", ") + s.name;
  }
  throw NotFound("unknown experiment '" + name + "'; experiments: " + known);
}

nlohmann::json RunExperiment(Client* client, const ExperimentSpec& spec,
                             const ExperimentOverrides& overrides, const std::string& out_dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw InvalidArgument("cannot create " + out_dir + ": " + ec.message());
  Options noise = spec.env_options;
  noise["sensor_noise_deg"] = spec.sensor_noise_deg;
  noise["actuator_noise_power"] = spec.actuator_noise_power;
  noise["actuator_noise_hold_s"] = spec.actuator_noise_hold_s;

  // 1. demonstrations
  DemonstrationJob job;
  job.env_id = spec.env_id;
  job.options = noise;
  job.teacher_id = spec.teacher;
  job.episodes = spec.demos;
  job.seed = overrides.seed;
  job.init = spec.init;
  job.duration_s = spec.demo_duration_s;
  job.progress = overrides.progress;
  Demonstrations demos = CollectDemonstrations(client, job);
  Dataset dataset;
  dataset.dataset_id = "demogym/" + spec.name + "-v0";
  dataset.env_id = spec.env_id;
  dataset.observation_space = demos.spec.observation_space;
  dataset.action_space = demos.spec.action_space;
  dataset.provenance = {{"env_id", spec.env_id},
                        {"experiment", spec.name},
                        {"teacher", spec.teacher},
                        {"env_options",
                         {{"sensor_noise_deg", spec.sensor_noise_deg},
                          {"actuator_noise_power", spec.actuator_noise_power},
                          {"actuator_noise_hold_s", spec.actuator_noise_hold_s}}},
                        {"episodes", spec.demos},
                        {"seed", overrides.seed},
                        {"init", spec.init},
                        {"duration_s", spec.demo_duration_s},
                        {"dt", demos.spec.dt},
                        {"observation_names", demos.spec.observation_space.names},
                        {"action_names", demos.spec.action_space.names},
                        {"state_names", demos.spec.state_names}};
  dataset.episodes = std::move(demos.episodes);
  WriteDataset((fs::path(out_dir) / "dataset").string(), dataset);

  // 2. behavioural cloning
  BcOptions bc;
  bc.hidden = spec.hidden;
  bc.inputs = spec.inputs;
  bc.epochs = overrides.epochs > 0 ? overrides.epochs : spec.epochs;
  bc.target = spec.target;
  bc.goal = spec.goal >= 0 ? spec.goal : spec.actuator_noise_power;
  bc.seed = overrides.seed;
  bc.restarts = spec.restarts;
  if (overrides.progress) {
    bc.on_epoch = [](int epoch, double mse, double, double mu, double) {
      if (epoch % 50 == 0)
        std::fprintf(stderr, "train: epoch %d mse %.6g mu %.3g\n", epoch, mse, mu);
    };
  }
  BcResult trained = TrainBehaviouralCloning(dataset, bc);
  SavePolicy((fs::path(out_dir) / "policy.json").string(), trained.policy);
  if (overrides.progress) {
    std::fprintf(stderr, "train: %d samples, %d epochs, mse %.6g (%s), %.2f s\n", trained.samples,
                 trained.training.epochs, trained.training.mse_final,
                 trained.training.stop_reason.c_str(), trained.train_seconds);
  }

  // 3. execution: sensor noise at the demonstration level, fresh seeds, no disturbance
  auto policy = std::make_shared<const Policy>(trained.policy);
  nlohmann::json evaluations = nlohmann::json::object();
  nlohmann::json row = {
      {"experiment", spec.name},
      {"teacher", spec.teacher},
      {"demos", std::to_string(spec.demos) + " x " +
                    std::to_string(static_cast<int>(spec.demo_duration_s)) + " s"},
      {"init", spec.init},
      {"sensor_noise_deg", spec.sensor_noise_deg},
      {"actuator_noise_power", spec.actuator_noise_power},
      {"hidden", spec.hidden},
      {"source", spec.source},
      {"seed_result", spec.seed_result},
      {"target_result", spec.target_result},
      {"target", spec.target},
      {"inputs", spec.inputs},
      {"goal", bc.goal},
      {"final_mse", trained.training.mse_final},
      {"epochs", trained.training.epochs},
      {"stop_reason", trained.training.stop_reason},
      {"train_seconds", trained.train_seconds},
      {"restarts", spec.restarts},
      {"train_seconds_per_restart", trained.train_seconds / spec.restarts},
      {"samples", trained.samples}};
  if (spec.seed_train_seconds > 0) row["seed_train_seconds"] = spec.seed_train_seconds;
  for (const std::string& protocol : overrides.protocols) {
    EvaluationJob eval;
    eval.env_id = spec.env_id;
    eval.options = spec.env_options;
    eval.options["sensor_noise_deg"] = spec.sensor_noise_deg;
    eval.policy = policy;
    eval.protocol = protocol;
    const v1::EvaluateReply r = EvaluateOnServer(client, eval);
    evaluations[protocol] = {{"episodes", r.episodes()},
                             {"successes", r.successes()},
                             {"success_rate", r.success_rate()},
                             {"per_episode", OutcomesToJson(r)}};
    row[protocol] = Fraction(r);
    if (overrides.progress)
      std::fprintf(stderr, "evaluate %s: %s\n", protocol.c_str(), Fraction(r).c_str());
  }
  nlohmann::json results = {{"experiment", spec.name},
                            {"env_id", spec.env_id},
                            {"row", row},
                            {"evaluations", evaluations},
                            {"training",
                             {{"mse_history", trained.training.mse},
                              {"mu_history", trained.training.mu},
                              {"stop_reason", trained.training.stop_reason}}},
                            {"files", {{"dataset", "dataset"}, {"policy", "policy.json"}}}};
  std::ofstream out(fs::path(out_dir) / "results.json");
  out << results.dump(1) << "\n";
  return results;
}

}  // namespace demogym
