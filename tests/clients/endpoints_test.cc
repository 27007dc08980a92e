// Several servers behind one Client (docs/design.md §11.10): Demonstrate and
// Evaluate jobs spread over both and give the one-server episodes, a server that does not
// answer is dropped, handles stay on the server that made them.
#include <gtest/gtest.h>

#include <atomic>
#include <set>

#include "clients/cpp/client.h"
#include "clients/cpp/demonstrations.h"
#include "server/server.h"
#include "tests/clients/loopback_server.h"

namespace demogym {
namespace {

class EndpointsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ServerConfig config;
    config.threads = 1;
    a_ = StartLoopbackServer(config);
    b_ = StartLoopbackServer(config);
  }
  static DemonstrationJob Job() {
    DemonstrationJob job;
    job.env_id = "CartPoleSwingUp-v0";
    job.options = {{"sensor_noise_deg", 1.0}};
    job.teacher_id = "bangbang-pd";
    job.episodes = 8;
    job.duration_s = 1.0;
    job.init = "random";
    job.seed = 3;
    job.progress = false;
    return job;
  }
  static void ExpectSameEpisodes(const Demonstrations& x, const Demonstrations& y) {
    ASSERT_EQ(x.episodes.size(), y.episodes.size());
    for (size_t k = 0; k < x.episodes.size(); ++k) {
      EXPECT_EQ(x.episodes[k].seed, y.episodes[k].seed);
      EXPECT_EQ(x.episodes[k].observations, y.episodes[k].observations);
      EXPECT_EQ(x.episodes[k].actions, y.episodes[k].actions);
      EXPECT_EQ(x.episodes[k].states, y.episodes[k].states);
    }
  }
  std::unique_ptr<Server> a_, b_;
};

TEST_F(EndpointsTest, DemonstrateSpreadsOverBothAndEqualsOneServer) {
  Client one(a_->endpoint());
  Client both(a_->endpoint() + "," + b_->endpoint());
  EXPECT_EQ(both.num_endpoints(), 2);
  const Demonstrations reference = CollectDemonstrations(&one, Job());
  const Demonstrations spread = CollectDemonstrations(&both, Job());
  ExpectSameEpisodes(reference, spread);

  // both servers answer requests of one job, in request order
  std::multiset<int> servers;
  std::vector<int> order;
  SpreadJob job;
  job.count = 6;
  job.request = [](int i) {
    v1::Request request;
    v1::Demonstrate* d = request.mutable_demonstrate();
    d->set_env_id("CartPoleSwingUp-v0");
    d->set_teacher_id("bangbang-pd");
    d->set_episodes(1);
    d->set_first_episode(static_cast<uint32_t>(i));
    d->set_duration_s(0.5);
    return request;
  };
  job.timeout_s = [](int) { return 10.0; };
  job.per_server = 2;
  job.on_reply = [&](int i, const v1::Reply& reply, int server) {
    order.push_back(i);
    servers.insert(server);
    EXPECT_EQ(reply.demonstrate().first_episode(), static_cast<uint32_t>(i));
  };
  both.CallSpread(job);
  EXPECT_EQ(order, (std::vector<int>{0, 1, 2, 3, 4, 5}));
  EXPECT_GT(servers.count(0), 0u);
  EXPECT_GT(servers.count(1), 0u);
}

