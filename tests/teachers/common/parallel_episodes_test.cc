#include "teachers/common/parallel_episodes.h"

#include <gtest/gtest.h>

#include "core/status.h"
#include "envs/common/registry.h"

namespace demogym {
namespace {

TEST(ExecutionProtocolTest, Parses) {
  EXPECT_TRUE(ParseExecutionProtocol("grid36").grid);
  const ExecutionProtocol r = ParseExecutionProtocol("random:100,7");
  EXPECT_FALSE(r.grid);
  EXPECT_EQ(r.episodes, 100);
  EXPECT_EQ(r.seed, 7u);
  for (const char* bad :
       {"grid", "random:", "random:10", "random:0,1", "random:x,1", "random:5,-1", "random:5,1x"}) {
    EXPECT_THROW(ParseExecutionProtocol(bad), Error) << bad;
  }
}

// A controller that pushes constantly: fails the swing-up everywhere.
class Constant : public Controller {
 public:
  void Act(const Eigen::Ref<const Eigen::VectorXd>&, Eigen::Ref<Eigen::VectorXd> a) override {
    a.setConstant(0.5);
  }
};

TEST(ExecutionProtocolTest, ThreadCountDoesNotChangeTheResult) {
  auto make_env = [] {
    return BuiltinEnvs().Make("CartPoleSwingUp-v0",
                              {{"sensor_noise_deg", 1.0}, {"max_episode_steps", 50.0}});
  };
  auto make_controller = [](const Env&) { return std::make_unique<Constant>(); };
  const EvaluationResult one =
      RunExecutionProtocol(make_env, make_controller, ParseExecutionProtocol("random:9,3"), 0, 1);
  const EvaluationResult two =
      RunExecutionProtocol(make_env, make_controller, ParseExecutionProtocol("random:9,3"), 0, 2);
  ASSERT_EQ(one.outcomes.size(), 9u);
  for (int k = 0; k < 9; ++k) {
    EXPECT_EQ(one.outcomes[k].seed, 3u + k);
    EXPECT_EQ(one.outcomes[k].initial_state, two.outcomes[k].initial_state);
    EXPECT_EQ(one.outcomes[k].final_window_mean, two.outcomes[k].final_window_mean);
  }
  EXPECT_EQ(one.successes, 0);
  // the grid starts at theta0 = k * 10 deg
  const EvaluationResult grid =
      RunExecutionProtocol(make_env, make_controller, ParseExecutionProtocol("grid36"), 5, 2);
  ASSERT_EQ(grid.outcomes.size(), 36u);
  EXPECT_NEAR(grid.outcomes[9].initial_state[2], M_PI / 2, 1e-12);
  EXPECT_EQ(grid.outcomes[9].seed, 14u);
}

}  // namespace
}  // namespace demogym
