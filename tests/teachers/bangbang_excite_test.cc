#include "teachers/bangbang_excite.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "core/status.h"
#include "envs/common/registry.h"
#include "teachers/common/rollout.h"
#include "tests/envs/env_testing.h"

namespace demogym {
namespace {

// u (2 x n) over the first n steps after Reset.
Eigen::MatrixXd Signal(Controller* c, int n) {
  c->Reset(0);
  Eigen::VectorXd obs = Eigen::VectorXd::Zero(6), action(2);
  Eigen::MatrixXd u(2, n);
  for (int k = 0; k < n; ++k) {
    c->Act(obs, action);
    u.col(k) = action;
  }
  return u;
}

// The steps where row i of u changes, with the new value: {step, value}.
std::vector<std::pair<int, double>> Switches(const Eigen::MatrixXd& u, int i) {
  std::vector<std::pair<int, double>> out;
  for (int k = 0; k < u.cols(); ++k) {
    if (k == 0 ? u(i, 0) != 0.0 : u(i, k) != u(i, k - 1)) out.push_back({k, u(i, k)});
  }
  return out;
}

TEST(BangBangExciteTest, DoubletLevelsAndSwitchingTimes) {
  std::unique_ptr<Env> env = BuiltinEnvs().Make("FlexArm-v0", {});
  ASSERT_DOUBLE_EQ(env->spec().dt, 0.01);
  std::unique_ptr<Controller> c = BuiltinTeachers().Make("bangbang-excite", *env, {});
  const Eigen::MatrixXd u = Signal(c.get(), 900);
  // hub 1: ±0.7 V, T = 0.5 s doublets at 0.3 (+-), 3.0 (-+), 6.8 s (+-)
  using Sw = std::vector<std::pair<int, double>>;
  EXPECT_EQ(Switches(u, 0), Sw({{30, 0.7},
                                {80, -0.7},
                                {130, 0.0},
                                {300, -0.7},
                                {350, 0.7},
                                {400, 0.0},
                                {680, 0.7},
                                {730, -0.7},
                                {780, 0.0}}));
  // hub 2: ±0.5 V, T = 0.4 s doublets at 1.5 (+-), 4.2 (-+), 8.0 s (+-)
  EXPECT_EQ(Switches(u, 1), Sw({{150, 0.5},
                                {190, -0.5},
                                {230, 0.0},
                                {420, -0.5},
                                {460, 0.5},
                                {500, 0.0},
                                {800, 0.5},
                                {840, -0.5},
                                {880, 0.0}}));
  // the hubs are never driven at the same step
  for (int k = 0; k < 900; ++k) EXPECT_FALSE(u(0, k) != 0.0 && u(1, k) != 0.0) << k;
  // the validation part (samples 675-899) is excited on both hubs
  for (int i = 0; i < 2; ++i) EXPECT_GT(u.row(i).tail(225).cwiseAbs().maxCoeff(), 0.0);
  // Reset starts the signal again; the seed does not change it
  EXPECT_EQ(Signal(c.get(), 900), u);
}

TEST(BangBangExciteTest, SinglePatternAndAmplitudes) {
  std::unique_ptr<Env> env = BuiltinEnvs().Make("FlexArm-v0", {});
  std::unique_ptr<Controller> c = BuiltinTeachers().Make(
      "bangbang-excite", *env,
      {{"pattern", std::string("single")}, {"amplitude1", 1.5}, {"amplitude2", 0.25}});
  const Eigen::MatrixXd u = Signal(c.get(), 900);
  using Sw = std::vector<std::pair<int, double>>;
  EXPECT_EQ(Switches(u, 0), Sw({{50, 1.5}, {150, -1.5}, {250, 0.0}}));
  EXPECT_EQ(Switches(u, 1), Sw({{50, 0.25}, {150, -0.25}, {250, 0.0}}));
  ExpectError(
      [&] {
        BuiltinTeachers().Make("bangbang-excite", *env, {{"amplitude1", 6.0}});
      },
      ErrorCode::kInvalidArgument, "option 'amplitude1'");
  ExpectError(
      [&] {
        BuiltinTeachers().Make("bangbang-excite", *env, {{"pattern", std::string("prbs")}});
      },
      ErrorCode::kInvalidArgument, "option 'pattern'");
}

// The `excite` task: 900 steps with the joint-2 stop never hit.
TEST(BangBangExciteTest, SucceedsOnTheExciteTask) {
  std::unique_ptr<Env> env = BuiltinEnvs().Make("FlexArm-v0", {});
  std::unique_ptr<Controller> c = BuiltinTeachers().Make("bangbang-excite", *env, {});
  const Trajectory t = RunEpisode(env.get(), c.get(), 0, nullptr);
  EXPECT_EQ(t.steps(), 900);
  EXPECT_TRUE(t.success);
  // both hubs move (a few degrees at least)
  EXPECT_GT(t.observations.col(0).cwiseAbs().maxCoeff(), 0.05);
  EXPECT_GT(t.observations.col(2).cwiseAbs().maxCoeff(), 0.05);
}

}  // namespace
}  // namespace demogym
