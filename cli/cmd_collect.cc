// `demogym collect`: teacher demonstrations into a Minari-layout dataset,
// and `demogym evaluate`: a teacher scored by the execution protocol.
#include <algorithm>
#include <cctype>
#include <iomanip>
#include <iostream>

#include "cli/cli.h"
#include "clients/cpp/demonstrations.h"
#include "learners/dataset.h"
#include "learners/policy_file.h"

namespace demogym {
namespace cli {
namespace {

// "CartPoleSwingUp-v0" + "bangbang-pd" -> "demogym/cartpoleswingup-bangbang-pd-v0"
std::string DefaultDatasetId(const std::string& env_id, const std::string& teacher) {
  std::string name = env_id.substr(0, env_id.rfind("-v"));
  std::transform(name.begin(), name.end(), name.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return "demogym/" + name + "-" + teacher + "-v0";
}

nlohmann::json OptionsToJson(const Options& options) {
  nlohmann::json out = nlohmann::json::object();
  for (const auto& [name, value] : options) out[name] = OptionValueToJson(value);
  return out;
}

}  // namespace

Options EnvOptionsFromFlags(const Args& args) {
  Options options;
  for (const std::string& assignment : args.GetAll("option")) {
    std::pair<std::string, OptionValue> option = ParseOptionAssignment(assignment);
    options[option.first] = option.second;
  }
  const std::pair<const char*, const char*> shortcuts[] = {
      {"sensor-noise-deg", "sensor_noise_deg"},
      {"actuator-noise-power", "actuator_noise_power"},
      {"actuator-noise-hold", "actuator_noise_hold_s"}};
  for (const auto& [flag, name] : shortcuts) {
    if (!args.Has(flag)) continue;
    if (options.count(name) > 0) {
      throw UsageError("--" + std::string(flag) + " and --option " + name + "=... both given");
    }
    options[name] = args.GetDouble(flag, 0.0);
  }
  return options;
}

Options TeacherOptionsFromFlags(const Args& args) {
  Options options;
  for (const std::string& assignment : args.GetAll("teacher-option")) {
    std::pair<std::string, OptionValue> option = ParseOptionAssignment(assignment);
    options[option.first] = option.second;
  }
  return options;
}

const char kCollectUsage[] =
    "usage: demogym collect ENV --teacher T --episodes N --out DIR [--seed S]\n"
    "           [--init fixed|random] [--duration S] [--sensor-noise-deg X]\n"
    "           [--actuator-noise-power P] [--actuator-noise-hold S]\n"
    "           [--option name=value ...] [--teacher-option name=value ...]\n"
    "           [--dataset-id NS/NAME-vN] [--endpoint E] [--json]\n"
    "\n"
    "Runs the teacher server-side and writes a Minari-layout dataset to DIR\n"
    "(DIR/data/main_data.hdf5 + metadata.json), atomically: a crash leaves the\n"
    "previous dataset or none. Resumable: each answered request's episodes go\n"
    "to the journal DIR.journal/ first; a job interrupted and started again with\n"
    "the same arguments resumes after the last complete request and ends with\n"
    "the same dataset (the journal is removed once the dataset is written).\n"
    "  --episodes N      number of demonstrations (1..100000; split into requests\n"
    "                    within the server's --max-episodes)\n"
    "  --seed S          episode k is seeded S + k (default 0)\n"
    "  --init MODE       fixed: the task's nominal start (cart-pole [pi,0,0,0]);\n"
    "                    random: the task's start distribution (default fixed)\n"
    "  --duration S      seconds per demonstration (default 50)\n"
    "  noise flags       as env options sensor_noise_deg, actuator_noise_power,\n"
    "                    actuator_noise_hold_s (default off)\n";

int RunCollect(const std::vector<std::string>& argv) {
  std::vector<FlagSpec> flags = CommonFlags();
  for (const char* name :
       {"teacher", "episodes", "out", "seed", "init", "duration", "sensor-noise-deg",
        "actuator-noise-power", "actuator-noise-hold", "dataset-id", "episodes-per-request"}) {
    flags.push_back({name, true, false});
  }
  flags.push_back({"option", true, true});
  flags.push_back({"teacher-option", true, true});
  const Args args(argv, flags);
  if (args.positional().size() != 1) throw UsageError("collect takes one ENV");
  for (const char* required : {"teacher", "episodes", "out"}) {
    if (!args.Has(required)) throw UsageError(std::string("--") + required + " is required");
  }
  DemonstrationJob job;
  job.env_id = args.positional()[0];
  job.teacher_id = *args.Get("teacher");
  job.episodes = static_cast<int>(args.GetInt("episodes", 0));
  if (job.episodes < 1 || job.episodes > 100000) {
    throw UsageError("--episodes must be between 1 and at most 100000 (one dataset)");
  }
  job.seed = args.GetUint64("seed", 0);
  job.init = args.Get("init").value_or("fixed");
  if (job.init != "fixed" && job.init != "random") {
    throw UsageError("--init must be fixed or random, got '" + job.init + "'");
  }
  job.duration_s = args.GetDouble("duration", 50.0);
  if (!(job.duration_s > 0)) throw UsageError("--duration must be a positive number of seconds");
  job.options = EnvOptionsFromFlags(args);
  job.teacher_options = TeacherOptionsFromFlags(args);
  job.episodes_per_request = static_cast<int>(args.GetInt("episodes-per-request", 0));
  const std::string out_dir = *args.Get("out");
  job.journal_dir = JournalDirFor(out_dir);

  // collect, then write the dataset in one atomic step
  Session session(args);
  Demonstrations demos = CollectDemonstrations(&session.client(), job);
  Dataset dataset;
  dataset.dataset_id =
      args.Get("dataset-id").value_or(DefaultDatasetId(job.env_id, job.teacher_id));
  dataset.env_id = job.env_id;
  dataset.observation_space = demos.spec.observation_space;
  dataset.action_space = demos.spec.action_space;
  dataset.provenance = {{"env_id", job.env_id},
                        {"env_options", OptionsToJson(job.options)},
                        {"teacher", job.teacher_id},
                        {"teacher_options", OptionsToJson(job.teacher_options)},
                        {"episodes", job.episodes},
                        {"seed", job.seed},
                        {"init", job.init},
                        {"duration_s", job.duration_s},
                        {"dt", demos.spec.dt},
                        {"observation_names", demos.spec.observation_space.names},
                        {"action_names", demos.spec.action_space.names},
                        {"state_names", demos.spec.state_names}};
  dataset.episodes = std::move(demos.episodes);
  WriteDataset(out_dir, dataset);
  RemoveJournal(job.journal_dir);

  int successes = 0;
  for (const Trajectory& t : dataset.episodes) successes += t.success;
  if (args.Has("json")) {
    nlohmann::json out = {{"out", out_dir},
                          {"dataset_id", dataset.dataset_id},
                          {"env_id", job.env_id},
                          {"teacher", job.teacher_id},
                          {"episodes", dataset.episodes.size()},
                          {"total_steps", dataset.total_steps()},
                          {"successes", successes}};
    std::cout << out.dump() << std::endl;
  } else {
    std::cout << "wrote " << dataset.episodes.size() << " episodes (" << dataset.total_steps()
              << " steps, " << successes << " successful) of " << job.teacher_id << " on "
              << job.env_id << " to " << out_dir << " as " << dataset.dataset_id << "\n";
  }
  return 0;
}

const char kEvaluateUsage[] =
    "usage: demogym evaluate ENV (--policy POLICY.json | --teacher T)\n"
    "           [--protocol grid36|random:N,SEED]\n"
    "           [--duration S] [--sensor-noise-deg X] [--seed S]\n"
    "           [--option name=value ...] [--teacher-option name=value ...]\n"
    "           [--endpoint E] [--json]\n"
    "\n"
    "Scores a controller server-side with the execution protocol of SPEC §8:\n"
    "grid36 starts at theta0 = k*10 deg (k = 0..35, other states 0), episode k\n"
    "seeded S + k (default S = 1000000, fresh against collect's seeds);\n"
    "random:N,SEED draws N starts from the task's distribution. No actuator\n"
    "disturbance unless asked. --duration defaults to the env's episode length.\n";

int RunEvaluate(const std::vector<std::string>& argv) {
  std::vector<FlagSpec> flags = CommonFlags();
  for (const char* name : {"teacher", "policy", "protocol", "duration", "sensor-noise-deg", "seed",
                           "actuator-noise-power", "actuator-noise-hold"}) {
    flags.push_back({name, true, false});
  }
  flags.push_back({"option", true, true});
  flags.push_back({"teacher-option", true, true});
  const Args args(argv, flags);
  if (args.positional().size() != 1) throw UsageError("evaluate takes one ENV");
  if (args.Has("teacher") == args.Has("policy")) {
    throw UsageError("give one controller: --policy POLICY.json or --teacher T");
  }
  EvaluationJob job;
  job.env_id = args.positional()[0];
  if (args.Has("policy")) {
    job.policy = std::make_shared<const Policy>(LoadPolicy(*args.Get("policy")));
  } else {
    job.teacher_id = *args.Get("teacher");
  }
  const std::string controller = args.Has("policy") ? *args.Get("policy") : job.teacher_id;
  job.protocol = args.Get("protocol").value_or("grid36");
  job.seed = args.GetUint64("seed", 1000000);
  job.duration_s = args.GetDouble("duration", 0.0);
  if (job.duration_s < 0) throw UsageError("--duration must be positive");
  job.options = EnvOptionsFromFlags(args);
  job.teacher_options = TeacherOptionsFromFlags(args);

  Session session(args);
  const v1::EvaluateReply r = EvaluateOnServer(&session.client(), job);
  if (args.Has("json")) {
    nlohmann::json per_episode = nlohmann::json::array();
    for (const v1::EpisodeOutcome& o : r.outcomes()) {
      per_episode.push_back(
          {{"index", o.index()},
           {"seed", o.seed()},
           {"initial_state",
            std::vector<double>(o.initial_state().begin(), o.initial_state().end())},
           {"success", o.success()},
           {"terminated", o.terminated()},
           {"steps", o.steps()},
           {"total_reward", o.total_reward()},
           {"final_window_mean",
            std::vector<double>(o.final_window_mean().begin(), o.final_window_mean().end())}});
    }
    nlohmann::json out = {{"env_id", job.env_id},       {"teacher", job.teacher_id},
                          {"protocol", r.protocol()},   {"episodes", r.episodes()},
                          {"successes", r.successes()}, {"success_rate", r.success_rate()},
                          {"per_episode", per_episode}};
    std::cout << out.dump() << std::endl;
  } else {
    for (const v1::EpisodeOutcome& o : r.outcomes()) {
      std::cout << std::setw(4) << o.index() << "  start";
      for (double x : o.initial_state())
        std::cout << " " << std::setw(9) << std::setprecision(4) << x;
      std::cout << "  " << (o.success() ? "success" : (o.terminated() ? "terminated" : "fail"))
                << "\n";
    }
    std::cout << controller << " on " << job.env_id << ", " << r.protocol() << ": " << r.successes()
              << "/" << r.episodes() << " successes (" << std::setprecision(3)
              << 100.0 * r.success_rate() << " %)\n";
  }
  return 0;
}

}  // namespace cli
}  // namespace demogym
