// `demogym merge`: the parts of a job run in shards (Slurm array tasks)
// joined into the result of the whole job (docs/design.md §6.5).
#include <chrono>
#include <iostream>

#include "cli/cli.h"
#include "core/status.h"
#include "learners/dataset_merge.h"

namespace demogym {
namespace cli {

const char kMergeUsage[] =
    "usage: demogym merge --out DIR SHARD_DIR...\n"
    "\n"
    "Joins the N datasets of `demogym collect ... --shard I/N` (I = 0..N-1, in\n"
    "any order) into the dataset at DIR that the same collect without --shard\n"
    "writes: the episodes in global order, data/main_data.hdf5 byte for byte\n"
    "the same, metadata.json the same plus \"combined_datasets\" (the shard\n"
    "directories in order). Written atomically, one episode at a time.\n"
    "Refused, naming the field, when the shards disagree on the env, spaces,\n"
    "options, teacher, noise, seed or any other metadata; refused when a\n"
    "shard is missing (naming its index) or two overlap (the same index).\n";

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
  const Args args(argv, flags);
  if (!args.Has("out")) throw UsageError("--out is required");
  if (args.positional().empty()) throw UsageError("merge takes one or more SHARD directories");
  const std::string out_dir = *args.Get("out");

  const auto start = std::chrono::steady_clock::now();
  const MergeResult r = MergeDatasets(args.positional(), out_dir);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (args.Has("json")) {
    const nlohmann::json out = {{"out", out_dir},         {"shards", args.positional().size()},
                                {"episodes", r.episodes}, {"total_steps", r.total_steps},
                                {"bytes", r.bytes},       {"seconds", seconds}};
    std::cout << out.dump() << std::endl;
  } else {
    std::cout << "merged " << args.positional().size() << " shards: " << r.episodes << " episodes ("
              << r.total_steps << " steps) to " << out_dir << "\n";
  }
  return 0;
}

}  // namespace cli
}  // namespace demogym
