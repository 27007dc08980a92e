// Client, RemoteEnv and RemoteVectorEnv against a real server on
// tcp://127.0.0.1:* in the test process.
#include "clients/cpp/client.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "core/status.h"
#include "envs/common/registry.h"
#include "server/server.h"
#include "tests/clients/loopback_server.h"

namespace demogym {
namespace {

constexpr char kCartPole[] = "CartPoleSwingUp-v0";
constexpr char kCartPoleHome[] = "CartPoleSwingUpHome-v0";

class ClientTest : public ::testing::Test {
 protected:
  void SetUp() override {
    server_ = StartLoopbackServer();
    ClientConfig client_config;
    client_config.timeout_s = 10.0;
    client_ = std::make_unique<Client>(server_->endpoint(), client_config);
  }
  void TearDown() override {
    client_.reset();
    server_->Stop();
  }

  std::unique_ptr<Server> server_;
  std::unique_ptr<Client> client_;
};

// Expects `body` to throw demogym::Error with `code`.
template <typename Body>
void ExpectErrorCode(ErrorCode code, Body body) {
  try {
    body();
    ADD_FAILURE() << "expected " << ErrorCodeName(code) << ", nothing thrown";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), code) << ErrorCodeName(e.code()) << ": " << e.what();
    EXPECT_FALSE(std::string(e.what()).empty());
  }
}

TEST_F(ClientTest, PingAndListEnvs) {
  EXPECT_EQ(client_->Ping().rfind("demogym-server", 0), 0u);

  const EnvList list = client_->ListEnvs();
  const EnvSpec* cartpole = nullptr;
  bool has_home = false;
  for (const EnvSpec& spec : list.envs) {
    if (spec.id == kCartPole) cartpole = &spec;
    has_home = has_home || spec.id == kCartPoleHome;
  }
  ASSERT_NE(cartpole, nullptr);
  EXPECT_TRUE(has_home);
  EXPECT_EQ(cartpole->observation_space.dim(), 4);
  EXPECT_EQ(cartpole->action_space.dim(), 1);
  EXPECT_EQ(cartpole->state_dim, 4);
  EXPECT_DOUBLE_EQ(cartpole->dt, 0.01);
  EXPECT_DOUBLE_EQ(cartpole->action_space.low[0], -20.0);
  EXPECT_DOUBLE_EQ(cartpole->action_space.high[0], 20.0);
  EXPECT_GT(cartpole->max_episode_steps, 0);
  EXPECT_FALSE(cartpole->options.empty());
  EXPECT_GT(list.limits.max_batch(), 0u);
  EXPECT_GT(list.limits.max_message_bytes(), 0u);
}

TEST_F(ClientTest, RemoteEnvMakeResetStepClose) {
  RemoteEnv env(client_.get(), kCartPole);
  EXPECT_EQ(env.spec().id, kCartPole);
  EXPECT_EQ(env.obs_dim(), 4);
  EXPECT_EQ(env.act_dim(), 1);

  Eigen::VectorXd start(4);
  start << 0.0, 0.0, 3.0, 0.0;
  const RemoteEnv::ResetResult reset = env.Reset(3, start);
  ASSERT_EQ(reset.obs.size(), 4);
  ASSERT_EQ(reset.info.state.size(), 4);
  EXPECT_EQ(reset.info.state, start);  // the true state is the given one
  EXPECT_EQ(reset.info.episode_seed, 3u);

  const RemoteEnv::StepResult step = env.Step(Eigen::VectorXd::Zero(1));
  ASSERT_EQ(step.obs.size(), 4);
  EXPECT_TRUE(std::isfinite(step.reward));
  EXPECT_FALSE(step.terminated);
  EXPECT_FALSE(step.truncated);
  EXPECT_EQ(step.info.elapsed_steps, 1);

  // the same seed gives the same episode
  const RemoteEnv::ResetResult again = env.Reset(3, start);
  EXPECT_EQ(again.obs, reset.obs);
  EXPECT_EQ(env.Step(Eigen::VectorXd::Zero(1)).obs, step.obs);

  // a closed handle is gone on the server
  env.Close();
  env.Close();  // idempotent
  ExpectErrorCode(ErrorCode::kNotFound, [&] { env.Step(Eigen::VectorXd::Zero(1)); });
}

