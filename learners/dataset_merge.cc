#include "learners/dataset_merge.h"

#include <filesystem>
#include <map>
#include <memory>
#include <set>

#include "core/status.h"
#include "learners/dataset.h"

namespace demogym {
namespace {

using nlohmann::json;

bool ParseCount(const std::string& text, int* value) {
  if (text.empty() || text.size() > 9) return false;
  for (char c : text) {
    if (c < '0' || c > '9') return false;
  }
  *value = std::stoi(text);
  return true;
}

// The metadata every shard must share: all of metadata.json but the counts
// and the shard itself, flattened to "key" and "demogym.key".
std::map<std::string, json> SharedFields(const json& metadata) {
  std::map<std::string, json> fields;
  for (const auto& [key, value] : metadata.items()) {
    if (key == "total_episodes" || key == "total_steps") continue;
    if (key == "demogym" && value.is_object()) {
      for (const auto& [name, field] : value.items()) {
        if (name != "shard") fields["demogym." + name] = field;
      }
    } else {
      fields[key] = value;
    }
  }
  return fields;
}

// InvalidArgument naming the first field where `b` (of dir_b) differs from `a`.
void CheckSameFields(const std::map<std::string, json>& a, const std::string& dir_a,
                     const std::map<std::string, json>& b, const std::string& dir_b) {
  std::set<std::string> keys;
  for (const auto& [key, value] : a) keys.insert(key);
  for (const auto& [key, value] : b) keys.insert(key);
  for (const std::string& key : keys) {
    const auto ia = a.find(key), ib = b.find(key);
    const std::string va = ia == a.end() ? "nothing" : ia->second.dump();
    const std::string vb = ib == b.end() ? "nothing" : ib->second.dump();
    if (va != vb) {
      throw InvalidArgument("cannot merge: the shards disagree on " + key + ": " + dir_a + " has " +
                            va + ", " + dir_b + " has " + vb);
    }
  }
}

}  // namespace

Shard ShardBlock(int index, int count, int total) {
  if (count < 1 || index < 0 || index >= count) {
    throw InvalidArgument("shard " + std::to_string(index) + "/" + std::to_string(count) +
                          " is not one of N shards 0..N-1 (N >= 1)");
  }
  if (count > total) {
    throw InvalidArgument("cannot split " + std::to_string(total) + " episodes into " +
                          std::to_string(count) + " shards: N must be at most the episodes");
  }
  Shard s;
  s.index = index;
  s.count = count;
  s.first_episode = static_cast<int>(static_cast<int64_t>(index) * total / count);
  s.episodes = static_cast<int>(static_cast<int64_t>(index + 1) * total / count) - s.first_episode;
  return s;
}

Shard ParseShard(const std::string& text, int total) {
  const size_t slash = text.find('/');
  int index = 0, count = 0;
  if (slash == std::string::npos || !ParseCount(text.substr(0, slash), &index) ||
      !ParseCount(text.substr(slash + 1), &count)) {
    throw InvalidArgument("--shard must be I/N with 0 <= I < N, got '" + text + "'");
  }
  return ShardBlock(index, count, total);
}

json ShardToJson(const Shard& s) {
  return {{"index", s.index},
          {"count", s.count},
          {"first_episode", s.first_episode},
          {"episodes", s.episodes}};
}

Shard ShardFromJson(const json& j, const std::string& where) {
  try {
    Shard s;
    s.index = j.at("index").get<int>();
    s.count = j.at("count").get<int>();
    s.first_episode = j.at("first_episode").get<int>();
    s.episodes = j.at("episodes").get<int>();
    return s;
  } catch (const json::exception& e) {
    throw InvalidArgument(where + ": malformed demogym.shard (" + e.what() + ")");
  }
}

MergeResult MergeDatasets(const std::vector<std::string>& shard_dirs, const std::string& out_dir) {
  if (shard_dirs.empty()) throw InvalidArgument("merge needs at least one shard");
  // open every shard and place it by its index
  std::vector<std::unique_ptr<DatasetReader>> readers;
  std::map<int, size_t> by_index;  // shard index -> position in shard_dirs
  int count = 0;
  for (size_t i = 0; i < shard_dirs.size(); ++i) {
    readers.push_back(std::make_unique<DatasetReader>(shard_dirs[i]));
    const json& meta = readers.back()->metadata();
    if (!meta.contains("demogym") || !meta["demogym"].contains("shard")) {
      throw InvalidArgument("cannot merge " + shard_dirs[i] +
                            ": not a collect shard (no demogym.shard in its metadata; "
                            "collect --shard I/N writes one)");
    }
    const Shard s = ShardFromJson(meta["demogym"]["shard"], shard_dirs[i]);
    if (i == 0) count = s.count;
    if (s.count != count) {
      throw InvalidArgument("cannot merge: the shards disagree on demogym.shard.count: " +
                            shard_dirs[0] + " is one of " + std::to_string(count) + ", " +
                            shard_dirs[i] + " one of " + std::to_string(s.count));
    }
    const auto [it, fresh] = by_index.emplace(s.index, i);
    if (!fresh) {
      throw InvalidArgument("cannot merge overlapping shards: " + shard_dirs[it->second] + " and " +
                            shard_dirs[i] + " are both shard " + std::to_string(s.index) + "/" +
                            std::to_string(count));
    }
    const int total = meta["demogym"].value("episodes", 0);
    const Shard expected = ShardBlock(s.index, s.count, std::max(total, s.count));
    if (s.first_episode != expected.first_episode || s.episodes != expected.episodes ||
        readers.back()->episodes() != s.episodes) {
      throw InvalidArgument(
          "cannot merge " + shard_dirs[i] + ": shard " + std::to_string(s.index) + "/" +
          std::to_string(count) + " of " + std::to_string(total) +
          " episodes should hold episodes " + std::to_string(expected.first_episode) + ".." +
          std::to_string(expected.first_episode + expected.episodes - 1) + " but holds " +
          std::to_string(readers.back()->episodes()) + " from " + std::to_string(s.first_episode));
    }
  }
  for (int index = 0; index < count; ++index) {
    if (by_index.count(index) == 0) {
      throw InvalidArgument("cannot merge: shard " + std::to_string(index) + "/" +
                            std::to_string(count) + " is missing (give all " +
                            std::to_string(count) + " shards)");
    }
  }
  // the same job: every field but the counts and the shard agrees
  const size_t first = by_index.at(0);
  const std::map<std::string, json> reference = SharedFields(readers[first]->metadata());
  for (size_t i = 0; i < readers.size(); ++i) {
    if (i != first) {
      CheckSameFields(reference, shard_dirs[first], SharedFields(readers[i]->metadata()),
                      shard_dirs[i]);
    }
  }

  // the episodes in global order, one at a time
  DatasetWriter writer(out_dir);
  json combined = json::array();
  EpisodeArrays episode;  // as the files hold it, buffers reused
  for (const auto& [index, i] : by_index) {
    const DatasetReader& reader = *readers[i];
    for (int e = 0; e < reader.episodes(); ++e) {
      reader.Read(e, &episode);
      writer.Append(episode);
    }
    combined.push_back(shard_dirs[i]);
  }
  Dataset header = readers[first]->header();
  header.provenance.erase("shard");
  writer.Finish(header, {{"combined_datasets", combined}});
  MergeResult result;
  result.episodes = writer.episodes();
  result.total_steps = writer.total_steps();
  std::error_code ec;
  const auto size =
      std::filesystem::file_size(std::filesystem::path(out_dir) / "data" / "main_data.hdf5", ec);
  result.bytes = ec ? 0 : static_cast<int64_t>(size);
  return result;
}

}  // namespace demogym
