#include "learners/behavioural_cloning.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/status.h"
#include "envs/common/registry.h"
#include "learners/policy_controller.h"
#include "proto/policy_conversion.h"
#include "teachers/common/parallel_episodes.h"

namespace demogym {
namespace {

// Two bangbang-pd demonstrations from hanging, recorded in-process.
Dataset TeacherDataset(double seconds) {
  const Options options = {{"sensor_noise_deg", 1.0},
                           {"actuator_noise_power", 0.1},
                           {"max_episode_steps", seconds / 0.01}};
  std::vector<EpisodeStart> starts = {{0, true, Eigen::Vector4d(0, 0, M_PI, 0)},
                                      {1, true, Eigen::Vector4d(0, 0, M_PI, 0)}};
  Dataset d;
  d.dataset_id = "demogym/test-v0";
  d.env_id = "CartPoleSwingUp-v0";
  std::unique_ptr<Env> env = BuiltinEnvs().Make(d.env_id, options);
  d.observation_space = env->spec().observation_space;
  d.action_space = env->spec().action_space;
  d.provenance = {{"observation_names", d.observation_space.names},
                  {"action_names", d.action_space.names}};
  d.episodes = RunEpisodes(
      [&] { return BuiltinEnvs().Make(d.env_id, options); },
      [](const Env& e) { return BuiltinTeachers().Make("bangbang-pd", e, {}); }, starts, 2);
  return d;
}

TEST(BehaviouralCloningTest, FitsTheDemonstratedActions) {
  const Dataset d = TeacherDataset(20);
  BcOptions bc;
  bc.inputs = {"theta", "theta_dot"};
  bc.epochs = 60;
  bc.restarts = 2;
  const BcResult r = TrainBehaviouralCloning(d, bc);
  EXPECT_EQ(r.samples, 4000);
  EXPECT_EQ(r.policy.net.layer_sizes(), (std::vector<int>{2, 5, 1}));
  EXPECT_EQ(r.policy.observation_layout, (std::vector<std::string>{"theta", "theta_dot"}));
  EXPECT_EQ(r.policy.action_layout, (std::vector<std::string>{"force"}));
  EXPECT_EQ(r.policy.env_id, "CartPoleSwingUp-v0");
  // far below the spread of the actions, and the kept restart is the best one
  double mean = 0, var = 0;
  for (const Trajectory& t : d.episodes) mean += t.actions.sum();
  mean /= r.samples;
  for (const Trajectory& t : d.episodes) var += (t.actions.array() - mean).square().sum();
  var /= r.samples;
  EXPECT_LT(r.training.mse_final, 0.2 * var);
  ASSERT_EQ(r.restart_mse.size(), 2u);
  EXPECT_EQ(r.training.mse_final, std::min(r.restart_mse[0], r.restart_mse[1]));
  // the same options give the same policy
  const BcResult again = TrainBehaviouralCloning(d, bc);
  EXPECT_EQ(again.policy.net.weights(), r.policy.net.weights());
}

TEST(BehaviouralCloningTest, TeacherTargetsAndSineCosineFeatures) {
  const Dataset d = TeacherDataset(5);
  BcOptions bc;
  bc.inputs = {"sin(theta)", "cos(theta)", "theta_dot"};
  bc.target = "teacher";
  bc.epochs = 30;
  const BcResult r = TrainBehaviouralCloning(d, bc);
  EXPECT_EQ(r.policy.net.num_inputs(), 3);
  // the features are computed from the observation
  const EnvSpec& spec = BuiltinEnvs().FindSpec("CartPoleSwingUp-v0")[0];
  PolicyController controller(r.policy, spec);
  Eigen::VectorXd obs = Eigen::Vector4d(0, 0, 0.3, -0.7), action(1);
  controller.Act(obs, action);
  EXPECT_EQ(action[0],
            r.policy.net.Predict(Eigen::Vector3d(std::sin(0.3), std::cos(0.3), -0.7))[0]);
  // imitating the teacher's clean output fits it better than the noisy applied values do
  BcOptions applied = bc;
  applied.target = "applied";
  EXPECT_LT(r.training.mse_final, TrainBehaviouralCloning(d, applied).training.mse_final);
  bc.target = "oracle";
  EXPECT_THROW(TrainBehaviouralCloning(d, bc), Error);
  bc.target = "teacher";
  bc.inputs = {"tan(theta)"};
  EXPECT_THROW(TrainBehaviouralCloning(d, bc), Error);
}

TEST(BehaviouralCloningTest, BadInputIsRejected) {
  const Dataset d = TeacherDataset(1);
  BcOptions bc;
  bc.inputs = {"phi"};
  EXPECT_THROW(TrainBehaviouralCloning(d, bc), Error);
  bc.inputs = {};
  bc.hidden = {0};
  try {
    TrainBehaviouralCloning(d, bc);
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("hidden"), std::string::npos);
  }
  Dataset empty = d;
  empty.episodes.clear();
  bc.hidden = {5};
  EXPECT_THROW(TrainBehaviouralCloning(empty, bc), Error);
}

TEST(PolicyControllerTest, PicksTheNamedInputsAndChecksTheEnv) {
  const Dataset d = TeacherDataset(2);
  BcOptions bc;
  bc.inputs = {"theta_dot", "theta"};  // order matters
  bc.epochs = 5;
  const BcResult r = TrainBehaviouralCloning(d, bc);
  const EnvSpec& spec = BuiltinEnvs().FindSpec("CartPoleSwingUp-v0")[0];
  PolicyController controller(r.policy, spec);
  Eigen::VectorXd obs = Eigen::Vector4d(7, 8, 2.5, -1.5), action(1);
  controller.Act(obs, action);
  EXPECT_EQ(action[0], r.policy.net.Predict(Eigen::Vector2d(-1.5, 2.5))[0]);

  // over the wire and back: the same outputs, bit for bit
  v1::Mlp wire;
  PolicyToWire(r.policy, &wire);
  PolicyController back(PolicyFromWire(wire), spec);
  Eigen::VectorXd again(1);
  back.Act(obs, again);
  EXPECT_EQ(again[0], action[0]);

  // another env, a missing input, non-finite weights
  EXPECT_THROW(PolicyController(r.policy, BuiltinEnvs().FindSpec("CartPoleSwingUpHome-v0")[0]),
               Error);
  Policy renamed = r.policy;
  renamed.observation_layout = {"theta_dot", "phi"};
  EXPECT_THROW(PolicyController(renamed, spec), Error);
  v1::Mlp bad = wire;
  bad.set_weights(0, std::nan(""));
  EXPECT_THROW(PolicyFromWire(bad), Error);
  bad = wire;
  bad.mutable_weights()->RemoveLast();
  EXPECT_THROW(PolicyFromWire(bad), Error);
}

TEST(BehaviouralCloningTest, ShortSeedExperimentBeatsTheUntrainedNet) {
  // cartpole-t1-e3 with fewer epochs: 2 demonstrations of 50 s
  Dataset d = TeacherDataset(50);
  BcOptions bc;
  bc.inputs = {"theta", "theta_dot"};
  bc.epochs = 100;
  bc.goal = 0.1;
  bc.restarts = 3;
  const BcResult trained = TrainBehaviouralCloning(d, bc);
  BcOptions none = bc;
  none.epochs = 1;
  none.restarts = 1;
  const BcResult untrained = TrainBehaviouralCloning(d, none);
  auto score = [](const Policy& p) {
    return RunExecutionProtocol(
               [] {
                 return BuiltinEnvs().Make("CartPoleSwingUp-v0", {{"sensor_noise_deg", 1.0}});
               },
               [&p](const Env& env) { return std::make_unique<PolicyController>(p, env.spec()); },
               ParseExecutionProtocol("grid36"), 1000000, 2)
        .successes;
  };
  const int trained_successes = score(trained.policy);
  const int untrained_successes = score(untrained.policy);
  std::printf("short t1-e3: trained %d/36, one epoch %d/36\n", trained_successes,
              untrained_successes);
  EXPECT_GT(trained_successes, untrained_successes);
  EXPECT_GE(trained_successes, 18);
}

}  // namespace
}  // namespace demogym