TEST_F(ClientTest, VectorEnvMatchesSingleEnvs) {
  // env i of the vector handle starts its stream at seed + i; its twin is
  // a single env with that seed
  constexpr int kNumEnvs = 3;
  constexpr uint64_t kSeed = 10;
  RemoteVectorEnv vector(client_.get(), kCartPole, kNumEnvs, Options(), kSeed);
  ASSERT_EQ(vector.num_envs(), kNumEnvs);
  std::vector<std::unique_ptr<RemoteEnv>> singles;
  for (int i = 0; i < kNumEnvs; ++i) {
    singles.push_back(std::make_unique<RemoteEnv>(client_.get(), kCartPole, Options(), kSeed + i));
  }

  const RemoteVectorEnv::ResetResult reset = vector.Reset({kSeed});
  ASSERT_EQ(reset.obs.rows(), kNumEnvs);
  ASSERT_EQ(reset.obs.cols(), 4);
  for (int i = 0; i < kNumEnvs; ++i) {
    const RemoteEnv::ResetResult single = singles[i]->Reset(kSeed + i);
    EXPECT_EQ(Eigen::VectorXd(reset.obs.row(i).transpose()), single.obs) << i;
    EXPECT_EQ(reset.infos[i].episode_seed, kSeed + i);
  }

  // different actions per env, one Step message per vector step
  for (int t = 0; t < 25; ++t) {
    Eigen::MatrixXd actions(kNumEnvs, 1);
    for (int i = 0; i < kNumEnvs; ++i) actions(i, 0) = 5.0 * (i - 1) + 0.3 * t;
    const RemoteVectorEnv::StepResult step = vector.Step(actions);
    ASSERT_EQ(step.obs.rows(), kNumEnvs);
    ASSERT_EQ(step.rewards.size(), kNumEnvs);
    for (int i = 0; i < kNumEnvs; ++i) {
      const RemoteEnv::StepResult single = singles[i]->Step(actions.row(i).transpose());
      EXPECT_EQ(Eigen::VectorXd(step.obs.row(i).transpose()), single.obs)
          << "env " << i << " step " << t;
      EXPECT_EQ(step.rewards[i], single.reward);
      EXPECT_EQ(step.terminated[i], single.terminated);
      EXPECT_EQ(step.truncated[i], single.truncated);
      EXPECT_EQ(step.infos[i].state, single.info.state);
    }
  }
}

TEST_F(ClientTest, VectorEnvAutoresetsInNextStepMode) {
  Options options;
  options["max_episode_steps"] = 3.0;
  RemoteVectorEnv vector(client_.get(), kCartPole, 2, options, 0);
  vector.Reset({0});
  const Eigen::MatrixXd actions = Eigen::MatrixXd::Zero(2, 1);

  // steps 1..3: the third one truncates every env
  for (int t = 1; t <= 3; ++t) {
    const RemoteVectorEnv::StepResult step = vector.Step(actions);
    for (int i = 0; i < 2; ++i) {
      EXPECT_FALSE(step.infos[i].autoreset);
      EXPECT_FALSE(step.terminated[i]);
      EXPECT_EQ(step.truncated[i], t == 3) << "step " << t;
      EXPECT_EQ(step.infos[i].elapsed_steps, t);
    }
  }
  // the next step resets (its action is ignored), the one after steps again
  const RemoteVectorEnv::StepResult reset = vector.Step(actions);
  for (int i = 0; i < 2; ++i) {
    EXPECT_TRUE(reset.infos[i].autoreset);
    EXPECT_FALSE(reset.terminated[i]);
    EXPECT_FALSE(reset.truncated[i]);
    EXPECT_EQ(reset.rewards[i], 0.0);
    EXPECT_EQ(reset.infos[i].elapsed_steps, 0);
  }
  const RemoteVectorEnv::StepResult next = vector.Step(actions);
  for (int i = 0; i < 2; ++i) {
    EXPECT_FALSE(next.infos[i].autoreset);
    EXPECT_FALSE(next.truncated[i]);
    EXPECT_EQ(next.infos[i].elapsed_steps, 1);
  }
}

TEST_F(ClientTest, ServerErrorsCarryTheirCode) {
  ExpectErrorCode(ErrorCode::kNotFound, [&] { RemoteEnv env(client_.get(), "NoSuchEnv-v0"); });

  RemoteEnv env(client_.get(), kCartPole);
  ExpectErrorCode(ErrorCode::kFailedPrecondition, [&] { env.Step(Eigen::VectorXd::Zero(1)); });
  env.Reset(1);
  ExpectErrorCode(ErrorCode::kInvalidArgument, [&] { env.Step(Eigen::VectorXd::Zero(2)); });
  Eigen::VectorXd nan_action(1);
  nan_action << std::nan("");
  ExpectErrorCode(ErrorCode::kInvalidArgument, [&] { env.Step(nan_action); });
  // the env is unchanged and still usable
  EXPECT_EQ(env.Step(Eigen::VectorXd::Zero(1)).info.elapsed_steps, 1);

  RemoteVectorEnv vector(client_.get(), kCartPole, 2);
  vector.Reset({0});
  ExpectErrorCode(ErrorCode::kInvalidArgument, [&] { vector.Step(Eigen::MatrixXd::Zero(2, 3)); });
  ExpectErrorCode(ErrorCode::kInvalidArgument, [&] { vector.Step(Eigen::MatrixXd::Zero(3, 1)); });
}

