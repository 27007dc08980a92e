#include "learners/behavioural_cloning.h"

#include <gtest/gtest.h>

#include <Eigen/QR>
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
  bc.net_init = "zeros";
  try {
    TrainBehaviouralCloning(d, bc);
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("net_init must be nguyen-widrow or linear"),
              std::string::npos);
  }
}

// The linear start on a nearly linear law: training begins at the linear fit
// (its first epoch's MSE is the fit's, far below a Nguyen-Widrow start's) and
// the training record names the start.
TEST(BehaviouralCloningTest, LinearStartBeginsAtTheLinearFit) {
  const Dataset d = TeacherDataset(4);
  BcOptions bc;
  bc.inputs = {"theta", "theta_dot"};
  bc.hidden = {1};
  bc.epochs = 1;
  std::vector<double> first;
  bc.on_epoch = [&first](int, double mse, double, double, double) { first.push_back(mse); };
  bc.net_init = "linear";
  const BcResult linear = TrainBehaviouralCloning(d, bc);
  EXPECT_EQ(linear.policy.training.at("net_init"), "linear");
  const double linear_start = first.front();
  first.clear();
  bc.net_init = "nguyen-widrow";
  TrainBehaviouralCloning(d, bc);
  const double nw_start = first.front();
  // the least-squares line through the labels, scaled as the net scales them
  int n = 0;
  for (const Trajectory& t : d.episodes) n += t.steps();
  Eigen::MatrixXd xt(n, 3);
  Eigen::VectorXd y(n);
  int row = 0;
  for (const Trajectory& t : d.episodes) {
    for (int s = 0; s < t.steps(); ++s, ++row) {
      xt.row(row) << t.observations(s, 2), t.observations(s, 3), 1.0;
      y(row) = t.actions(s, 0);
    }
  }
  const Eigen::VectorXd theta = xt.colPivHouseholderQr().solve(y);
  const double fit_mse = (xt * theta - y).squaredNorm() / n;
  EXPECT_LT(linear_start, 1.01 * fit_mse);
  EXPECT_LT(linear_start, 0.5 * nw_start);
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
