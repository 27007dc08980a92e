#include "learners/features.h"

#include <algorithm>
#include <cmath>

#include "core/status.h"

namespace demogym {

ObservationFeatures::ObservationFeatures(const std::vector<std::string>& features,
                                         const std::vector<std::string>& observation_names) {
  for (const std::string& feature : features) {
    Kind kind = Kind::kValue;
    std::string name = feature;
    for (const auto& [prefix, k] : {std::pair<const char*, Kind>{"sin(", Kind::kSin},
                                    std::pair<const char*, Kind>{"cos(", Kind::kCos}}) {
      const std::string p = prefix;
      if (feature.size() > p.size() + 1 && feature.compare(0, p.size(), p) == 0 &&
          feature.back() == ')') {
        kind = k;
        name = feature.substr(p.size(), feature.size() - p.size() - 1);
      }
    }
    const auto it = std::find(observation_names.begin(), observation_names.end(), name);
    if (it == observation_names.end()) {
      std::string known;
      for (const std::string& n : observation_names) known += (known.empty() ? "" : ", ") + n;
      throw InvalidArgument("input '" + feature + "' is not an observation component (" + known +
                            ") nor sin(...)/cos(...) of one");
    }
    index_.push_back(static_cast<int>(it - observation_names.begin()));
    kind_.push_back(kind);
  }
}

void ObservationFeatures::Compute(const Eigen::Ref<const Eigen::VectorXd>& obs,
                                  Eigen::Ref<Eigen::VectorXd> out) const {
  for (size_t i = 0; i < index_.size(); ++i) {
    const double v = obs[index_[i]];
    out[i] = kind_[i] == Kind::kValue ? v : kind_[i] == Kind::kSin ? std::sin(v) : std::cos(v);
  }
}

}  // namespace demogym