TEST(ClientTimeoutTest, SilentEndpointTimesOutWithClearError) {
  // a ROUTER that receives but never answers
  zmq::context_t context(1);
  zmq::socket_t router(context, zmq::socket_type::router);
  router.set(zmq::sockopt::linger, 0);
  router.bind("tcp://127.0.0.1:*");
  const std::string endpoint = router.get(zmq::sockopt::last_endpoint);

  ClientConfig config;
  config.timeout_s = 0.2;
  Client client(endpoint, config);
  const auto start = std::chrono::steady_clock::now();
  try {
    client.Ping();
    FAIL() << "expected a timeout";
  } catch (const TimeoutError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(endpoint), std::string::npos) << message;
    EXPECT_NE(message.find("0.2 s"), std::string::npos) << message;
    EXPECT_NE(message.find("is demogym-server running?"), std::string::npos) << message;
  }
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_GE(elapsed, 0.19);
  EXPECT_LT(elapsed, 2.0);
}

// Endpoints are checked when the client is made (core/endpoint.h): a host
// that does not resolve (the reserved .invalid domain never does) or a
// missing transport is an InvalidArgument at once, not a timeout that asks
// whether the server runs.
TEST(ClientEndpointTest, UnresolvableHostAndMissingTransportAreNamedAtOnce) {
  ClientConfig config;
  config.timeout_s = 5.0;
  const auto start = std::chrono::steady_clock::now();
  struct Case {
    std::string endpoints, message;
  };
  for (const Case& c : std::vector<Case>{
           {"tcp://no-such-host.invalid:5555",
            "endpoint 'tcp://no-such-host.invalid:5555': the host 'no-such-host.invalid' does "
            "not resolve"},
           {"127.0.0.1:5602",
            "endpoint '127.0.0.1:5602' has no transport: use tcp://127.0.0.1:5602"},
           {"tcp://127.0.0.1:5602,tcp://no-such-host.invalid:5555",
            "the host 'no-such-host.invalid' does not resolve"},
           {"tcp://*:5555", "'*' (every interface) is for binding"}}) {
    try {
      Client client(c.endpoints, config);
      ADD_FAILURE() << c.endpoints << " was accepted";
    } catch (const TimeoutError& e) {
      ADD_FAILURE() << "a timeout: " << e.what();
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument) << e.what();
      EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).find("running"), std::string::npos) << e.what();
    }
  }
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 5.0)
      << "no try was made";
  // a host name that resolves is accepted
  Client named("tcp://localhost:5602", config);
  EXPECT_EQ(named.num_endpoints(), 1);
}

TEST(ClientTimeoutTest, LateReplyOfATimedOutCallIsDropped) {
  // a peer that answers the first request late and the second at once
  zmq::context_t context(1);
  zmq::socket_t router(context, zmq::socket_type::router);
  router.set(zmq::sockopt::linger, 0);
  router.bind("tcp://127.0.0.1:*");
  const std::string endpoint = router.get(zmq::sockopt::last_endpoint);
  std::thread peer([&router] {
    for (int n = 0; n < 2; ++n) {
      std::vector<zmq::message_t> frames;
      if (!zmq::recv_multipart(router, std::back_inserter(frames))) return;
      v1::Request request;
      request.ParseFromArray(frames.back().data(), static_cast<int>(frames.back().size()));
      if (n == 0) std::this_thread::sleep_for(std::chrono::milliseconds(400));
      v1::Reply reply;
      reply.set_request_id(request.request_id());
      reply.mutable_pong()->set_server(n == 0 ? "late" : "on time");
      const std::string bytes = reply.SerializeAsString();
      router.send(frames.front(), zmq::send_flags::sndmore);
      router.send(zmq::buffer(bytes), zmq::send_flags::none);
    }
  });

  ClientConfig config;
  config.timeout_s = 0.1;
  config.max_tries = 1;  // no retry: the second request is a new one
  Client client(endpoint, config);
  EXPECT_THROW(client.Ping(), TimeoutError);
  // the late reply to the first Ping arrives while we wait for the second
  v1::Request request;
  request.mutable_ping();
  const v1::Reply reply = client.Call(request, 2.0);
  EXPECT_EQ(reply.pong().server(), "on time");
  peer.join();
}

}  // namespace
}  // namespace demogym
