#include "core/statistics.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include "core/status.h"

namespace demogym {
namespace {

void CheckNotEmpty(const std::vector<double>& x, const char* what) {
  if (x.empty()) throw InvalidArgument(std::string(what) + " of an empty sample is undefined");
}

}  // namespace

Interval WilsonInterval(int successes, int trials, double z) {
  if (trials < 1 || successes < 0 || successes > trials) {
    throw InvalidArgument(
        "the Wilson interval needs trials >= 1 and 0 <= successes <= trials, got " +
        std::to_string(successes) + " of " + std::to_string(trials));
  }
  if (!(z > 0) || !std::isfinite(z)) {
    throw InvalidArgument("the Wilson interval needs a positive finite z, got " +
                          std::to_string(z));
  }
  const double n = trials, p = successes / n, z2 = z * z;
  const double denominator = 1.0 + z2 / n;
  const double centre = (p + z2 / (2.0 * n)) / denominator;
  const double half = z / denominator * std::sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n));
  // k = 0 and k = n touch the bounds exactly (up to rounding)
  return {successes == 0 ? 0.0 : std::max(0.0, centre - half),
          successes == trials ? 1.0 : std::min(1.0, centre + half)};
}

double Median(std::vector<double> x) {
  CheckNotEmpty(x, "the median");
  std::sort(x.begin(), x.end());
  const size_t n = x.size();
  return n % 2 == 1 ? x[n / 2] : 0.5 * (x[n / 2 - 1] + x[n / 2]);
}

double Min(const std::vector<double>& x) {
  CheckNotEmpty(x, "the minimum");
  return *std::min_element(x.begin(), x.end());
}

double Max(const std::vector<double>& x) {
  CheckNotEmpty(x, "the maximum");
  return *std::max_element(x.begin(), x.end());
}

double InterquartileMean(std::vector<double> x) {
  CheckNotEmpty(x, "the interquartile mean");
  // scipy.stats.trim_mean(x, 0.25): drop floor(n / 4) at each end
  std::sort(x.begin(), x.end());
  const size_t cut = x.size() / 4;
  const auto first = x.begin() + cut, last = x.end() - cut;
  return std::accumulate(first, last, 0.0) / static_cast<double>(last - first);
}

}  // namespace demogym
