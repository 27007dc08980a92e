// Identification records from a dataset (docs/design.md §7.5): the input and
// output columns of each episode, and the cut into estimation and validation
// parts. `demogym sysid` and the identification experiments both use them.
#ifndef DEMOGYM_LEARNERS_SYSID_RECORDS_H_
#define DEMOGYM_LEARNERS_SYSID_RECORDS_H_

#include <vector>

#include "learners/dataset.h"
#include "learners/sysid/regressors.h"

namespace demogym {
namespace sysid {

// A column of a dataset's episodes: action component `index` or observation
// component `index`.
struct RecordColumn {
  bool action = false;
  int index = 0;
};

// One record per episode (an episode of T steps gives T samples, an empty one
// an empty record): u(t) = the `inputs` columns at step t (an action is the
// one applied after observation t) and y(t) = the `outputs` columns at step
// t, t = 0..T-1.
std::vector<IoSequence> EpisodeRecords(const Dataset& d, const std::vector<RecordColumn>& inputs,
                                       const std::vector<RecordColumn>& outputs);

// Cuts `records` after `cut` samples counted in record order: the samples
// before the cut are appended to *estimation, the rest to *validation; a
// record across the cut is split in two, and no empty part is kept.
void SplitRecords(const std::vector<IoSequence>& records, long cut,
                  std::vector<IoSequence>* estimation, std::vector<IoSequence>* validation);

}  // namespace sysid
}  // namespace demogym

#endif  // DEMOGYM_LEARNERS_SYSID_RECORDS_H_
