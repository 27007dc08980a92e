// `demogym merge`: the parts of a job run in shards (Slurm array tasks)
// joined into the result of the whole job (docs/design.md §6.5).
#include <malloc.h>

#include <chrono>
#include <fstream>
#include <iostream>
#include <map>

#include "cli/benchmark_page.h"
#include "cli/cli.h"
#include "core/files.h"
#include "core/statistics.h"
#include "core/status.h"
#include "experiments/benchmark/benchmark.h"
#include "experiments/seed_sweep.h"
#include "learners/dataset_merge.h"
#include "learners/json_file.h"

namespace demogym {
namespace cli {

const char kMergeUsage[] =
    "usage: demogym merge --out DIR [--force] [--json] SHARD_DIR...\n"
    "       demogym merge --evaluations --out FILE.json [--json] PART.json...\n"
    "       demogym merge --experiments --out DIR [--json] SEED_DIR...\n"
    "       demogym merge --benchmark --out DIR [--json] SHARD_DIR...\n"
    "\n"
    "Joins the N datasets of `demogym collect ... --shard I/N` (I = 0..N-1, in\n"
    "any order) into the dataset at DIR that the same collect without --shard\n"
    "writes: the episodes in global order, data/main_data.hdf5 byte for byte\n"
    "the same, metadata.json the same plus \"combined_datasets\" (the shard\n"
    "directories in order). Written atomically, one episode at a time.\n"
    "Refused, naming the field, when the shards disagree on the env, spaces,\n"
    "options, teacher, noise, seed or any other metadata; refused when a\n"
    "shard is missing (naming its index) or two overlap (the same index).\n"
    "--evaluations: the outcome files of `demogym evaluate ... --shard I/N --out\n"
    "PART.json` summed into the whole protocol's result (evaluate --json's object:\n"
    "the episodes in order, successes, rate, Wilson 95 % interval) in FILE.json.\n"
    "--experiments: the seed_<s> directories of `demogym experiment NAME --seeds K\n"
    "--seed-index I` summarised into DIR/summary.json as --seeds K writes it.\n"
    "--benchmark: the N directories of `demogym benchmark run ... --shard I/N --out\n"
    "PART` joined into DIR with the summary.json one unsharded run writes.\n"
    "Runs locally (no server).\n"
    "  --out PATH     the merged dataset folder, FILE.json or the folder of\n"
    "                 summary.json (required); its parent folders are created; a\n"
    "                 non-empty dataset folder is replaced only with --force\n"
    "  --evaluations  merge evaluate parts (default: collect shards)\n"
    "  --experiments  merge the seeds of a sweep (default: collect shards)\n"
    "  --benchmark    merge the shards of a benchmark run (default: collect shards)\n"
    "  --force        replace a non-empty dataset --out (default: refuse)\n"
    "  --json         one JSON object on stdout (default: text)\n";

namespace {

// evaluate --shard parts summed into evaluate --json's object
nlohmann::json MergeEvaluations(const std::vector<std::string>& files) {
  std::map<int, nlohmann::json> parts;
  std::map<int, std::string> names;
  int count = 0;
  nlohmann::json first;
  for (const std::string& file : files) {
    nlohmann::json part = ReadJsonFile(file, "evaluation part",
                                       "write one with `demogym evaluate ... --shard I/N --out`");
    if (!part.contains("shard") || !part.contains("per_episode")) {
      throw InvalidArgument("cannot merge " + file +
                            ": not an evaluate shard (no \"shard\"; evaluate --shard I/N "
                            "--out writes one)");
    }
    const Shard s = ShardFromJson(part["shard"], file);
    if (first.is_null()) {
      first = part;
      count = s.count;
    }
    for (const char* field : {"env_id", "teacher", "protocol"}) {
      if (part[field] != first[field]) {
        throw InvalidArgument("cannot merge: the shards disagree on " + std::string(field) + ": " +
                              files.front() + " has " + first[field].dump() + ", " + file +
                              " has " + part[field].dump());
      }
    }
    if (s.count != count) {
      throw InvalidArgument("cannot merge: the shards disagree on shard.count: " + files.front() +
                            " is one of " + std::to_string(count) + ", " + file + " one of " +
                            std::to_string(s.count));
    }
    if (parts.count(s.index) > 0) {
      throw InvalidArgument("cannot merge overlapping shards: " + names[s.index] + " and " + file +
                            " are both shard " + std::to_string(s.index) + "/" +
                            std::to_string(count));
    }
    names[s.index] = file;
    parts[s.index] = std::move(part);
  }
  nlohmann::json per_episode = nlohmann::json::array();
  int successes = 0;
  for (int i = 0; i < count; ++i) {
    if (parts.count(i) == 0) {
      throw InvalidArgument("cannot merge: shard " + std::to_string(i) + "/" +
                            std::to_string(count) + " is missing (give all " +
                            std::to_string(count) + " shards)");
    }
    for (const nlohmann::json& o : parts[i]["per_episode"]) {
      successes += o["success"].get<bool>();
      per_episode.push_back(o);
    }
  }
  const int episodes = static_cast<int>(per_episode.size());
  const Interval wilson = WilsonInterval(successes, episodes);
  nlohmann::json out = first;
  out.erase("shard");
  out["episodes"] = episodes;
  out["successes"] = successes;
  out["success_rate"] = static_cast<double>(successes) / episodes;
  out["wilson95"] = {wilson.low, wilson.high};
  out["per_episode"] = per_episode;
  return out;
}

}  // namespace

Shard ShardFlag(const Args& args, int total) {
  try {
    return ParseShard(*args.Get("shard"), total);
  } catch (const Error& e) {
    throw UsageError(e.what());
  }
}

int RunMerge(const std::vector<std::string>& argv) {
  std::vector<FlagSpec> flags = CommonFlags();
  flags.push_back({"out", true, false});
  flags.push_back({"evaluations", false, false});
  flags.push_back({"experiments", false, false});
  flags.push_back({"force", false, false});
  flags.push_back({"benchmark", false, false});
  const Args args(argv, flags);
  if (!args.Has("out")) throw UsageError("--out is required");
  if (args.positional().empty()) throw UsageError("merge takes one or more SHARD directories");
  if (args.Has("evaluations") + args.Has("experiments") + args.Has("benchmark") > 1) {
    throw UsageError("give one of --evaluations, --experiments and --benchmark");
  }
  const std::string out_dir = *args.Get("out");
  const std::vector<std::string>& parts = args.positional();
  // before the work: the output can be written (a dataset: replacing none
  // unless --force)
  CheckOutput(args, "--out", out_dir,
              args.Has("evaluations")   ? OutputKind::kFile
              : args.Has("experiments") || args.Has("benchmark") ? OutputKind::kFolder
                                        : OutputKind::kDataset);

  if (args.Has("evaluations")) {
    const nlohmann::json out = MergeEvaluations(parts);
    WriteFileAtomically(out_dir, out.dump(1) + "\n", "merge");
    if (args.Has("json")) {
      std::cout << out.dump() << std::endl;
    } else {
      std::cout << "merged " << parts.size() << " evaluation shards: " << out["successes"] << "/"
                << out["episodes"] << " successes, Wilson 95 % [" << out["wilson95"][0] << ", "
                << out["wilson95"][1] << "] to " << out_dir << "\n";
    }
    return 0;
  }
  if (args.Has("benchmark")) {
    std::string command = "demogym merge";
    for (const std::string& a : argv) command += " " + a;
    const nlohmann::json summary = MergeBenchmarkParts(parts, out_dir, command);
    if (args.Has("json")) {
      std::cout << summary.dump() << std::endl;
    } else {
      std::cout << "merged " << parts.size() << " benchmark shards: summary in " << out_dir
                << "/summary.json and " << out_dir << "/summary.md\n";
    }
    WriteBenchmarkPage(out_dir, args.Has("json") ? std::cerr : std::cout);
    return 0;
  }
  if (args.Has("experiments")) {
    const SeedSweep sweep = SummariseSeedParts(parts, ExperimentRun().protocols, out_dir);
    if (args.Has("json")) {
      std::cout << sweep.document.dump() << std::endl;
    } else {
      std::cout << FormatSeedTable(sweep.runs, sweep.summaries) << "summary in " << out_dir
                << "/summary.json\n";
    }
    return 0;
  }

  // the episode buffers reused from the heap, not mapped and faulted in anew
  // for every episode (glibc would return them to the system each time)
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  const auto start = std::chrono::steady_clock::now();
  const MergeResult r = MergeDatasets(parts, out_dir);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (args.Has("json")) {
    const nlohmann::json out = {{"out", out_dir},         {"shards", parts.size()},
                                {"episodes", r.episodes}, {"total_steps", r.total_steps},
                                {"bytes", r.bytes},       {"seconds", seconds}};
    std::cout << out.dump() << std::endl;
  } else {
    std::cout << "merged " << parts.size() << " shards: " << r.episodes << " episodes ("
              << r.total_steps << " steps) to " << out_dir << "\n";
  }
  return 0;
}

}  // namespace cli
}  // namespace demogym
