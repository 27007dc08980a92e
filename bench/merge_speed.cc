// Merge speed (docs/design.md §6.5, group "scale"): K episodes of the
// cart-pole's shape (4 observations, 1 action, 5,000 steps: 50 s at 100 Hz)
// are written with DatasetWriter as N shards and unsharded in a temp
// directory; MergeDatasets of the shards is timed, fsync included. Reported:
// the merged main_data.hdf5 bytes over the merge's wall seconds (target
// >= 200 MB/s), the same over its CPU seconds, and the baseline of the same
// bytes written and fsynced plainly in 1 MiB blocks (the disk's ceiling, as
// `dd conv=fsync`); the merge must equal the unsharded file byte for byte.
// The shards are read from the page cache (just written).
#include <stdlib.h>
#include <time.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>

#include "bench/bench.h"
#include "core/status.h"
#include "learners/dataset.h"
#include "learners/dataset_merge.h"

namespace demogym {
namespace bench {
namespace {

namespace fs = std::filesystem;

constexpr int kObservations = 4, kActions = 1, kSteps = 5000;

// Episode k: seeded pseudo-random values (no compression, so only sizes matter).
Trajectory MakeEpisode(int k) {
  std::mt19937_64 rng(static_cast<uint64_t>(k));
  std::normal_distribution<double> normal;
  const auto draw = [&](double) { return normal(rng); };
  Trajectory t;
  t.seed = static_cast<uint64_t>(k);
  t.initial_state = Eigen::VectorXd::Zero(kObservations).unaryExpr(draw);
  t.observations = Eigen::MatrixXd::Zero(kSteps + 1, kObservations).unaryExpr(draw);
  t.actions = Eigen::MatrixXd::Zero(kSteps, kActions).unaryExpr(draw);
  t.controller_actions = Eigen::MatrixXd::Zero(kSteps + 1, kActions).unaryExpr(draw);
  t.rewards = Eigen::VectorXd::Zero(kSteps).unaryExpr(draw);
  t.terminations.assign(kSteps, 0);
  t.truncations.assign(kSteps, 0);
  t.truncations.back() = 1;
  t.success = k % 2 == 0;
  return t;
}

// A temp directory removed on every way out.
struct TempDir {
  TempDir() {
    std::string pattern = (fs::temp_directory_path() / "demogym_merge_speed_XXXXXX").string();
    if (mkdtemp(pattern.data()) == nullptr) throw Internal("could not create a temp directory");
    path = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  fs::path path;
};

double CpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Wall seconds of writing `bytes` zeros to `path` in 1 MiB blocks, then fsync.
double PlainWriteSeconds(const fs::path& path, int64_t bytes) {
  const std::string block(1 << 20, '\0');
  const auto t0 = std::chrono::steady_clock::now();
  FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) throw Internal("could not write " + path.string());
  for (int64_t left = bytes; left > 0; left -= static_cast<int64_t>(block.size())) {
    std::fwrite(block.data(), 1, std::min<int64_t>(left, block.size()), f);
  }
  std::fflush(f);
  fsync(fileno(f));
  std::fclose(f);
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

BenchResult RunMergeSpeed(const BenchContext& context) {
  const int episodes = context.quick ? 80 : 200, shards = 4;
  Progress(context, "merge_speed: " + std::to_string(episodes) + " episodes of " +
                        std::to_string(kSteps) + " steps as " + std::to_string(shards) +
                        " shards, merged");
  const TempDir temp;
  Dataset header;
  header.dataset_id = "demogym/merge-speed-v0";
  header.env_id = "MergeSpeed-v0";
  header.observation_space.low = Eigen::VectorXd::Constant(kObservations, -10.0);
  header.observation_space.high = Eigen::VectorXd::Constant(kObservations, 10.0);
  header.action_space.low = Eigen::VectorXd::Constant(kActions, -1.0);
  header.action_space.high = Eigen::VectorXd::Constant(kActions, 1.0);
  header.provenance = {{"teacher", "merge-speed"}, {"episodes", episodes}};

  // the shards and the unsharded file, from the same episodes
  std::vector<std::string> parts;
  DatasetWriter whole((temp.path / "whole").string());
  for (int s = 0; s < shards; ++s) {
    const Shard shard = ShardBlock(s, shards, episodes);
    parts.push_back((temp.path / ("shard-" + std::to_string(s))).string());
    DatasetWriter writer(parts.back());
    for (int k = shard.first_episode; k < shard.first_episode + shard.episodes; ++k) {
      const Trajectory t = MakeEpisode(k);
      writer.Append(t);
      whole.Append(t);
    }
    Dataset part = header;
    part.provenance["shard"] = ShardToJson(shard);
    writer.Finish(part);
  }
  whole.Finish(header);

  // the merge, fsync included
  const double cpu0 = CpuSeconds();
  const auto t0 = std::chrono::steady_clock::now();
  const MergeResult merged = MergeDatasets(parts, (temp.path / "merged").string());
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double cpu = CpuSeconds() - cpu0;
  const double plain = PlainWriteSeconds(temp.path / "plain", merged.bytes);
  const bool identical = ReadBytes(temp.path / "merged/data/main_data.hdf5") ==
                         ReadBytes(temp.path / "whole/data/main_data.hdf5");

  const double mb = merged.bytes / 1e6;
  BenchResult result;
  result.json = {{"mb", mb},
                 {"seconds", wall},
                 {"cpu_seconds", cpu},
                 {"mb_per_s", mb / wall},
                 {"cpu_mb_per_s", mb / cpu},
                 {"plain_write_mb_per_s", mb / plain},
                 {"ratio_to_plain_write", plain / wall},
                 {"identical_to_unsharded", identical},
                 {"episodes", episodes},
                 {"shards", shards},
                 {"target", ">=200 MB/s"}};
  result.summary.push_back(
      "merge: " + FormatFixed(mb / wall, 0) + " MB/s with fsync (target >= 200; " +
      FormatFixed(mb / cpu, 0) + " MB/s of CPU time; the disk's plain write + fsync " +
      FormatFixed(mb / plain, 0) + " MB/s), " + FormatFixed(mb, 1) + " MB of " +
      std::to_string(shards) + " shards, " + std::to_string(episodes) + " episodes; " +
      (identical ? "equal to" : "DIFFERS from") + " the unsharded file");
  return result;
}

}  // namespace bench
}  // namespace demogym
