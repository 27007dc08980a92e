// Policy input features named after observation components: a component
// itself ("theta") or its sine or cosine ("sin(theta)", "cos(theta)"), which
// makes an angle's upright region one connected patch of input space.
#ifndef DEMOGYM_LEARNERS_FEATURES_H_
#define DEMOGYM_LEARNERS_FEATURES_H_

#include <Eigen/Core>
#include <string>
#include <vector>

namespace demogym {

class ObservationFeatures {
 public:
  // Throws InvalidArgument for a name that is neither a component of
  // `observation_names` nor sin(...)/cos(...) of one.
  ObservationFeatures(const std::vector<std::string>& features,
                      const std::vector<std::string>& observation_names);
  int size() const { return static_cast<int>(index_.size()); }
  // features of one observation (length observation_names.size())
  void Compute(const Eigen::Ref<const Eigen::VectorXd>& obs, Eigen::Ref<Eigen::VectorXd> out) const;

 private:
  enum class Kind { kValue, kSin, kCos };
  std::vector<int> index_;
  std::vector<Kind> kind_;
};

}  // namespace demogym

#endif  // DEMOGYM_LEARNERS_FEATURES_H_
