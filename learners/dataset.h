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
//                            minari_version, and `demogym` provenance.
// Written atomically: everything goes to a sibling temp directory which then
// replaces DIR in one renameat2(RENAME_EXCHANGE) (or rename when DIR is new),
// so a crash leaves the previous complete dataset or none.
#ifndef DEMOGYM_LEARNERS_DATASET_H_
#define DEMOGYM_LEARNERS_DATASET_H_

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

// Writes `dataset` to `dir` atomically. Throws InvalidArgument when dir's
// parent does not exist or is not writable (the message names the path).
void WriteDataset(const std::string& dir, const Dataset& dataset);

// Reads a dataset written by WriteDataset (or any Minari dataset with the same
// fields). Throws NotFound for a missing directory, InvalidArgument for one
// that is not a Minari-layout dataset.
Dataset ReadDataset(const std::string& dir);

}  // namespace demogym

#endif  // DEMOGYM_LEARNERS_DATASET_H_
