// Box spaces with per-component names and units (Gymnasium's Box, float64).
#ifndef DEMOGYM_CORE_SPACES_H_
#define DEMOGYM_CORE_SPACES_H_

#include <Eigen/Core>
#include <string>
#include <vector>

namespace demogym {

struct BoxSpace {
  Eigen::VectorXd low;
  Eigen::VectorXd high;
  std::vector<std::string> names;
  std::vector<std::string> units;

  int dim() const { return static_cast<int>(low.size()); }
  bool Contains(const Eigen::Ref<const Eigen::VectorXd>& x) const;
  // Clips x into [low, high] in place; returns true if anything changed.
  bool Clip(Eigen::Ref<Eigen::VectorXd> x) const;
  // Minari's space serialization: {"type": "Box", "dtype": "float64",
  // "shape": [n], "low": [...], "high": [...]} (infinities as "-inf"/"inf").
  std::string ToMinariJson() const;
};

}  // namespace demogym

#endif  // DEMOGYM_CORE_SPACES_H_
