// Policy input features named after observation components (docs/design.md
// §7.3): a component itself ("theta") or its sine or cosine ("sin(theta)",
// "cos(theta)"), which makes an angle's upright region one connected patch of
// input space; any of them k steps back with the suffix "[-k]"
// ("theta1[-2]", "sin(theta)[-1]"), the measurement history a policy needs to
// imitate a teacher with an observer. Before an episode's first observation
// the first one repeats (the padding rule, docs/design.md §7.4).
#ifndef DEMOGYM_LEARNERS_FEATURES_H_
#define DEMOGYM_LEARNERS_FEATURES_H_

#include <Eigen/Core>
#include <string>
#include <vector>

namespace demogym {

// The most steps back a feature may read ("x[-64]").
constexpr int kMaxFeatureLag = 64;

// 1 + the largest lag "[-k]" among `features` (1: no history), from the
// names alone; throws InvalidArgument for a malformed or too long lag.
int FeatureHistorySteps(const std::vector<std::string>& features);

class ObservationFeatures {
 public:
  // Throws InvalidArgument for a name that is neither a component of
  // `observation_names` nor sin(...)/cos(...) of one, each optionally with
  // a lag [-k], 1 <= k <= kMaxFeatureLag.
  ObservationFeatures(const std::vector<std::string>& features,
                      const std::vector<std::string>& observation_names);
  int size() const { return static_cast<int>(index_.size()); }
  // How many observations the features read: the current one and the
  // history_steps() − 1 before it (1: no history).
  int history_steps() const { return history_steps_; }
  // Features of one observation (length observation_names.size()); throws
  // InvalidArgument when a feature reads the history (use ComputeAt).
  void Compute(const Eigen::Ref<const Eigen::VectorXd>& obs, Eigen::Ref<Eigen::VectorXd> out) const;
  // Features at row `current` of `observations` (one observation per row,
  // an episode in time order from row 0): a feature k steps back reads row
  // max(current − k, 0).
  void ComputeAt(const Eigen::Ref<const Eigen::MatrixXd>& observations, int current,
                 Eigen::Ref<Eigen::VectorXd> out) const;

 private:
  enum class Kind { kValue, kSin, kCos };
  double Apply(size_t i, double v) const;  // feature i of its component's value v
  std::vector<int> index_;
  std::vector<Kind> kind_;
  std::vector<int> lag_;
  int history_steps_ = 1;
};

// The last `steps` observations of one episode, oldest row first, for a
// controller whose features read the history (learners/policy_controller.h).
class ObservationHistory {
 public:
  ObservationHistory(int steps, int obs_dim);
  // Forgets the episode: the next Push fills every row with its observation.
  void Clear() { empty_ = true; }
  void Push(const Eigen::Ref<const Eigen::VectorXd>& obs);
  // steps × obs_dim; the newest observation is row current()
  const Eigen::MatrixXd& rows() const { return rows_; }
  int current() const { return static_cast<int>(rows_.rows()) - 1; }

 private:
  Eigen::MatrixXd rows_;
  bool empty_ = true;
};

}  // namespace demogym

#endif  // DEMOGYM_LEARNERS_FEATURES_H_
