// `demogym evaluate`: a policy or a teacher scored server-side by the
// execution protocol (docs/design.md §8).
#include <iomanip>
#include <iostream>

#include "cli/cli.h"
#include "clients/cpp/demonstrations.h"
#include "core/files.h"
#include "core/statistics.h"
#include "learners/dataset_merge.h"
#include "learners/policy_file.h"
#include "teachers/common/parallel_episodes.h"

namespace demogym {
namespace cli {
namespace {

ExecutionProtocol ParseProtocolFlag(const std::string& text) {
  try {
    return ParseExecutionProtocol(text);
  } catch (const Error& e) {
    throw UsageError(e.what());
  }
}

// the --json result
nlohmann::json EvaluationToJson(const std::string& env_id, const std::string& teacher,
                                const v1::EvaluateReply& r, const Interval& wilson) {
  nlohmann::json per_episode = nlohmann::json::array();
  for (const v1::EpisodeOutcome& o : r.outcomes()) {
    per_episode.push_back(
        {{"index", o.index()},
         {"seed", o.seed()},
         {"initial_state", std::vector<double>(o.initial_state().begin(), o.initial_state().end())},
         {"success", o.success()},
         {"terminated", o.terminated()},
         {"steps", o.steps()},
         {"total_reward", o.total_reward()},
         {"final_window_mean",
          std::vector<double>(o.final_window_mean().begin(), o.final_window_mean().end())}});
  }
  return {{"env_id", env_id},
          {"teacher", teacher},
          {"protocol", r.protocol()},
          {"episodes", r.episodes()},
          {"successes", r.successes()},
          {"success_rate", r.success_rate()},
          {"wilson95", {wilson.low, wilson.high}},
          {"per_episode", per_episode}};
}

}  // namespace

const char kEvaluateUsage[] =
    "usage: demogym evaluate ENV (--policy POLICY.json | --teacher T)\n"
    "           [--protocol grid36|random:N,SEED] [--duration S] [--seed S]\n"
    "           [--sensor-noise-deg X] [--actuator-noise-power P]\n"
    "           [--actuator-noise-hold S] [--option name=value ...]\n"
    "           [--teacher-option name=value ...] [--out OUTCOMES.json]\n"
    "           [--shard I/N] [common flags]\n"
    "\n"
    "Scores a controller server-side with the execution protocol of docs/design.md §8\n"
    "and prints each episode and the successes with their Wilson 95 % interval\n"
    "(--json: \"wilson95\": [low, high]). A policy runs under the observation\n"
    "options it records (e.g. angle_wrap, see `demogym envs`); --option with\n"
    "another value for one is refused.\n"
    "  --policy FILE, --teacher T\n"
    "                    the controller: a policy file of demogym train or\n"
    "                    dagger, or a teacher of ENV (one of the two is required)\n"
    "  --protocol P      grid36: 36 starts theta0 = k*10 deg (k = 0..35, other\n"
    "                    states 0), episode k seeded S + k; random:N,SEED: N\n"
    "                    starts from the task's distribution, episode k seeded\n"
    "                    SEED + k (default grid36)\n"
    "  --seed S          grid36's first seed (default 1000000, apart from\n"
    "                    collect's seeds)\n"
    "  --duration S      seconds per episode (default: the env's episode length)\n"
    "  --sensor-noise-deg X, --actuator-noise-power P, --actuator-noise-hold S\n"
    "                    the env options of those names (default: the env's own;\n"
    "                    no actuator disturbance unless asked)\n"
    "  --option name=value, --teacher-option name=value\n"
    "                    env and teacher options, repeatable (default: theirs)\n"
    "  --out FILE        also write the --json result to FILE, atomically (default:\n"
    "                    none); its folders are created\n"
    "  --shard I/N       only shard I of the protocol's K episodes (grid36: the\n"
    "                    grid's, random:N,SEED: N), the contiguous block\n"
    "                    k = floor(I*K/N) .. floor((I+1)*K/N) - 1, each seeded and\n"
    "                    started as in the whole protocol; needs --out (default:\n"
    "                    the whole protocol); `demogym merge --evaluations --out\n"
    "                    FILE PART...` sums the parts into the whole result.\n"
    "With several servers (--endpoint A,B) the episodes are spread over them\n"
    "and the result is the one-server result.\n"
    "Common flags (--endpoint, --threads, --timeout, --tries, --curve-*, --json):\n"
    "demogym --help.\n";

int RunEvaluate(const std::vector<std::string>& argv) {
  std::vector<FlagSpec> flags = SessionFlags();
  for (const char* name : {"teacher", "policy", "protocol", "duration", "sensor-noise-deg", "seed",
                           "actuator-noise-power", "actuator-noise-hold", "shard", "out"}) {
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
  if (job.policy != nullptr) {
    // the policy's observation convention applies; a conflicting option is bad usage
    try {
      job.options = WithObservationConvention(job.policy->observation_options, job.options,
                                              "policy file '" + *args.Get("policy") + "'");
    } catch (const Error& e) {
      throw UsageError(e.what());
    }
  }
  job.teacher_options = TeacherOptionsFromFlags(args);

  // a shard: a contiguous block of the protocol's episode list (each episode
  // seeded and started as in the whole run)
  if (args.Has("shard") && !args.Has("out")) {
    throw UsageError("--shard needs --out OUTCOMES.json");
  }
  if (args.Has("shard")) ParseProtocolFlag(job.protocol);
  // before the work: the outcome file can be written
  if (args.Has("out")) CheckOutput(args, "--out", *args.Get("out"), OutputKind::kFile);
  Session session(args);
  nlohmann::json shard_json;
  if (args.Has("shard")) {
    const Shard shard =
        ShardFlag(args, ProtocolEpisodesOnServer(&session.client(), job.env_id, job.protocol));
    job.first_episode = shard.first_episode;
    job.episodes = shard.episodes;
    shard_json = ShardToJson(shard);
  }
  const v1::EvaluateReply r = EvaluateOnServer(&session.client(), job);
  // no episodes: the rate is unknown, its interval the whole [0, 1]
  const Interval wilson = r.episodes() > 0 ? WilsonInterval(static_cast<int>(r.successes()),
                                                            static_cast<int>(r.episodes()))
                                           : Interval{0.0, 1.0};
  nlohmann::json out = EvaluationToJson(job.env_id, job.teacher_id, r, wilson);
  if (!shard_json.is_null()) out["shard"] = shard_json;
  if (args.Has("out")) WriteFileAtomically(*args.Get("out"), out.dump(1) + "\n", "evaluate");
  if (args.Has("json")) {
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
              << 100.0 * r.success_rate() << " %, Wilson 95 % [" << std::fixed
              << std::setprecision(3) << wilson.low << ", " << wilson.high << "])\n";
  }
  return 0;
}

}  // namespace cli
}  // namespace demogym
