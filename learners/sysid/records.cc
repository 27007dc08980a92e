#include "learners/sysid/records.h"

#include <algorithm>
#include <utility>

namespace demogym {
namespace sysid {

std::vector<IoSequence> EpisodeRecords(const Dataset& d, const std::vector<RecordColumn>& inputs,
                                       const std::vector<RecordColumn>& outputs) {
  std::vector<IoSequence> out;
  for (const Trajectory& e : d.episodes) {
    const int n = e.steps();
    IoSequence s;
    s.u.resize(static_cast<Eigen::Index>(inputs.size()), n);
    s.y.resize(static_cast<Eigen::Index>(outputs.size()), n);
    for (size_t j = 0; j < inputs.size(); ++j) {
      const RecordColumn& c = inputs[j];
      s.u.row(j) = (c.action ? e.actions : e.observations).col(c.index).head(n).transpose();
    }
    for (size_t i = 0; i < outputs.size(); ++i) {
      const RecordColumn& c = outputs[i];
      s.y.row(i) = (c.action ? e.actions : e.observations).col(c.index).head(n).transpose();
    }
    out.push_back(std::move(s));
  }
  return out;
}

void SplitRecords(const std::vector<IoSequence>& records, long cut,
                  std::vector<IoSequence>* estimation, std::vector<IoSequence>* validation) {
  long seen = 0;
  for (const IoSequence& s : records) {
    const long here = std::clamp<long>(cut - seen, 0, s.size());
    if (here > 0) estimation->push_back({s.u.leftCols(here), s.y.leftCols(here)});
    if (here < s.size()) {
      validation->push_back({s.u.rightCols(s.size() - here), s.y.rightCols(s.size() - here)});
    }
    seen += s.size();
  }
}

}  // namespace sysid
}  // namespace demogym
