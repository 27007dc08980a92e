// Demonstration datasets in Minari's on-disk layout (docs/design.md §6):
//   DIR/data/main_data.hdf5  groups episode_{i} with observations (T+1 x n),
//                            actions (T x m), rewards, terminations,
//                            truncations (T), infos/teacher_action (T+1 x m),
//                            with a pupil in the loop (DAgger) also
//                            infos/acted_by (T, uint8: 1 = teacher acted,
//                            0 = pupil), absent otherwise;
//                            attributes id, total_steps, seed (+ ours:
//                            initial_state, success)
//   DIR/data/metadata.json   dataset_id, total_episodes, total_steps,
//                            data_format "hdf5", observation_space and
//                            action_space as Minari's JSON strings,
//                            minari_version, env_spec and eval_env_spec
//                            (Gymnasium's EnvSpec JSON, gymnasium_spec.h)
//                            and `demogym` provenance.
// Written atomically: everything goes to a sibling temp directory which then
// replaces DIR in one renameat2(RENAME_EXCHANGE) (or rename when DIR is new),
// so a crash leaves the previous complete dataset or none.
#ifndef DEMOGYM_LEARNERS_DATASET_H_
#define DEMOGYM_LEARNERS_DATASET_H_

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/spaces.h"
#include "core/trajectory.h"

namespace demogym {

struct Dataset {
  std::string dataset_id;  // Minari form "namespace/name-vN"
  std::string env_id;
  BoxSpace observation_space;
  BoxSpace action_space;
  nlohmann::json provenance;         // env options, teacher, noise, seeds
  std::vector<Trajectory> episodes;  // controller_actions = the teacher's actions

  int total_steps() const;
};

// One episode as the HDF5 file holds it (the layout above): row-major arrays
// with their shapes, so that a merge copies episodes without converting them
// (docs/design.md §6.5). The vectors keep their capacity when reused.
struct EpisodeArrays {
  struct Array {
    std::vector<double> values;  // rows x cols, row-major
    int64_t rows = 0, cols = 0;
    bool as_vector = false;  // written 1-D (rewards)
  };
  Array observations, actions, rewards, teacher_action;  // teacher_action 0 x 0 when absent
  std::vector<uint8_t> terminations, truncations;
  std::vector<uint8_t> acted_by;  // empty: no infos/acted_by
  uint64_t seed = 0;
  std::vector<double> initial_state;
  bool success = false;
};

// Streams a dataset to `dir` (docs/design.md §6.5): each Append goes
// straight to the HDF5 file in the sibling temp directory DIR.partial-<pid>,
// so memory holds one episode, not the dataset; Finish writes metadata.json,
// fsyncs and swaps the directory in (as WriteDataset). A writer destroyed
// unfinished removes its temp directory. The same episodes appended give the
// same file bytes as WriteDataset (one sequence of HDF5 calls).
class DatasetWriter {
 public:
  // Throws InvalidArgument when dir's parent does not exist or is not
  // writable (the message names the path).
  explicit DatasetWriter(const std::string& dir);
  ~DatasetWriter();
  DatasetWriter(const DatasetWriter&) = delete;
  DatasetWriter& operator=(const DatasetWriter&) = delete;

  // Writes `episode` as episode_{episodes()}.
  void Append(const Trajectory& episode);
  void Append(const EpisodeArrays& episode);
  int episodes() const { return episodes_; }
  int total_steps() const { return total_steps_; }
  // Writes the metadata of `header` (id, env, spaces, provenance; its
  // episodes are ignored: the counts are the appended ones), with `extra`'s
  // keys added at the top level, and swaps the dataset into place.
  void Finish(const Dataset& header, const nlohmann::json& extra = nlohmann::json::object());

 private:
  std::string target_, temp_;
  int64_t file_ = -1;  // hid_t of the open HDF5 file
  int episodes_ = 0;
  int total_steps_ = 0;
  int64_t unsynced_bytes_ = 0;  // written since the last writeback was started
  EpisodeArrays scratch_;       // Append(Trajectory)'s row-major copy
};

// Reads a dataset one episode at a time (merge, streaming readers).
// Throws as ReadDataset. HDF5's own printing of its error stack is off in
// every thread that opens or reads a file (the errors say what failed).
class DatasetReader {
 public:
  explicit DatasetReader(const std::string& dir);
  ~DatasetReader();
  DatasetReader(const DatasetReader&) = delete;
  DatasetReader& operator=(const DatasetReader&) = delete;

  // id, env, spaces and provenance; no episodes
  const Dataset& header() const { return header_; }
  // the whole metadata.json
  const nlohmann::json& metadata() const { return metadata_; }
  int episodes() const { return episodes_; }
  // Episode i (0 <= i < episodes()); InvalidArgument for a damaged one,
  // naming the file, the episode and the missing or bad dataset.
  Trajectory Read(int i) const;
  // The same into `out`'s arrays as they lie in the file (no states).
  void Read(int i, EpisodeArrays* out) const;

 private:
  std::string dir_;
  std::string file_path_;  // DIR/data/main_data.hdf5, named by every error
  Dataset header_;
  nlohmann::json metadata_;
  int64_t file_ = -1;  // hid_t
  int episodes_ = 0;
};

// Writes `dataset` to `dir` atomically. Throws InvalidArgument when dir's
// parent does not exist or is not writable (the message names the path).
void WriteDataset(const std::string& dir, const Dataset& dataset);

// Reads a dataset written by WriteDataset (or any Minari dataset with the same
// fields). Throws NotFound for a missing directory, InvalidArgument for one
// that is not a Minari-layout dataset or whose HDF5 file is truncated,
// garbage or incomplete (an episode without a dataset, a wrong shape).
Dataset ReadDataset(const std::string& dir);

}  // namespace demogym

#endif  // DEMOGYM_LEARNERS_DATASET_H_
