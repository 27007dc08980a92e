// FurutaSwingUp-v0 and its teacher through a real server on
// tcp://127.0.0.1:*: RemoteEnv against the in-process env (bit-equal),
// Demonstrate and Evaluate of furuta-energy-lqr.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "clients/cpp/client.h"
#include "clients/cpp/demonstrations.h"
#include "core/status.h"
#include "envs/common/registry.h"
#include "server/server.h"
#include "teachers/common/parallel_episodes.h"
#include "teachers/common/rollout.h"
#include "teachers/common/teacher.h"
#include "tests/clients/loopback_server.h"

namespace demogym {
namespace {

constexpr char kFuruta[] = "FurutaSwingUp-v0";
constexpr char kTeacher[] = "furuta-energy-lqr";

bool BitEqual(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

class FurutaRemoteTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ServerConfig config;
    config.threads = 2;
    server_ = StartLoopbackServer(config);
    ClientConfig client_config;
    client_config.timeout_s = 60.0;
    client_ = std::make_unique<Client>(server_->endpoint(), client_config);
  }
  void TearDown() override {
    client_.reset();
    server_->Stop();
  }

  std::unique_ptr<Server> server_;
  std::unique_ptr<Client> client_;
};

TEST_F(FurutaRemoteTest, RemoteEnvEqualsInProcessEnvBitForBit) {
  // noise on, random start from the seed, the teacher's actions from the
  // in-process observations (some over T_max, clipped)
  const Options options = {{"sensor_noise_deg", 1.0}, {"actuator_noise_power", 1e-4}};
  RemoteEnv remote(client_.get(), kFuruta, options);
  std::unique_ptr<Env> local = BuiltinEnvs().Make(kFuruta, options);
  EXPECT_EQ(remote.spec().id, kFuruta);
  EXPECT_DOUBLE_EQ(remote.spec().action_space.high[0], 0.3);
  std::unique_ptr<Controller> teacher = BuiltinTeachers().Make(kTeacher, *local, {});

  for (uint64_t seed : {42, 43}) {
    SCOPED_TRACE(seed);
    Eigen::VectorXd obs(4), action(1);
    StepInfo info;
    local->Reset(seed, nullptr, obs, &info);
    teacher->Reset(seed);
    const RemoteEnv::ResetResult first = remote.Reset(seed);
    ASSERT_TRUE(BitEqual(first.obs, obs));
    ASSERT_TRUE(BitEqual(first.info.state, info.state));
    int clipped = 0;
    for (int k = 0; k < 400; ++k) {
      teacher->Act(obs, action);
      if (k % 50 == 0) action[0] = k % 100 == 0 ? 1.0 : -1.0;  // over the limit
      double reward;
      bool terminated, truncated;
      local->Step(action, obs, &reward, &terminated, &truncated, &info);
      const RemoteEnv::StepResult r = remote.Step(action);
      ASSERT_TRUE(BitEqual(r.obs, obs)) << "step " << k;
      ASSERT_TRUE(BitEqual(r.info.state, info.state)) << "step " << k;
      ASSERT_TRUE(BitEqual(r.info.applied_action, info.applied_action)) << "step " << k;
      EXPECT_EQ(r.reward, reward);
      EXPECT_EQ(r.terminated, terminated);
      EXPECT_EQ(r.truncated, truncated);
      EXPECT_EQ(r.info.action_clipped, info.action_clipped);
      clipped += info.action_clipped;
    }
    EXPECT_GE(clipped, 8);
  }
}

TEST_F(FurutaRemoteTest, DemonstrateEqualsInProcessRollouts) {
  for (const char* mode_name : {"swing", "mlprs"}) {
    const std::string mode = mode_name;
    SCOPED_TRACE(mode);
    DemonstrationJob job;
    job.env_id = kFuruta;
    job.options = {{"sensor_noise_deg", 1.0}};
    job.teacher_id = kTeacher;
    job.teacher_options = {{"mode", mode}};
    job.episodes = 2;
    job.seed = 5;
    job.init = "random";
    job.duration_s = 20.0;
    job.progress = false;
    const Demonstrations demos = CollectDemonstrations(client_.get(), job);
    ASSERT_EQ(demos.episodes.size(), 2u);
    EXPECT_DOUBLE_EQ(demos.spec.action_space.high[0], 0.3);
    for (int k = 0; k < 2; ++k) {
      SCOPED_TRACE(k);
      const Trajectory& d = demos.episodes[k];
      EXPECT_EQ(d.seed, 5u + k);
      std::unique_ptr<Env> env =
          BuiltinEnvs().Make(kFuruta, {{"sensor_noise_deg", 1.0}, {"max_episode_steps", 1000.0}});
      std::unique_ptr<Controller> t = BuiltinTeachers().Make(kTeacher, *env, job.teacher_options);
      const Trajectory local = RunEpisode(env.get(), t.get(), 5 + k, nullptr);
      ASSERT_EQ(d.steps(), 1000);
      EXPECT_TRUE(BitEqual(d.observations, local.observations));
      EXPECT_TRUE(BitEqual(d.actions, local.actions));
      EXPECT_TRUE(BitEqual(d.controller_actions, local.controller_actions));
      EXPECT_TRUE(BitEqual(d.states, local.states));
      EXPECT_EQ(d.success, local.success);
      if (mode == "swing") {
        EXPECT_TRUE(d.success);
      } else {
        // open loop: only the five levels, the arm within +-pi
        const std::set<double> levels = {-0.1, -0.05, 0.0, 0.05, 0.1};
        for (int i = 0; i < d.steps(); ++i) EXPECT_EQ(levels.count(d.actions(i, 0)), 1u) << i;
        EXPECT_LT(d.states.col(0).cwiseAbs().maxCoeff(), M_PI);
      }
    }
  }
  // a bad teacher option is the server's InvalidArgument, naming it
  DemonstrationJob bad;
  bad.env_id = kFuruta;
  bad.teacher_id = kTeacher;
  bad.teacher_options = {{"mode", std::string("dance")}};
  bad.duration_s = 1.0;
  bad.progress = false;
  try {
    CollectDemonstrations(client_.get(), bad);
    ADD_FAILURE() << "mode dance accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("option 'mode'"), std::string::npos) << e.what();
  }
}

TEST_F(FurutaRemoteTest, EvaluateGrid36OnTheServer) {
  EvaluationJob job;
  job.env_id = kFuruta;
  job.options = {{"sensor_noise_deg", 1.0}};
  job.teacher_id = kTeacher;
  job.protocol = "grid36";
  const v1::EvaluateReply r = EvaluateOnServer(client_.get(), job);
  ASSERT_EQ(r.episodes(), 36u);
  EXPECT_GE(r.successes(), 35u);
  // the same as in process
  const EvaluationResult local =
      RunExecutionProtocol([&] { return BuiltinEnvs().Make(kFuruta, job.options); },
                           [](const Env& env) { return BuiltinTeachers().Make(kTeacher, env, {}); },
                           ParseExecutionProtocol("grid36"), job.seed, 2);
  EXPECT_EQ(static_cast<int>(r.successes()), local.successes);
  for (int k = 0; k < 36; ++k) {
    EXPECT_EQ(r.outcomes(k).success(), local.outcomes[k].success) << k;
    for (int i = 0; i < 4; ++i) {
      EXPECT_EQ(r.outcomes(k).final_window_mean(i), local.outcomes[k].final_window_mean[i]) << k;
    }
  }
  std::printf("furuta-energy-lqr grid36 through the server, 1 deg noise: %u/36\n", r.successes());
}

}  // namespace
}  // namespace demogym