TEST(EndpointsEvaluateTest, EvaluateSpreadsOverBothAndEqualsOneServer) {
  // two servers whose teacher "counted" (bangbang-pd) counts the controllers
  // each server makes
  std::atomic<int> made[2] = {0, 0};
  TeacherRegistry teachers[2] = {BuiltinTeachers(), BuiltinTeachers()};
  std::unique_ptr<Server> servers[2];
  for (int s = 0; s < 2; ++s) {
    TeacherSpec spec = *BuiltinTeachers().Find("bangbang-pd");
    spec.id = "counted";
    teachers[s].Add(spec, [&made, s](const Env& env, const Options& options) {
      ++made[s];
      return BuiltinTeachers().Make("bangbang-pd", env, options);
    });
    ServerConfig config;
    config.bind = "tcp://127.0.0.1:*";
    config.log = false;
    config.threads = 1;
    servers[s] = std::make_unique<Server>(config, BuiltinEnvs(), teachers[s]);
    servers[s]->Start();
  }
  Client one(servers[0]->endpoint());
  Client both(servers[0]->endpoint() + "," + servers[1]->endpoint());
  EvaluationJob job;
  job.env_id = "CartPoleSwingUp-v0";
  job.options = {{"sensor_noise_deg", 1.0}};
  job.teacher_id = "counted";
  job.duration_s = 0.3;
  for (const char* protocol : {"grid36", "random:5,9"}) {
    job.protocol = protocol;
    const v1::EvaluateReply reference = EvaluateOnServer(&one, job);
    made[0] = made[1] = 0;
    const v1::EvaluateReply spread = EvaluateOnServer(&both, job);
    EXPECT_EQ(spread.SerializeAsString(), reference.SerializeAsString()) << protocol;
    EXPECT_GT(made[0].load(), 0) << protocol;  // both servers ran episodes
    EXPECT_GT(made[1].load(), 0) << protocol;
  }
  // a range of grid36, spread: the whole run's episodes 30..35
  job.protocol = "grid36";
  const v1::EvaluateReply whole = EvaluateOnServer(&one, job);
  job.first_episode = 30;
  job.episodes = 6;
  const v1::EvaluateReply part = EvaluateOnServer(&both, job);
  ASSERT_EQ(part.outcomes_size(), 6);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(part.outcomes(i).SerializeAsString(), whole.outcomes(30 + i).SerializeAsString());
  }
}

TEST_F(EndpointsTest, ASilentServerIsDroppedAndTheJobEndsOnTheOther) {
  // a port nobody listens on: its requests wait unanswered, then move
  const std::string silent = "tcp://127.0.0.1:1";
  ClientConfig config;
  config.timeout_s = 0.3;
  config.max_tries = 2;
  Client one(a_->endpoint());
  Client both(silent + "," + a_->endpoint(), config);
  const Demonstrations reference = CollectDemonstrations(&one, Job());
  const Demonstrations spread = CollectDemonstrations(&both, Job());
  ExpectSameEpisodes(reference, spread);
  // the next requests go to the server that answers, without waiting
  EXPECT_FALSE(both.Ping().empty());
  EXPECT_FALSE(both.Ping().empty());
}

TEST_F(EndpointsTest, HandlesStayOnTheServerThatMadeThem) {
  ClientConfig config;
  config.timeout_s = 0.5;
  config.max_tries = 1;
  Client both(a_->endpoint() + "," + b_->endpoint(), config);
  RemoteEnv x(&both, "CartPoleSwingUp-v0", {}, 1);
  RemoteEnv y(&both, "CartPoleSwingUp-v0", {}, 1);
  EXPECT_NE(Client::ServerOfHandle(x.handle()), Client::ServerOfHandle(y.handle()));
  // the same seed on both servers: the same trajectory, step by step
  const Eigen::VectorXd rx = x.Reset(7).obs, ry = y.Reset(7).obs;
  EXPECT_EQ(rx, ry);
  for (int i = 0; i < 20; ++i) {
    const Eigen::VectorXd action = Eigen::VectorXd::Constant(1, 0.1 * (i % 5) - 0.2);
    EXPECT_EQ(x.Step(action).obs, y.Step(action).obs) << i;
  }
  // with the server of y gone, x goes on and y times out
  (Client::ServerOfHandle(y.handle()) == 0 ? a_ : b_)->Stop();
  EXPECT_NO_THROW(x.Step(Eigen::VectorXd::Zero(1)));
  EXPECT_THROW(y.Step(Eigen::VectorXd::Zero(1)), TimeoutError);
  EXPECT_NO_THROW(x.Close());
}

}  // namespace
}  // namespace demogym
