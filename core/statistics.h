// Small-sample statistics for success rates and scores across seeds.
//
//   WilsonInterval(k, n, z): the Wilson score interval of a binomial
//     proportion p^ = k / n (Wilson 1927),
//       centre    = (p^ + z^2 / 2n) / (1 + z^2 / n),
//       halfwidth = z / (1 + z^2 / n) * sqrt(p^ (1 - p^) / n + z^2 / 4n^2),
//     clamped to [0, 1]; z = 1.959964 gives the 95 % interval. Unlike the
//     normal (Wald) interval it is never empty at k = 0 or k = n: 0/36 gives
//     [0, 0.0964].
//   Median, Min, Max of a sample.
//   InterquartileMean(x): the mean of the middle 50 %, as rliable
//     (Agarwal et al. 2021, metrics.aggregate_iqm) computes it, i.e.
//     scipy.stats.trim_mean(x, 0.25): sort x, drop g = floor(n / 4) values
//     at each end, mean the n - 2g left. For n divisible by 4 that is exactly
//     the middle half; otherwise slightly more than half is kept (n = 5: the
//     middle 3; n < 4: the plain mean).
// Each throws InvalidArgument for an empty sample, and WilsonInterval for
// n < 1 or k outside [0, n].
#ifndef DEMOGYM_CORE_STATISTICS_H_
#define DEMOGYM_CORE_STATISTICS_H_

#include <vector>

namespace demogym {

constexpr double kZ95 = 1.959964;  // two-sided 95 % normal quantile

struct Interval {
  double low = 0;
  double high = 0;
};

Interval WilsonInterval(int successes, int trials, double z = kZ95);

double Median(std::vector<double> x);
double Min(const std::vector<double>& x);
double Max(const std::vector<double>& x);
double InterquartileMean(std::vector<double> x);

}  // namespace demogym

#endif  // DEMOGYM_CORE_STATISTICS_H_
