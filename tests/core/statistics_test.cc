#include "core/statistics.h"

#include <gtest/gtest.h>

#include "core/status.h"

namespace demogym {
namespace {

// By hand, n = 36, z = 1.959964: z^2 = 3.841459, 1 + z^2/n = 1.106707,
// z / (1 + z^2/n) = 1.770990, z^2/2n = 0.053354, z^2/4n^2 = 0.000741.
//   0/36:  centre = 0.053354 / 1.106707 = 0.048209,
//          half = 1.770990 * sqrt(0.000741) = 0.048209    -> [0, 0.096419]
//   35/36: p = 0.972222, centre = 1.025576 / 1.106707 = 0.926691,
//          half = 1.770990 * sqrt(0.972222 * 0.027778 / 36 + 0.000741)
//               = 1.770990 * 0.038616 = 0.068388          -> [0.858303, 0.995080]
//   36/36: centre = 1.053354 / 1.106707 = 0.951791, half = 0.048209
//                                                          -> [0.903581, 1]
TEST(StatisticsTest, WilsonIntervalMatchesHandValues) {
  const Interval none = WilsonInterval(0, 36);
  EXPECT_EQ(none.low, 0.0);
  EXPECT_NEAR(none.high, 0.096419, 5e-6);
  const Interval most = WilsonInterval(35, 36);
  EXPECT_NEAR(most.low, 0.858303, 5e-6);
  EXPECT_NEAR(most.high, 0.995080, 5e-6);
  const Interval all = WilsonInterval(36, 36);
  EXPECT_NEAR(all.low, 0.903581, 5e-6);
  EXPECT_EQ(all.high, 1.0);
  // symmetric: k of n mirrors n - k of n
  EXPECT_NEAR(WilsonInterval(1, 36).low, 1.0 - WilsonInterval(35, 36).high, 1e-12);
  // a wider z widens the interval
  EXPECT_GT(WilsonInterval(18, 36, 2.575829).high, WilsonInterval(18, 36).high);
}

TEST(StatisticsTest, WilsonIntervalRejectsBadCounts) {
  EXPECT_THROW(WilsonInterval(0, 0), Error);
  EXPECT_THROW(WilsonInterval(-1, 36), Error);
  EXPECT_THROW(WilsonInterval(37, 36), Error);
  EXPECT_THROW(WilsonInterval(1, 36, 0.0), Error);
}

// sorted: 1 2 3 4 | 5 7 8 9; median (4 + 5) / 2 = 4.5; IQM drops 2 at each
// end: (3 + 4 + 5 + 7) / 4 = 4.75
TEST(StatisticsTest, MedianMinMaxAndInterquartileMean) {
  const std::vector<double> x = {7, 1, 3, 9, 5, 2, 8, 4};
  EXPECT_EQ(Median(x), 4.5);
  EXPECT_EQ(Min(x), 1.0);
  EXPECT_EQ(Max(x), 9.0);
  EXPECT_EQ(InterquartileMean(x), 4.75);
  // n = 5 (not divisible by 4), as scipy.stats.trim_mean(x, 0.25): drop
  // floor(5/4) = 1 at each end, 0 4 [6 10] 100 -> (4 + 6 + 10) / 3
  const std::vector<double> y = {10, 0, 4, 6, 100};
  EXPECT_EQ(Median(y), 6.0);
  EXPECT_DOUBLE_EQ(InterquartileMean(y), 20.0 / 3.0);
  // n < 4 drops nothing: the plain mean
  EXPECT_EQ(InterquartileMean({1, 2, 6}), 3.0);
  EXPECT_EQ(Median({2.5}), 2.5);
  // the outlier does not move the IQM of 36 successes flags
  std::vector<double> flags(36, 1.0);
  flags[0] = -1000;
  EXPECT_EQ(InterquartileMean(flags), 1.0);
}

TEST(StatisticsTest, EmptySamplesAreErrors) {
  EXPECT_THROW(Median({}), Error);
  EXPECT_THROW(Min({}), Error);
  EXPECT_THROW(Max({}), Error);
  EXPECT_THROW(InterquartileMean({}), Error);
}

}  // namespace
}  // namespace demogym
