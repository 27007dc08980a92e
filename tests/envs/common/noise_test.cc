#include "envs/common/noise.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/random.h"
#include "core/status.h"

namespace demogym {
namespace {

TEST(RandomTest, StreamsAreReproducibleAndIndependent) {
  Rng a(42, Stream::kSensorNoise), b(42, Stream::kSensorNoise), c(42, Stream::kActuatorNoise);
  for (int i = 0; i < 100; ++i) {
    const double x = a.Normal();
    EXPECT_EQ(x, b.Normal());
    EXPECT_NE(x, c.Normal());
  }
  // moments of the normal deviates
  Rng r(1);
  double sum = 0, sum_sq = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double x = r.Normal();
    sum += x;
    sum_sq += x * x;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sum_sq / n, 1.0, 0.01);
}

TEST(ActuatorDisturbanceTest, HeldForHoldAndOfStdSqrtPowerOverHold) {
  // power 0.1 N^2 s held 1 s at dt 0.01 s: 100 equal values, std sqrt(0.1)
  ActuatorDisturbance d(1, 0.1, 1.0, 0.01);
  EXPECT_EQ(d.hold_steps(), 100);
  EXPECT_DOUBLE_EQ(d.std(), std::sqrt(0.1));
  d.Reset(5);
  double sum_sq = 0;
  const int holds = 4000;
  for (int h = 0; h < holds; ++h) {
    const double first = d.Next()[0];
    for (int i = 1; i < 100; ++i) ASSERT_EQ(d.Next()[0], first) << "hold " << h << " step " << i;
    sum_sq += first * first;
  }
  EXPECT_NEAR(sum_sq / holds, 0.1, 0.01);
  // seeding
  ActuatorDisturbance e(1, 0.1, 1.0, 0.01), f(1, 0.1, 1.0, 0.01);
  e.Reset(9);
  f.Reset(9);
  EXPECT_EQ(e.Next()[0], f.Next()[0]);
  // the hold must be whole control periods, the power non-negative
  EXPECT_THROW(ActuatorDisturbance(1, 0.1, 0.015, 0.01), Error);
  EXPECT_THROW(ActuatorDisturbance(1, -1.0, 1.0, 0.01), Error);
}

TEST(SensorNoiseTest, PerComponentStd) {
  SensorNoise noise(Eigen::Vector2d(0.0, 0.5));
  noise.Reset(3);
  double sum_sq = 0;
  const int n = 50000;
  for (int i = 0; i < n; ++i) {
    Eigen::VectorXd obs = Eigen::Vector2d(1.0, 2.0);
    noise.Apply(obs);
    EXPECT_EQ(obs[0], 1.0);
    sum_sq += (obs[1] - 2.0) * (obs[1] - 2.0);
  }
  EXPECT_NEAR(std::sqrt(sum_sq / n), 0.5, 0.01);
}

}  // namespace
}  // namespace demogym
