// `demogym collect`: teacher demonstrations into a Minari-layout dataset.
#include <algorithm>
#include <cctype>
#include <iostream>

#include "cli/cli.h"
#include "clients/cpp/demonstrations.h"
#include "experiments/results_file.h"
#include "learners/dataset.h"
#include "learners/dataset_merge.h"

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

const char kCollectUsage[] =
    "usage: demogym collect ENV --teacher T --episodes N --out DIR [--seed S]\n"
    "           [--init fixed|random] [--duration S] [--sensor-noise-deg X]\n"
    "           [--actuator-noise-power P] [--actuator-noise-hold S]\n"
    "           [--option name=value ...] [--teacher-option name=value ...]\n"
    "           [--dataset-id NS/NAME-vN] [--shard I/N] [--force] [common flags]\n"
    "\n"
    "Runs the teacher server-side and writes a Minari-layout dataset to DIR\n"
    "(DIR/data/main_data.hdf5 + metadata.json), atomically: a crash leaves the\n"
    "previous dataset or none. Resumable: every episode received goes to the\n"
    "journal DIR.journal/ first (a file each); a job interrupted (the collect or\n"
    "its server killed) and started again with the same arguments resumes after\n"
    "the last complete episode and ends with the same dataset (the journal is\n"
    "removed once the dataset is written).\n"
    "  --teacher T       the teacher (required; demogym envs lists each env's)\n"
    "  --episodes N      number of demonstrations, 1..100000 (required); split into\n"
    "                    requests of at most the server's threads episodes, so\n"
    "                    that a kill loses only the episodes running then\n"
    "  --out DIR         the dataset folder (required); its parent folders are\n"
    "                    created; a non-empty DIR is replaced only with --force\n"
    "  --seed S          episode k is seeded S + k (default 0)\n"
    "  --init MODE       fixed: the task's nominal start (cart-pole [pi,0,0,0]);\n"
    "                    random: the task's start distribution (default fixed)\n"
    "  --duration S      seconds per demonstration (default 50)\n"
    "  --sensor-noise-deg X, --actuator-noise-power P, --actuator-noise-hold S\n"
    "                    the env options sensor_noise_deg, actuator_noise_power,\n"
    "                    actuator_noise_hold_s (default: the env's own, listed\n"
    "                    by demogym envs)\n"
    "  --option name=value\n"
    "                    an env option, repeatable (default: the env's defaults,\n"
    "                    listed by demogym envs)\n"
    "  --teacher-option name=value\n"
    "                    a teacher option, repeatable (default: the teacher's)\n"
    "  --dataset-id ID   the Minari dataset id (default\n"
    "                    demogym/<env>-<teacher>-v0, e.g.\n"
    "                    demogym/cartpoleswingup-bangbang-pd-v0)\n"
    "  --episodes-per-request K\n"
    "                    episodes per Demonstrate request (default 0: chosen\n"
    "                    from the server's limits)\n"
    "  --shard I/N       only shard I (0 <= I < N <= N_episodes) of the job\n"
    "                    (default: the whole job): the contiguous block of\n"
    "                    episodes k = floor(I*N_ep/N) .. floor((I+1)*N_ep/N) - 1,\n"
    "                    each seeded S + k and started as in the whole job, so\n"
    "                    the data do not depend on N; the metadata's\n"
    "                    demogym.shard records I, N and the block.\n"
    "                    `demogym merge --out DIR SHARD...` joins the N shards\n"
    "                    into the dataset the whole job writes, byte for byte.\n"
    "  --force           replace a non-empty --out (default: refuse)\n"
    "Episodes are written to the HDF5 file as they arrive (memory holds one\n"
    "request's episodes, not the dataset).\n"
    "Common flags (--endpoint, --threads, --timeout, --tries, --curve-*, --json):\n"
    "demogym --help.\n";

int RunCollect(const std::vector<std::string>& argv) {
  std::vector<FlagSpec> flags = SessionFlags();
  for (const char* name : {"teacher", "episodes", "out", "seed", "init", "duration",
                           "sensor-noise-deg", "actuator-noise-power", "actuator-noise-hold",
                           "dataset-id", "episodes-per-request", "shard"}) {
    flags.push_back({name, true, false});
  }
  flags.push_back({"force", false, false});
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
  nlohmann::json provenance = {{"env_options", OptionsToJson(job.options)},
                               {"teacher_options", OptionsToJson(job.teacher_options)}};
  if (args.Has("shard")) {
    // shard I of N: a contiguous block of the job's episodes (learners/dataset_merge.h)
    const Shard shard = ShardFlag(args, job.episodes);
    provenance["episodes"] = job.episodes;
    provenance["shard"] = ShardToJson(shard);
    job.first_episode = shard.first_episode;
    job.episodes = shard.episodes;
  }

  // before the work: DIR can be written and holds no dataset (unless --force);
  // an interrupted job's journal beside it still resumes
  CheckOutput(args, "--out", out_dir, OutputKind::kDataset);

  // collect, streaming every episode into the dataset; it replaces DIR at the end
  Session session(args);
  DatasetWriter writer(out_dir);
  int successes = 0;
  Demonstrations demos =
      CollectDemonstrations(&session.client(), job, [&](int, Trajectory&& episode) {
        successes += episode.success;
        writer.Append(episode);
      });
  const Dataset dataset = DatasetOfDemonstrations(
      args.Get("dataset-id").value_or(DefaultDatasetId(job.env_id, job.teacher_id)), job,
      std::move(demos), provenance);
  writer.Finish(dataset);
  RemoveJournal(job.journal_dir);

  if (args.Has("json")) {
    nlohmann::json out = {{"out", out_dir},
                          {"dataset_id", dataset.dataset_id},
                          {"env_id", job.env_id},
                          {"teacher", job.teacher_id},
                          {"episodes", writer.episodes()},
                          {"total_steps", writer.total_steps()},
                          {"successes", successes}};
    std::cout << out.dump() << std::endl;
  } else {
    std::cout << "wrote " << writer.episodes() << " episodes (" << writer.total_steps()
              << " steps, " << successes << " successful) of " << job.teacher_id << " on "
              << job.env_id << " to " << out_dir << " as " << dataset.dataset_id << "\n";
  }
  return 0;
}

}  // namespace cli
}  // namespace demogym
