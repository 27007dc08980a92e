#include "learners/features.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "core/status.h"

namespace demogym {
namespace {

// "name[-k]" -> ("name", k); a name without the suffix -> (name, 0)
std::pair<std::string, int> SplitLag(const std::string& feature) {
  const size_t open = feature.rfind("[-");
  if (open == std::string::npos || feature.back() != ']') return {feature, 0};
  const std::string digits = feature.substr(open + 2, feature.size() - open - 3);
  const bool numeric =
      !digits.empty() && digits.size() <= 3 &&
      std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; });
  const int lag = numeric ? std::stoi(digits) : 0;
  if (!numeric || lag < 1 || lag > kMaxFeatureLag || open == 0) {
    throw InvalidArgument("input '" + feature + "': a lag is written NAME[-k] with 1 <= k <= " +
                          std::to_string(kMaxFeatureLag) + " (e.g. theta[-2])");
  }
  return {feature.substr(0, open), lag};
}

}  // namespace

int FeatureHistorySteps(const std::vector<std::string>& features) {
  int steps = 1;
  for (const std::string& f : features) steps = std::max(steps, SplitLag(f).second + 1);
  return steps;
}

ObservationFeatures::ObservationFeatures(const std::vector<std::string>& features,
                                         const std::vector<std::string>& observation_names) {
  for (const std::string& feature : features) {
    const auto [base, lag] = SplitLag(feature);
    Kind kind = Kind::kValue;
    std::string name = base;
    for (const auto& [prefix, k] : {std::pair<const char*, Kind>{"sin(", Kind::kSin},
                                    std::pair<const char*, Kind>{"cos(", Kind::kCos}}) {
      const std::string p = prefix;
      if (base.size() > p.size() + 1 && base.compare(0, p.size(), p) == 0 && base.back() == ')') {
        kind = k;
        name = base.substr(p.size(), base.size() - p.size() - 1);
      }
    }
    const auto it = std::find(observation_names.begin(), observation_names.end(), name);
    if (it == observation_names.end()) {
      std::string known;
      for (const std::string& n : observation_names) known += (known.empty() ? "" : ", ") + n;
      throw InvalidArgument("input '" + feature + "' is not an observation component (" + known +
                            ") nor sin(...)/cos(...) of one, optionally with a lag [-k]");
    }
    index_.push_back(static_cast<int>(it - observation_names.begin()));
    kind_.push_back(kind);
    lag_.push_back(lag);
    history_steps_ = std::max(history_steps_, lag + 1);
  }
}

void ObservationFeatures::Compute(const Eigen::Ref<const Eigen::VectorXd>& obs,
                                  Eigen::Ref<Eigen::VectorXd> out) const {
  if (history_steps_ > 1) {
    throw InvalidArgument("these inputs read " + std::to_string(history_steps_ - 1) +
                          " past observations; compute them from the episode (ComputeAt)");
  }
  for (size_t i = 0; i < index_.size(); ++i) out[i] = Apply(i, obs[index_[i]]);
}

void ObservationFeatures::ComputeAt(const Eigen::Ref<const Eigen::MatrixXd>& observations,
                                    int current, Eigen::Ref<Eigen::VectorXd> out) const {
  for (size_t i = 0; i < index_.size(); ++i) {
    out[i] = Apply(i, observations(std::max(current - lag_[i], 0), index_[i]));
  }
}

double ObservationFeatures::Apply(size_t i, double v) const {
  return kind_[i] == Kind::kValue ? v : kind_[i] == Kind::kSin ? std::sin(v) : std::cos(v);
}

ObservationHistory::ObservationHistory(int steps, int obs_dim) : rows_(steps, obs_dim) {
  if (steps < 1) throw InvalidArgument("an observation history holds at least one step");
}

void ObservationHistory::Push(const Eigen::Ref<const Eigen::VectorXd>& obs) {
  const int n = static_cast<int>(rows_.rows());
  if (empty_) {
    rows_.rowwise() = obs.transpose();
    empty_ = false;
    return;
  }
  if (n > 1) rows_.topRows(n - 1) = rows_.bottomRows(n - 1).eval();
  rows_.row(n - 1) = obs.transpose();
}

}  // namespace demogym
