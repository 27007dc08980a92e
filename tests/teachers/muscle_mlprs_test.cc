#include "teachers/muscle_mlprs.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "core/status.h"
#include "envs/common/registry.h"
#include "teachers/common/rollout.h"
#include "tests/envs/env_testing.h"

namespace demogym {
namespace {

std::vector<double> Sequence(Controller* c, uint64_t seed, int n) {
  c->Reset(seed);
  Eigen::VectorXd obs = Eigen::VectorXd::Zero(5), action(1);
  std::vector<double> u;
  for (int i = 0; i < n; ++i) {
    c->Act(obs, action);
    u.push_back(action[0]);
  }
  return u;
}

TEST(MuscleMlprsTest, LevelsAndHoldStatistics) {
  std::unique_ptr<Env> env = BuiltinEnvs().Make("MuscleArmReach-v0", {});
  const Options options = {
      {"levels", 5.0}, {"amplitude", 0.8}, {"hold_min", 2.0}, {"hold_max", 6.0}};
  std::unique_ptr<Controller> c = BuiltinTeachers().Make("muscle-mlprs", *env, options);
  const std::vector<double> u = Sequence(c.get(), 3, 200000);
  // split into holds: a new level never repeats the last, so runs are holds
  std::map<double, int> level_count;
  std::map<int, int> hold_count;
  int run = 1, holds = 0;
  for (size_t i = 1; i <= u.size(); ++i) {
    if (i < u.size() && u[i] == u[i - 1]) {
      ++run;
      continue;
    }
    if (i < u.size()) {  // the last hold may be cut short
      ++hold_count[run];
      ++level_count[u[i - 1]];
      ++holds;
    }
    run = 1;
  }
  // levels: exactly -0.8, -0.4, 0, 0.4, 0.8, each a fifth of the holds
  ASSERT_EQ(level_count.size(), 5u);
  const double expected[5] = {-0.8, -0.4, 0.0, 0.4, 0.8};
  int j = 0;
  for (const auto& [level, n] : level_count) {
    EXPECT_NEAR(level, expected[j++], 1e-15);
    EXPECT_NEAR(n / double(holds), 0.2, 0.01) << level;
  }
  // holds: uniform on {2, ..., 6} control periods, mean 4
  ASSERT_EQ(hold_count.size(), 5u);
  EXPECT_EQ(hold_count.begin()->first, 2);
  EXPECT_EQ(hold_count.rbegin()->first, 6);
  double mean = 0;
  for (const auto& [h, n] : hold_count) {
    EXPECT_NEAR(n / double(holds), 0.2, 0.01) << h;
    mean += h * double(n) / holds;
  }
  EXPECT_NEAR(mean, 4.0, 0.02);
  std::printf("mlprs: %d holds, mean hold %.3f periods\n", holds, mean);
}

// (the same seed gives the same bytes: teacher_contract_test.cc)
TEST(MuscleMlprsTest, DifferentSeedDifferentSignalDefaultLevelsAndDrivesTheEnv) {
  std::unique_ptr<Env> env = BuiltinEnvs().Make("MuscleArmReach-v0", {});
  std::unique_ptr<Controller> c = BuiltinTeachers().Make("muscle-mlprs", *env, {});
  const std::vector<double> a = Sequence(c.get(), 9, 1000), d = Sequence(c.get(), 10, 1000);
  EXPECT_NE(0, std::memcmp(a.data(), d.data(), a.size() * sizeof(double)));
  // the defaults: 7 levels in [-1, 1], holds 1..10
  for (double u : a) {
    const double k = (u + 1) * 3;
    EXPECT_NEAR(k, std::round(k), 1e-12);
    EXPECT_LE(std::abs(u), 1.0);
  }
  // drives the env: 1,000 samples as seed 003 (10 episodes of 100 steps)
  int moved = 0;
  for (uint64_t seed = 0; seed < 10; ++seed) {
    const Trajectory t = RunEpisode(env.get(), c.get(), seed, nullptr);
    EXPECT_EQ(t.steps(), 100);
    moved += t.states.col(0).cwiseAbs().maxCoeff() > 0.2;
  }
  EXPECT_GE(moved, 8);
}

TEST(MuscleMlprsTest, BadOptions) {
  std::unique_ptr<Env> env = BuiltinEnvs().Make("MuscleArmReach-v0", {});
  auto expect_invalid = [&](const Options& options, const char* fragment) {
    SCOPED_TRACE(fragment);
    ExpectError([&] { BuiltinTeachers().Make("muscle-mlprs", *env, options); },
                ErrorCode::kInvalidArgument, fragment);
  };
  expect_invalid({{"levels", 1.0}}, "option 'levels'");
  expect_invalid({{"levels", 2.5}}, "whole number");
  expect_invalid({{"amplitude", 0.0}}, "option 'amplitude'");
  expect_invalid({{"amplitude", 1.5}}, "option 'amplitude'");
  expect_invalid({{"hold_min", 0.0}}, "option 'hold_min'");
  expect_invalid({{"hold_min", 5.0}, {"hold_max", 3.0}}, "'hold_max' must be >= 'hold_min'");
}

}  // namespace
}  // namespace demogym
