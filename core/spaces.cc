#include "core/spaces.h"

#include <cmath>
#include <sstream>

namespace demogym {
namespace {

void AppendNumbers(std::ostringstream& out, const Eigen::VectorXd& v) {
  out << "[";
  for (int i = 0; i < v.size(); ++i) {
    if (i > 0) out << ", ";
    if (std::isinf(v[i])) {
      out << (v[i] > 0 ? "\"inf\"" : "\"-inf\"");
    } else {
      out << v[i];
    }
  }
  out << "]";
}

}  // namespace

bool BoxSpace::Contains(const Eigen::Ref<const Eigen::VectorXd>& x) const {
  if (x.size() != low.size()) return false;
  for (int i = 0; i < x.size(); ++i) {
    if (!(x[i] >= low[i] && x[i] <= high[i])) return false;
  }
  return true;
}

bool BoxSpace::Clip(Eigen::Ref<Eigen::VectorXd> x) const {
  bool clipped = false;
  for (int i = 0; i < x.size(); ++i) {
    if (x[i] < low[i]) {
      x[i] = low[i];
      clipped = true;
    } else if (x[i] > high[i]) {
      x[i] = high[i];
      clipped = true;
    }
  }
  return clipped;
}

std::string BoxSpace::ToMinariJson() const {
  std::ostringstream out;
  out.precision(17);
  out << "{\"type\": \"Box\", \"dtype\": \"float64\", \"shape\": [" << dim() << "], \"low\": ";
  AppendNumbers(out, low);
  out << ", \"high\": ";
  AppendNumbers(out, high);
  out << "}";
  return out.str();
}

}  // namespace demogym
