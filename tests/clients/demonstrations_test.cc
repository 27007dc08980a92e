// Client-side Demonstrate/Evaluate against a real server, and server-side
// evaluation of a policy against stepping the same policy through RemoteEnv.
#include "clients/cpp/demonstrations.h"

#include <gtest/gtest.h>

#include "envs/common/registry.h"
#include "learners/behavioural_cloning.h"
#include "learners/policy_controller.h"
#include "server/server.h"
#include "teachers/common/parallel_episodes.h"
#include "teachers/common/teacher.h"
#include "tests/clients/loopback_server.h"

namespace demogym {
namespace {

class DemonstrationsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ServerConfig config;
    config.threads = 2;
    config.max_episodes = 3;  // forces the client to split jobs
    server_ = StartLoopbackServer(config);
    client_ = std::make_unique<Client>(server_->endpoint());
  }
  std::unique_ptr<Server> server_;
  std::unique_ptr<Client> client_;
};

TEST_F(DemonstrationsTest, SplitJobsEqualOneJob) {
  DemonstrationJob job;
  job.env_id = "CartPoleSwingUp-v0";
  job.options = {{"sensor_noise_deg", 1.0}, {"actuator_noise_power", 0.1}};
  job.teacher_id = "bangbang-pd";
  job.episodes = 7;
  job.duration_s = 1.0;
  job.init = "random";
  job.progress = false;
  const Demonstrations split = CollectDemonstrations(client_.get(), job);  // 3 + 3 + 1
  ASSERT_EQ(split.episodes.size(), 7u);
  job.episodes_per_request = 1;
  const Demonstrations single = CollectDemonstrations(client_.get(), job);
  for (int k = 0; k < 7; ++k) {
    EXPECT_EQ(split.episodes[k].seed, static_cast<uint64_t>(k));
    EXPECT_EQ(split.episodes[k].observations, single.episodes[k].observations);
    EXPECT_EQ(split.episodes[k].actions, single.episodes[k].actions);
  }
  job.episodes_per_request = 4;  // over the server's --max-episodes
  EXPECT_THROW(CollectDemonstrations(client_.get(), job), Error);
}

// every recorded array of two episodes, bit for bit
void ExpectSameEpisode(const Trajectory& a, const Trajectory& b) {
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.initial_state, b.initial_state);
  EXPECT_EQ(a.observations, b.observations);
  EXPECT_EQ(a.actions, b.actions);
  EXPECT_EQ(a.controller_actions, b.controller_actions);
  EXPECT_EQ(a.rewards, b.rewards);
  EXPECT_EQ(a.terminations, b.terminations);
  EXPECT_EQ(a.truncations, b.truncations);
  EXPECT_EQ(a.states, b.states);
  EXPECT_EQ(a.acted_by, b.acted_by);
  EXPECT_EQ(a.success, b.success);
}

TEST_F(DemonstrationsTest, OneServerTwoServersAndASinkGiveTheSameEpisodes) {
  // one server (its own reply, freed as it is converted), two servers
  // (CallSpread), and a sink: the same episodes, the episodes run in-process
  DemonstrationJob job;
  job.env_id = "CartPoleSwingUp-v0";
  job.options = {{"sensor_noise_deg", 1.0}};
  job.teacher_id = "bangbang-pd";
  job.episodes = 5;
  job.duration_s = 0.5;
  job.seed = 3;
  job.progress = false;
  const Demonstrations one = CollectDemonstrations(client_.get(), job);  // 3 + 2
  std::unique_ptr<Server> other = StartLoopbackServer(ServerConfig());
  Client both(server_->endpoint() + "," + other->endpoint());
  const Demonstrations two = CollectDemonstrations(&both, job);
  std::vector<Trajectory> sunk(5);
  CollectDemonstrations(client_.get(), job, [&](int k, Trajectory&& t) { sunk[k] = std::move(t); });
  Options options = job.options;
  options["max_episode_steps"] = 50.0;
  std::vector<EpisodeStart> starts;
  for (int k = 0; k < 5; ++k) starts.push_back({3u + k, true, Eigen::Vector4d(0, 0, M_PI, 0)});
  const std::vector<Trajectory> local = RunEpisodes(
      [&] { return BuiltinEnvs().Make(job.env_id, options); },
      [&](const Env& env) { return BuiltinTeachers().Make(job.teacher_id, env, {}); }, starts, 1);
  ASSERT_EQ(one.episodes.size(), 5u);
  ASSERT_EQ(two.episodes.size(), 5u);
  EXPECT_EQ(one.spec.max_episode_steps, 50);
  for (int k = 0; k < 5; ++k) {
    ExpectSameEpisode(one.episodes[k], local[k]);
    ExpectSameEpisode(two.episodes[k], local[k]);
    ExpectSameEpisode(sunk[k], local[k]);
  }
}

TEST_F(DemonstrationsTest, ServerSideEvaluationEqualsSteppingThroughRemoteEnv) {
  // a small policy from two short demonstrations
  DemonstrationJob job;
  job.env_id = "CartPoleSwingUp-v0";
  job.options = {{"sensor_noise_deg", 1.0}, {"actuator_noise_power", 0.1}};
  job.teacher_id = "bangbang-pd";
  job.episodes = 2;
  job.duration_s = 5.0;
  job.progress = false;
  Demonstrations demos = CollectDemonstrations(client_.get(), job);
  Dataset dataset;
  dataset.env_id = job.env_id;
  dataset.observation_space = demos.spec.observation_space;
  dataset.action_space = demos.spec.action_space;
  dataset.provenance = {{"observation_names", demos.spec.observation_space.names},
                        {"action_names", demos.spec.action_space.names}};
  dataset.episodes = std::move(demos.episodes);
  BcOptions bc;
  bc.epochs = 10;
  const auto policy = std::make_shared<const Policy>(TrainBehaviouralCloning(dataset, bc).policy);

  // server-side
  EvaluationJob eval;
  eval.env_id = job.env_id;
  eval.options = {{"sensor_noise_deg", 1.0}};
  eval.policy = policy;
  eval.protocol = "random:3,11";
  eval.duration_s = 4.0;
  const v1::EvaluateReply remote = EvaluateOnServer(client_.get(), eval);
  ASSERT_EQ(remote.episodes(), 3u);

  // the same episodes stepped one by one through RemoteEnv
  for (int k = 0; k < 3; ++k) {
    RemoteEnv env(client_.get(), job.env_id,
                  {{"sensor_noise_deg", 1.0}, {"max_episode_steps", 400.0}});
    PolicyController controller(*policy, env.spec());
    RemoteEnv::ResetResult first = env.Reset(11 + k);
    const v1::EpisodeOutcome& o = remote.outcomes(k);
    EXPECT_EQ(std::vector<double>(first.info.state.data(), first.info.state.data() + 4),
              std::vector<double>(o.initial_state().begin(), o.initial_state().end()));
    Eigen::VectorXd obs = first.obs, action(1);
    int steps = 0;
    RemoteEnv::StepResult r;
    Eigen::MatrixXd states(400, 4);
    do {
      controller.Act(obs, action);
      r = env.Step(action);
      obs = r.obs;
      states.row(steps++) = r.info.state.transpose();
    } while (!r.terminated && !r.truncated);
    EXPECT_EQ(steps, static_cast<int>(o.steps()));
    EXPECT_EQ(r.info.success, o.success());
    const Eigen::VectorXd mean =
        states.topRows(steps).bottomRows(std::min(steps, 1000)).colwise().mean();
    for (int i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(mean[i], o.final_window_mean(i)) << k << " " << i;
  }
}

}  // namespace
}  // namespace demogym
