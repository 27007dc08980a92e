// Exactly-once stepping under Lazy Pirate retries (docs/design.md §11): the server
// drops chosen replies on purpose (ServerConfig::drop_reply_for_testing), the
// client times out, reopens its socket and resends the same request, and the
// server answers the retry from its reply cache without running it again.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <atomic>
#include <chrono>
#include <memory>
#include <string>

#include "clients/cpp/client.h"
#include "core/status.h"
#include "envs/common/registry.h"
#include "server/server.h"

namespace demogym {
namespace {

constexpr char kCartPole[] = "CartPoleSwingUp-v0";

// A server that drops the first reply to each kind of request the test
// names, and a Lazy Pirate client with short tries.
class RetryTest : public ::testing::Test {
 protected:
  void StartServer(v1::Request::BodyCase drop_first) {
    ServerConfig config;
    config.bind = "tcp://127.0.0.1:*";
    config.log = false;
    config.drop_reply_for_testing = [this, drop_first](const v1::Request& request) {
      if (request.body_case() != drop_first) return false;
      if (drop_all_) return true;
      return dropped_.fetch_add(1) == 0;
    };
    server_ = std::make_unique<Server>(config, BuiltinEnvs());
    server_->Start();
    ClientConfig client_config;
    client_config.timeout_s = 0.3;
    client_config.max_tries = 3;
    client_ = std::make_unique<Client>(server_->endpoint(), client_config);
  }
  void TearDown() override {
    client_.reset();
    if (server_ != nullptr) server_->Stop();
  }

  std::atomic<int> dropped_{0};
  std::atomic<bool> drop_all_{false};
  std::unique_ptr<Server> server_;
  std::unique_ptr<Client> client_;
};

TEST_F(RetryTest, RetriedStepAdvancesTheEnvOnce) {
  StartServer(v1::Request::kStep);
  RemoteEnv env(client_.get(), kCartPole);
  RemoteEnv reference(client_.get(), kCartPole);
  env.Reset(7);
  reference.Reset(7);
  const Eigen::VectorXd action = Eigen::VectorXd::Constant(1, 3.0);

  const auto start = std::chrono::steady_clock::now();
  const RemoteEnv::StepResult first = env.Step(action);  // reply dropped, retried
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(dropped_.load(), 1) << "the hook dropped no Step reply";
  EXPECT_GE(elapsed, 0.29) << "the first try cannot have been answered";
  EXPECT_EQ(first.info.elapsed_steps, 1) << "the retry ran the Step again";

  // the same trajectory as an env that was stepped once, reply delivered
  const RemoteEnv::StepResult expected = reference.Step(action);
  EXPECT_EQ(first.obs, expected.obs);
  EXPECT_EQ(first.reward, expected.reward);
  EXPECT_EQ(first.info.state, expected.info.state);
  const RemoteEnv::StepResult second = env.Step(action);
  EXPECT_EQ(second.info.elapsed_steps, 2);
  EXPECT_EQ(second.obs, reference.Step(action).obs);
}

TEST_F(RetryTest, ResentResetIsAnsweredTheSame) {
  StartServer(v1::Request::kReset);
  RemoteEnv env(client_.get(), kCartPole, Options(), 3);
  const RemoteEnv::ResetResult first = env.Reset();  // reply dropped, retried
  EXPECT_EQ(dropped_.load(), 1);
  RemoteEnv reference(client_.get(), kCartPole, Options(), 3);
  const RemoteEnv::ResetResult expected = reference.Reset();
  EXPECT_EQ(first.obs, expected.obs);
  EXPECT_EQ(first.info.episode_seed, expected.info.episode_seed);
  // a retry did not reset twice: the env's seed stream moved on by one
  EXPECT_EQ(env.Reset().info.episode_seed, reference.Reset().info.episode_seed);
}

TEST_F(RetryTest, RetriedMakeMakesOneHandle) {
  StartServer(v1::Request::kMake);
  const MadeHandle made = client_->Make(kCartPole, Options(), 2, 0);
  EXPECT_EQ(dropped_.load(), 1);
  // a second Make gets the next handle: the retry made none of its own
  const MadeHandle next = client_->Make(kCartPole, Options(), 1, 0);
  EXPECT_EQ(next.handle, made.handle + 1);
  client_->CloseHandle(made.handle);
  client_->CloseHandle(next.handle);
}

TEST_F(RetryTest, GivesUpAfterMaxTriesWithAClearError) {
  StartServer(v1::Request::kPing);
  ClientConfig config;
  config.timeout_s = 0.1;
  config.max_tries = 2;
  Client client(server_->endpoint(), config);
  client.Ping();  // the first drop is retried
  const auto start = std::chrono::steady_clock::now();
  drop_all_ = true;  // from now on every Ping reply is dropped
  try {
    client.Ping();
    FAIL() << "expected a timeout";
  } catch (const TimeoutError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("2 tries"), std::string::npos) << message;
    EXPECT_NE(message.find("0.1 s"), std::string::npos) << message;
  }
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_GE(elapsed, 0.19);
  EXPECT_LT(elapsed, 2.0);
}

}  // namespace
}  // namespace demogym
