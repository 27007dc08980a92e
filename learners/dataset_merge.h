// Shards of a collection and their merge (docs/design.md §6.5).
// A job of K episodes split in N shards: shard I (0 <= I < N <= K) holds the
// contiguous block of global episodes
//   k = floor(I K / N), ..., floor((I + 1) K / N) - 1,
// each seeded and started by its global k, so the data do not depend on N.
// A shard's metadata records the job's K (demogym.episodes) and
// demogym.shard = {"index": I, "count": N, "first_episode": b, "episodes": n}
// (its global episodes b .. b + n - 1). MergeDatasets writes the N shards'
// episodes in global order through DatasetWriter, so the merged
// data/main_data.hdf5 equals the unsharded collect's byte for byte and its
// metadata.json equals it but for one added key, "combined_datasets" (the
// shard directories in order, as Minari's combine_datasets records them).
#ifndef DEMOGYM_LEARNERS_DATASET_MERGE_H_
#define DEMOGYM_LEARNERS_DATASET_MERGE_H_

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace demogym {

struct Shard {
  int index = 0;  // I
  int count = 1;  // N
  int first_episode = 0;
  int episodes = 0;  // the block's length n
};

// Shard `index` of `count` over `total` episodes; InvalidArgument unless
// 0 <= index < count <= total.
Shard ShardBlock(int index, int count, int total);

// "I/N" (digits) -> ShardBlock(I, N, total); InvalidArgument naming the text.
Shard ParseShard(const std::string& text, int total);

nlohmann::json ShardToJson(const Shard& shard);
// InvalidArgument naming `where` for a malformed object.
Shard ShardFromJson(const nlohmann::json& j, const std::string& where);

struct MergeResult {
  int episodes = 0;
  int total_steps = 0;
  int64_t bytes = 0;  // of the merged main_data.hdf5
};

// Merges collect shards into one dataset at `out_dir` (atomically, streaming
// one episode at a time). Refused (InvalidArgument) when a directory is not a
// shard, the shards disagree on a metadata field (the message names it, e.g.
// "demogym.seed"), two shards overlap (the same index twice), or a shard is
// missing (the message names its index); NotFound for a missing directory.
MergeResult MergeDatasets(const std::vector<std::string>& shard_dirs, const std::string& out_dir);

}  // namespace demogym

#endif  // DEMOGYM_LEARNERS_DATASET_MERGE_H_
