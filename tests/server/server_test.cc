// The server over real sockets: a Server on tcp://127.0.0.1:* and raw
// DEALER/REQ sockets speaking demogym.v1 (SPEC §2, §11).
#include "server/server.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#if defined(__SANITIZE_ADDRESS__)
#define DEMOGYM_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define DEMOGYM_TEST_ASAN 1
#endif
#endif
#ifdef DEMOGYM_TEST_ASAN
// from <sanitizer/allocator_interface.h>, which GCC does not install
extern "C" size_t __sanitizer_get_current_allocated_bytes(void);
#endif

#include "core/random.h"
#include "envs/common/registry.h"
#include "core/status.h"
#include "proto/demogym.pb.h"

namespace demogym {
namespace {

using std::chrono::milliseconds;

constexpr char kEnv[] = "CartPoleSwingUp-v0";
constexpr milliseconds kTimeout(5000);

std::vector<double> ToVector(const google::protobuf::RepeatedField<double>& field) {
  return std::vector<double>(field.begin(), field.end());
}

// A raw client: sends one Request per frame and waits for the Reply.
class TestClient {
 public:
  TestClient(zmq::context_t* context, const std::string& endpoint,
             zmq::socket_type type = zmq::socket_type::dealer)
      : socket_(*context, type) {
    socket_.set(zmq::sockopt::linger, 0);
    socket_.connect(endpoint);
  }

  void SendFrames(const std::vector<std::string>& frames) {
    for (size_t i = 0; i < frames.size(); ++i) {
      socket_.send(zmq::buffer(frames[i]),
                   i + 1 < frames.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
    }
  }

  void Send(v1::Request request) {
    if (request.request_id() == 0) request.set_request_id(next_id_++);
    SendFrames({request.SerializeAsString()});
  }

  // the next reply, or nothing after `timeout`
  std::optional<v1::Reply> Receive(milliseconds timeout = kTimeout) {
    std::vector<zmq::pollitem_t> items = {{socket_.handle(), 0, ZMQ_POLLIN, 0}};
    if (zmq::poll(items, timeout) == 0) return std::nullopt;
    std::vector<zmq::message_t> frames;
    if (!zmq::recv_multipart(socket_, std::back_inserter(frames))) return std::nullopt;
    EXPECT_EQ(frames.size(), 1u) << "a reply is one frame";
    v1::Reply reply;
    EXPECT_TRUE(reply.ParseFromArray(frames.back().data(), frames.back().size()));
    return reply;
  }

  // sends and waits; a missing reply fails the test (and never hangs it)
  v1::Reply Call(v1::Request request) {
    if (request.request_id() == 0) request.set_request_id(next_id_++);
    const uint64_t id = request.request_id();
    Send(request);
    std::optional<v1::Reply> reply = Receive();
    if (!reply) {
      ADD_FAILURE() << "no reply within " << kTimeout.count() << " ms";
      v1::Reply timeout;
      timeout.mutable_error()->set_code(v1::Error::INTERNAL);
      timeout.mutable_error()->set_message("test: no reply");
      return timeout;
    }
    EXPECT_EQ(reply->request_id(), id);
    return *reply;
  }

 private:
  zmq::socket_t socket_;
  uint64_t next_id_ = 1;
};

// ---------------------------------------------------------------- requests

v1::Request Ping() {
  v1::Request r;
  r.mutable_ping();
  return r;
}

v1::Request ListEnvs() {
  v1::Request r;
  r.mutable_list_envs();
  return r;
}

v1::Request Make(const std::string& env_id, uint32_t num_envs, uint64_t seed,
                 std::vector<std::pair<std::string, double>> options = {}) {
  v1::Request r;
  v1::Make* make = r.mutable_make();
  make->set_env_id(env_id);
  make->set_num_envs(num_envs);
  make->set_seed(seed);
  for (const auto& [name, value] : options) (*make->mutable_options())[name].set_number(value);
  return r;
}

v1::Request Reset(uint64_t handle, std::vector<uint64_t> seeds = {},
                  std::vector<std::vector<double>> states = {}) {
  v1::Request r;
  v1::Reset* reset = r.mutable_reset();
  reset->set_handle(handle);
  for (uint64_t seed : seeds) reset->add_seeds(seed);
  for (const auto& state : states) {
    v1::State* s = reset->add_initial_states();
    for (double v : state) s->add_values(v);
  }
  return r;
}

v1::Request Step(uint64_t handle, const std::vector<double>& actions) {
  v1::Request r;
  r.mutable_step()->set_handle(handle);
  for (double a : actions) r.mutable_step()->add_actions(a);
  return r;
}

v1::Request Close(uint64_t handle) {
  v1::Request r;
  r.mutable_close()->set_handle(handle);
  return r;
}

// ---------------------------------------------------------------- fixture

class ServerTest : public ::testing::Test {
 protected:
  void StartServer(ServerConfig config = ServerConfig()) {
    config.bind = "tcp://127.0.0.1:*";
    config.log = false;
    if (config.threads == 0) config.threads = 2;
    server_ = std::make_unique<Server>(config, BuiltinEnvs());
    server_->Start();
  }

  std::unique_ptr<TestClient> Connect(zmq::socket_type type = zmq::socket_type::dealer) {
    if (server_ == nullptr) StartServer();
    return std::make_unique<TestClient>(&context_, server_->endpoint(), type);
  }

  static void ExpectOk(const v1::Reply& reply) {
    EXPECT_EQ(reply.error().code(), v1::Error::OK) << reply.error().message();
  }

  static void ExpectError(const v1::Reply& reply, v1::Error::Code code,
                          const std::string& fragment = "") {
    EXPECT_EQ(reply.error().code(), code)
        << v1::Error::Code_Name(reply.error().code()) << ": " << reply.error().message();
    EXPECT_FALSE(reply.error().message().empty());
    EXPECT_EQ(reply.body_case(), v1::Reply::BODY_NOT_SET);
    if (!fragment.empty()) {
      EXPECT_NE(reply.error().message().find(fragment), std::string::npos)
          << "'" << fragment << "' not in: " << reply.error().message();
    }
  }

  // the server still answers
  static void ExpectServing(TestClient* client) {
    const v1::Reply reply = client->Call(Ping());
    ExpectOk(reply);
    EXPECT_TRUE(reply.has_pong());
  }

  uint64_t MakeHandle(TestClient* client, uint32_t num_envs, uint64_t seed,
                      std::vector<std::pair<std::string, double>> options = {}) {
    const v1::Reply reply = client->Call(Make(kEnv, num_envs, seed, std::move(options)));
    ExpectOk(reply);
    EXPECT_NE(reply.make().handle(), 0u);
    return reply.make().handle();
  }

  zmq::context_t context_;
  std::unique_ptr<Server> server_;
};

// ---------------------------------------------------------------- basics

TEST_F(ServerTest, PingAnswersPong) {
  auto client = Connect();
  v1::Request request = Ping();
  request.set_request_id(4242);
  const v1::Reply reply = client->Call(request);
  ExpectOk(reply);
  EXPECT_EQ(reply.request_id(), 4242u);
  EXPECT_EQ(reply.pong().server(), "demogym-server 0.1.0");
  EXPECT_EQ(reply.pong().protocol_version(), 1u);
}

TEST_F(ServerTest, ReqSocketGetsItsEnvelopeBack) {
  auto client = Connect(zmq::socket_type::req);
  ExpectServing(client.get());
  ExpectServing(client.get());
}

TEST_F(ServerTest, ListEnvsReportsSpecsAndLimits) {
  ServerConfig config;
  config.threads = 2;
  config.max_message_bytes = 123456;
  config.max_envs_per_client = 77;
  config.max_batch = 33;
  config.max_clients = 9;
  config.idle_expiry_s = 12.5;
  StartServer(config);
  auto client = Connect();
  const v1::Reply reply = client->Call(ListEnvs());
  ExpectOk(reply);
  std::vector<std::string> ids;
  for (const v1::EnvSpec& spec : reply.list_envs().envs()) ids.push_back(spec.id());
  EXPECT_NE(std::find(ids.begin(), ids.end(), "CartPoleSwingUp-v0"), ids.end());
  EXPECT_NE(std::find(ids.begin(), ids.end(), "CartPoleSwingUpHome-v0"), ids.end());
  for (const v1::EnvSpec& spec : reply.list_envs().envs()) {
    if (spec.id().rfind("CartPole", 0) != 0) continue;
    const v1::Space& obs = spec.observation_space();
    EXPECT_EQ(obs.type(), "Box");
    EXPECT_EQ(obs.dtype(), "float64");
    ASSERT_EQ(obs.shape_size(), 1);
    EXPECT_EQ(obs.shape(0), 4u);
    EXPECT_EQ(obs.low_size(), 4);
    EXPECT_EQ(obs.high_size(), 4);
    EXPECT_EQ(obs.names_size(), 4);
    EXPECT_EQ(obs.units_size(), 4);
    const v1::Space& act = spec.action_space();
    ASSERT_EQ(act.shape_size(), 1);
    EXPECT_EQ(act.shape(0), 1u);
    EXPECT_EQ(act.low(0), -20.0);
    EXPECT_EQ(act.high(0), 20.0);
    EXPECT_EQ(spec.dt(), 0.01);
    EXPECT_EQ(spec.state_dim(), 4u);
    EXPECT_GT(spec.max_episode_steps(), 0u);
    bool has_max_steps = false;
    for (const v1::OptionSpec& option : spec.options()) {
      has_max_steps |= option.name() == "max_episode_steps";
    }
    EXPECT_TRUE(has_max_steps);
  }
  const v1::Limits& limits = reply.list_envs().limits();
  EXPECT_EQ(limits.max_message_bytes(), 123456u);
  EXPECT_EQ(limits.max_envs_per_client(), 77u);
  EXPECT_EQ(limits.max_batch(), 33u);
  EXPECT_EQ(limits.max_clients(), 9u);
  EXPECT_EQ(limits.threads(), 2u);
  EXPECT_EQ(limits.idle_expiry_s(), 12.5);
}

TEST_F(ServerTest, StartFailsOnPortInUse) {
  StartServer();
  ServerConfig config;
  config.bind = server_->endpoint();
  config.log = false;
  Server second(config, BuiltinEnvs());
  EXPECT_THROW(second.Start(), Error);
}

TEST_F(ServerTest, StopIsIdempotentAndWaitReturns) {
  StartServer();
  std::thread waiter([this] { server_->Wait(); });
  server_->Stop();
  waiter.join();
  server_->Stop();
}

TEST_F(ServerTest, LogsNewClientsAndErrors) {
  ServerConfig config;
  config.bind = "tcp://127.0.0.1:*";
  config.threads = 1;
  Server server(config, BuiltinEnvs());  // config.log is on by default
  server.Start();
  TestClient client(&context_, server.endpoint());
  ::testing::internal::CaptureStderr();
  ExpectOk(client.Call(Ping()));
  ExpectError(client.Call(Step(99, {0.0})), v1::Error::NOT_FOUND);
  const std::string log = ::testing::internal::GetCapturedStderr();
  EXPECT_NE(log.find("new client "), std::string::npos) << log;
  EXPECT_NE(log.find("error NOT_FOUND on Step"), std::string::npos) << log;
  EXPECT_EQ(log.find("new client ", log.find("new client ") + 1), std::string::npos)
      << "one line per client: " << log;
}

// ---------------------------------------------------------------- lifecycle

TEST_F(ServerTest, SingleHandleMakeResetStepClose) {
  auto client = Connect();
  const v1::Reply made = client->Call(Make(kEnv, 0, 5));
  ExpectOk(made);
  const uint64_t handle = made.make().handle();
  EXPECT_NE(handle, 0u);
  EXPECT_EQ(made.make().num_envs(), 1u);
  EXPECT_EQ(made.make().spec().id(), kEnv);

  const v1::Reply reset = client->Call(Reset(handle, {7}));
  ExpectOk(reset);
  ASSERT_EQ(reset.reset().obs_size(), 4);
  ASSERT_EQ(reset.reset().infos_size(), 1);
  EXPECT_EQ(reset.reset().infos(0).episode_seed(), 7u);
  EXPECT_EQ(reset.reset().infos(0).state_size(), 4);

  for (int k = 1; k <= 3; ++k) {
    const v1::Reply step = client->Call(Step(handle, {1.0}));
    ExpectOk(step);
    ASSERT_EQ(step.step().obs_size(), 4);
    ASSERT_EQ(step.step().rewards_size(), 1);
    ASSERT_EQ(step.step().terminated_size(), 1);
    ASSERT_EQ(step.step().truncated_size(), 1);
    ASSERT_EQ(step.step().infos_size(), 1);
    EXPECT_EQ(step.step().infos(0).elapsed_steps(), static_cast<uint32_t>(k));
    EXPECT_EQ(step.step().infos(0).episode_seed(), 7u);
    EXPECT_FALSE(step.step().infos(0).autoreset());
    ASSERT_EQ(step.step().infos(0).applied_action_size(), 1);
    EXPECT_EQ(step.step().infos(0).applied_action(0), 1.0);
  }
  // an action outside the Box is clipped, not refused
  const v1::Reply clipped = client->Call(Step(handle, {100.0}));
  ExpectOk(clipped);
  EXPECT_TRUE(clipped.step().infos(0).action_clipped());
  EXPECT_EQ(clipped.step().infos(0).applied_action(0), 20.0);

  ExpectOk(client->Call(Close(handle)));
  ExpectError(client->Call(Step(handle, {1.0})), v1::Error::NOT_FOUND);
  ExpectError(client->Call(Close(handle)), v1::Error::NOT_FOUND);
}

TEST_F(ServerTest, HandlesAreUnique) {
  auto client = Connect();
  const uint64_t a = MakeHandle(client.get(), 1, 0);
  const uint64_t b = MakeHandle(client.get(), 3, 0);
  EXPECT_NE(a, b);
  ExpectOk(client->Call(Close(a)));
  const uint64_t c = MakeHandle(client.get(), 1, 0);
  EXPECT_NE(c, a);
  EXPECT_NE(c, b);
}

class ShardingTest : public ServerTest, public ::testing::WithParamInterface<int> {};

TEST_P(ShardingTest, VectorHandleMatchesSingleHandles) {
  // 5 envs sharded over the workers give the numbers of 5 separate handles
  ServerConfig config;
  config.threads = GetParam();
  StartServer(config);
  auto client = Connect();
  const std::vector<std::pair<std::string, double>> options = {{"sensor_noise_deg", 1.0},
                                                               {"actuator_noise_power", 0.1}};
  constexpr int kEnvs = 5;
  const v1::Reply made = client->Call(Make(kEnv, kEnvs, 100, options));
  ExpectOk(made);
  EXPECT_EQ(made.make().num_envs(), static_cast<uint32_t>(kEnvs));
  const uint64_t vec = made.make().handle();
  std::vector<uint64_t> singles;
  for (int i = 0; i < kEnvs; ++i) singles.push_back(MakeHandle(client.get(), 1, 100 + i, options));

  // reset without seeds: each env draws from its own seed stream
  const v1::Reply vec_reset = client->Call(Reset(vec));
  ExpectOk(vec_reset);
  ASSERT_EQ(vec_reset.reset().obs_size(), 4 * kEnvs);
  ASSERT_EQ(vec_reset.reset().infos_size(), kEnvs);
  for (int i = 0; i < kEnvs; ++i) {
    const v1::Reply single = client->Call(Reset(singles[i]));
    ExpectOk(single);
    EXPECT_EQ(std::vector<double>(vec_reset.reset().obs().begin() + 4 * i,
                                  vec_reset.reset().obs().begin() + 4 * i + 4),
              ToVector(single.reset().obs()))
        << "env " << i;
    EXPECT_EQ(vec_reset.reset().infos(i).episode_seed(), single.reset().infos(0).episode_seed());
    EXPECT_EQ(single.reset().infos(0).episode_seed(),
              Rng(100 + i, Stream::kEpisodeSeeds).NextU64());
  }

  for (int t = 0; t < 20; ++t) {
    std::vector<double> actions;
    for (int i = 0; i < kEnvs; ++i) actions.push_back(10.0 * std::sin(0.3 * t + i));
    const v1::Reply vec_step = client->Call(Step(vec, actions));
    ExpectOk(vec_step);
    ASSERT_EQ(vec_step.step().obs_size(), 4 * kEnvs);
    ASSERT_EQ(vec_step.step().rewards_size(), kEnvs);
    for (int i = 0; i < kEnvs; ++i) {
      const v1::Reply single = client->Call(Step(singles[i], {actions[i]}));
      ExpectOk(single);
      EXPECT_EQ(std::vector<double>(vec_step.step().obs().begin() + 4 * i,
                                    vec_step.step().obs().begin() + 4 * i + 4),
                ToVector(single.step().obs()))
          << "env " << i << " step " << t;
      EXPECT_EQ(vec_step.step().rewards(i), single.step().rewards(0));
      EXPECT_EQ(ToVector(vec_step.step().infos(i).state()),
                ToVector(single.step().infos(0).state()));
      EXPECT_EQ(ToVector(vec_step.step().infos(i).applied_action()),
                ToVector(single.step().infos(0).applied_action()));
    }
  }

  // one seed: env i gets seed + i, as a single handle reset with seed + i
  const v1::Reply seeded = client->Call(Reset(vec, {1000}));
  ExpectOk(seeded);
  for (int i = 0; i < kEnvs; ++i) {
    EXPECT_EQ(seeded.reset().infos(i).episode_seed(), 1000u + i);
    const v1::Reply single = client->Call(Reset(singles[i], {1000u + i}));
    EXPECT_EQ(std::vector<double>(seeded.reset().obs().begin() + 4 * i,
                                  seeded.reset().obs().begin() + 4 * i + 4),
              ToVector(single.reset().obs()));
  }
  // a seeded reset restarts the stream: the next unseeded reset is fixed
  const v1::Reply next = client->Call(Reset(vec));
  for (int i = 0; i < kEnvs; ++i) {
    EXPECT_EQ(next.reset().infos(i).episode_seed(), Rng(1000 + i, Stream::kEpisodeSeeds).NextU64());
  }
  // one seed per env
  const v1::Reply each = client->Call(Reset(vec, {9, 8, 7, 6, 5}));
  ExpectOk(each);
  for (int i = 0; i < kEnvs; ++i) EXPECT_EQ(each.reset().infos(i).episode_seed(), 9u - i);
}

// 1: all inline on the front end; 2: one worker thread; 3: uneven shards
INSTANTIATE_TEST_SUITE_P(Threads, ShardingTest, ::testing::Values(1, 2, 3));

TEST_F(ServerTest, SameSeedSameObservationsDifferentSeedDifferent) {
  auto client = Connect();
  const std::vector<std::pair<std::string, double>> noisy = {{"sensor_noise_deg", 1.0}};
  const uint64_t a = MakeHandle(client.get(), 1, 0, noisy);
  const uint64_t b = MakeHandle(client.get(), 1, 0, noisy);
  const uint64_t c = MakeHandle(client.get(), 1, 0, noisy);
  const v1::Reply ra = client->Call(Reset(a, {42}));
  const v1::Reply rb = client->Call(Reset(b, {42}));
  const v1::Reply rc = client->Call(Reset(c, {43}));
  ExpectOk(ra);
  ExpectOk(rc);
  EXPECT_EQ(ra.reset().obs().size(), 4);
  EXPECT_EQ(0, std::memcmp(ra.reset().obs().data(), rb.reset().obs().data(), 4 * sizeof(double)));
  EXPECT_NE(ToVector(ra.reset().obs()), ToVector(rc.reset().obs()));
  for (int t = 0; t < 10; ++t) {
    const v1::Reply sa = client->Call(Step(a, {5.0}));
    const v1::Reply sb = client->Call(Step(b, {5.0}));
    const v1::Reply sc = client->Call(Step(c, {5.0}));
    EXPECT_EQ(0, std::memcmp(sa.step().obs().data(), sb.step().obs().data(), 4 * sizeof(double)));
    EXPECT_NE(ToVector(sa.step().obs()), ToVector(sc.step().obs()));
  }
}

TEST_F(ServerTest, InitialStates) {
  auto client = Connect();
  const uint64_t single = MakeHandle(client.get(), 1, 0);
  const std::vector<double> start = {0.5, 0.0, 0.1, 0.0};
  const v1::Reply one = client->Call(Reset(single, {}, {start}));
  ExpectOk(one);
  EXPECT_EQ(ToVector(one.reset().infos(0).state()), start);
  EXPECT_EQ(ToVector(one.reset().obs()), start);  // no noise, theta in [0, 2 pi)

  const uint64_t vec = MakeHandle(client.get(), 3, 0);
  const v1::Reply all = client->Call(Reset(vec, {}, {start}));
  ExpectOk(all);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(ToVector(all.reset().infos(i).state()), start);
  const std::vector<std::vector<double>> starts = {{0, 0, 1, 0}, {0, 0, 2, 0}, {0, 0, 3, 0}};
  const v1::Reply each = client->Call(Reset(vec, {}, starts));
  ExpectOk(each);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(ToVector(each.reset().infos(i).state()), starts[i]);
}

TEST_F(ServerTest, VectorHandleAutoresetsOnTheNextStep) {
  // Gymnasium NEXT_STEP: the step after the end returns the reset
  auto client = Connect();
  const std::vector<std::pair<std::string, double>> options = {{"max_episode_steps", 3}};
  constexpr int kEnvs = 3;
  const uint64_t vec = MakeHandle(client.get(), kEnvs, 50, options);
  ExpectOk(client->Call(Reset(vec)));
  const std::vector<double> actions(kEnvs, 2.0);
  for (int t = 1; t <= 3; ++t) {
    const v1::Reply step = client->Call(Step(vec, actions));
    ExpectOk(step);
    for (int i = 0; i < kEnvs; ++i) {
      EXPECT_FALSE(step.step().terminated(i));
      EXPECT_EQ(step.step().truncated(i), t == 3);
      EXPECT_FALSE(step.step().infos(i).autoreset());
      EXPECT_EQ(step.step().infos(i).has_success(), t == 3);
    }
  }
  const v1::Reply reset_step = client->Call(Step(vec, actions));
  ExpectOk(reset_step);
  for (int i = 0; i < kEnvs; ++i) {
    const v1::Info& info = reset_step.step().infos(i);
    EXPECT_TRUE(info.autoreset());
    EXPECT_EQ(reset_step.step().rewards(i), 0.0);
    EXPECT_FALSE(reset_step.step().terminated(i));
    EXPECT_FALSE(reset_step.step().truncated(i));
    EXPECT_EQ(info.elapsed_steps(), 0u);
    // the second draw of the env's seed stream, as a twin reset twice
    Rng stream(50 + i, Stream::kEpisodeSeeds);
    stream.NextU64();
    EXPECT_EQ(info.episode_seed(), stream.NextU64());
    const uint64_t twin = MakeHandle(client.get(), 1, 50 + i, options);
    client->Call(Reset(twin));
    const v1::Reply twin_reset = client->Call(Reset(twin));
    EXPECT_EQ(std::vector<double>(reset_step.step().obs().begin() + 4 * i,
                                  reset_step.step().obs().begin() + 4 * i + 4),
              ToVector(twin_reset.reset().obs()));
  }
  const v1::Reply after = client->Call(Step(vec, actions));
  ExpectOk(after);
  for (int i = 0; i < kEnvs; ++i) {
    EXPECT_FALSE(after.step().infos(i).autoreset());
    EXPECT_EQ(after.step().infos(i).elapsed_steps(), 1u);
  }
}

TEST_F(ServerTest, SingleHandleRefusesStepAfterTheEnd) {
  auto client = Connect();
  const uint64_t h = MakeHandle(client.get(), 1, 0, {{"max_episode_steps", 2}});
  ExpectOk(client->Call(Reset(h)));
  ExpectOk(client->Call(Step(h, {0.0})));
  const v1::Reply last = client->Call(Step(h, {0.0}));
  ExpectOk(last);
  EXPECT_TRUE(last.step().truncated(0));
  ExpectError(client->Call(Step(h, {0.0})), v1::Error::FAILED_PRECONDITION, "call Reset");
  ExpectOk(client->Call(Reset(h)));
  ExpectOk(client->Call(Step(h, {0.0})));
}

TEST_F(ServerTest, PipelinedRequestsOnOneHandleAreServedInOrder) {
  ServerConfig config;
  config.threads = 2;
  StartServer(config);
  auto client = Connect();
  // a vector handle has a shard on the worker thread, so requests queue
  const uint64_t a = MakeHandle(client.get(), 4, 3);
  const uint64_t b = MakeHandle(client.get(), 4, 3);
  ExpectOk(client->Call(Reset(a, {1})));
  ExpectOk(client->Call(Reset(b, {1})));
  constexpr int kSteps = 8;
  for (int t = 0; t < kSteps; ++t) {
    v1::Request r = Step(a, std::vector<double>(4, t));
    r.set_request_id(1000 + t);
    client->Send(r);
  }
  std::vector<v1::Reply> replies;
  for (int t = 0; t < kSteps; ++t) {
    std::optional<v1::Reply> reply = client->Receive();
    ASSERT_TRUE(reply.has_value());
    ExpectOk(*reply);
    EXPECT_EQ(reply->request_id(), 1000u + t);
    replies.push_back(*reply);
  }
  for (int t = 0; t < kSteps; ++t) {
    const v1::Reply twin = client->Call(Step(b, std::vector<double>(4, t)));
    EXPECT_EQ(ToVector(replies[t].step().obs()), ToVector(twin.step().obs())) << "step " << t;
  }
}

TEST_F(ServerTest, IdleHandlesExpire) {
  ServerConfig config;
  config.idle_expiry_s = 0.2;
  StartServer(config);
  auto client = Connect();
  const uint64_t h = MakeHandle(client.get(), 2, 0);
  ExpectOk(client->Call(Reset(h)));
  std::this_thread::sleep_for(milliseconds(700));
  ExpectError(client->Call(Step(h, {0.0, 0.0})), v1::Error::NOT_FOUND, "expired");
  // the client can start again
  const uint64_t fresh = MakeHandle(client.get(), 2, 0);
  ExpectOk(client->Call(Reset(fresh)));
}

// ---------------------------------------------------------------- retries

TEST_F(ServerTest, DuplicateStepIsAnsweredFromTheCacheAndAppliedOnce) {
  auto client = Connect();
  const uint64_t h = MakeHandle(client.get(), 1, 5);
  ExpectOk(client->Call(Reset(h, {5})));
  v1::Request step = Step(h, {2.0});
  step.set_request_id(500);
  const v1::Reply first = client->Call(step);
  const v1::Reply again = client->Call(step);  // a Lazy Pirate retry
  ExpectOk(again);
  EXPECT_EQ(again.SerializeAsString(), first.SerializeAsString());
  EXPECT_EQ(again.step().infos(0).elapsed_steps(), 1u);
  const v1::Reply next = client->Call(Step(h, {2.0}));
  EXPECT_EQ(next.step().infos(0).elapsed_steps(), 2u) << "the duplicate stepped the env";
}

TEST_F(ServerTest, DuplicateMakeAndCloseAreAnsweredFromTheCache) {
  auto client = Connect();
  v1::Request make = Make(kEnv, 2, 0);
  make.set_request_id(600);
  const v1::Reply made = client->Call(make);
  ExpectOk(made);
  const v1::Reply again = client->Call(make);
  EXPECT_EQ(again.make().handle(), made.make().handle()) << "the duplicate made a handle";
  v1::Request close = Close(made.make().handle());
  close.set_request_id(601);
  ExpectOk(client->Call(close));
  ExpectOk(client->Call(close));  // not NOT_FOUND: the same CloseReply
  // a new Close (new id) of the closed handle is NOT_FOUND
  ExpectError(client->Call(Close(made.make().handle())), v1::Error::NOT_FOUND);
}

TEST_F(ServerTest, DuplicateErrorIsAnsweredTheSame) {
  auto client = Connect();
  const uint64_t h = MakeHandle(client.get(), 1, 0);
  v1::Request step = Step(h, {0.0});
  step.set_request_id(700);
  ExpectError(client->Call(step), v1::Error::FAILED_PRECONDITION, "Reset");
  ExpectError(client->Call(step), v1::Error::FAILED_PRECONDITION, "Reset");
}

// ---------------------------------------------------------------- bad input

TEST_F(ServerTest, GarbageBytesAreInvalidArgument) {
  auto client = Connect();
  client->SendFrames({std::string("\xff\xff\xff\xff\x0f garbage", 13)});
  std::optional<v1::Reply> reply = client->Receive();
  ASSERT_TRUE(reply.has_value());
  EXPECT_EQ(reply->request_id(), 0u);
  ExpectError(*reply, v1::Error::INVALID_ARGUMENT, "could not decode a demogym.v1.Request");
  // random bytes: refused one way or another, never fatal
  Rng rng(1);
  for (int k = 0; k < 20; ++k) {
    std::string bytes(1 + rng.NextU64() % 200, '\0');
    for (char& c : bytes) c = static_cast<char>(rng.NextU64());
    client->SendFrames({bytes});
    reply = client->Receive();
    ASSERT_TRUE(reply.has_value());
    EXPECT_EQ(reply->error().code(), v1::Error::INVALID_ARGUMENT) << reply->error().message();
  }
  ExpectServing(client.get());
}

TEST_F(ServerTest, TruncatedMessageIsInvalidArgument) {
  auto client = Connect();
  v1::Request request = Make(kEnv, 4, 1, {{"sensor_noise_deg", 1.0}});
  request.set_request_id(77);
  const std::string bytes = request.SerializeAsString();
  client->SendFrames({bytes.substr(0, bytes.size() / 2)});
  std::optional<v1::Reply> reply = client->Receive();
  ASSERT_TRUE(reply.has_value());
  EXPECT_EQ(reply->request_id(), 0u);
  ExpectError(*reply, v1::Error::INVALID_ARGUMENT, "could not decode");
  ExpectServing(client.get());
}

TEST_F(ServerTest, EmptyAndExtraFramesAreInvalidArgument) {
  auto client = Connect();
  client->SendFrames({""});
  std::optional<v1::Reply> reply = client->Receive();
  ASSERT_TRUE(reply.has_value());
  ExpectError(*reply, v1::Error::INVALID_ARGUMENT);
  client->SendFrames({Ping().SerializeAsString(), Ping().SerializeAsString()});
  reply = client->Receive();
  ASSERT_TRUE(reply.has_value());
  ExpectError(*reply, v1::Error::INVALID_ARGUMENT, "one frame");
  ExpectServing(client.get());
}

TEST_F(ServerTest, RequestWithoutBodyIsInvalidArgument) {
  auto client = Connect();
  v1::Request request;
  request.set_request_id(5);
  ExpectError(client->Call(request), v1::Error::INVALID_ARGUMENT, "no body");
  ExpectServing(client.get());
}

TEST_F(ServerTest, UnknownEnvIsNotFound) {
  auto client = Connect();
  ExpectError(client->Call(Make("NoSuchEnv-v0", 1, 0)), v1::Error::NOT_FOUND, "CartPoleSwingUp-v0");
  ExpectServing(client.get());
}

TEST_F(ServerTest, BadOptionIsInvalidArgument) {
  auto client = Connect();
  ExpectError(client->Call(Make(kEnv, 2, 0, {{"no_such_option", 1.0}})),
              v1::Error::INVALID_ARGUMENT, "no_such_option");
  v1::Request unset = Make(kEnv, 1, 0);
  (*unset.mutable_make()->mutable_options())["sensor_noise_deg"];
  ExpectError(client->Call(unset), v1::Error::INVALID_ARGUMENT, "sensor_noise_deg");
  ExpectOk(client->Call(Make(kEnv, 1, 0)));
}

TEST_F(ServerTest, UnknownHandleIsNotFound) {
  auto client = Connect();
  ExpectError(client->Call(Step(987654, {0.0})), v1::Error::NOT_FOUND, "987654");
  ExpectError(client->Call(Reset(987654)), v1::Error::NOT_FOUND);
  ExpectError(client->Call(Close(987654)), v1::Error::NOT_FOUND);
  ExpectServing(client.get());
}

TEST_F(ServerTest, AnotherClientsHandleIsNotFound) {
  auto owner = Connect();
  auto other = Connect();
  const uint64_t h = MakeHandle(owner.get(), 1, 0);
  ExpectOk(owner->Call(Reset(h, {1})));
  ExpectError(other->Call(Step(h, {0.0})), v1::Error::NOT_FOUND, "not one of yours");
  ExpectError(other->Call(Reset(h)), v1::Error::NOT_FOUND, "not one of yours");
  ExpectError(other->Call(Close(h)), v1::Error::NOT_FOUND, "not one of yours");
  // untouched for its owner
  const v1::Reply step = owner->Call(Step(h, {0.0}));
  ExpectOk(step);
  EXPECT_EQ(step.step().infos(0).elapsed_steps(), 1u);
  ExpectServing(other.get());
}

TEST_F(ServerTest, NonFiniteActionsAreRefusedWithoutChangingState) {
  ServerConfig config;
  config.threads = 2;
  StartServer(config);
  auto client = Connect();
  const std::vector<std::pair<std::string, double>> noisy = {{"sensor_noise_deg", 1.0}};
  const uint64_t h = MakeHandle(client.get(), 3, 9, noisy);
  const uint64_t twin = MakeHandle(client.get(), 3, 9, noisy);
  ExpectOk(client->Call(Reset(h, {4})));
  ExpectOk(client->Call(Reset(twin, {4})));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  ExpectError(client->Call(Step(h, {1.0, 1.0, nan})), v1::Error::INVALID_ARGUMENT,
              "env 2, component 0");
  ExpectError(client->Call(Step(h, {inf, 1.0, 1.0})), v1::Error::INVALID_ARGUMENT, "infinite");
  ExpectError(client->Call(Step(h, {1.0, -inf, 1.0})), v1::Error::INVALID_ARGUMENT, "env 1");
  const v1::Reply good = client->Call(Step(h, {1.0, 1.0, 1.0}));
  const v1::Reply reference = client->Call(Step(twin, {1.0, 1.0, 1.0}));
  ExpectOk(good);
  EXPECT_EQ(ToVector(good.step().obs()), ToVector(reference.step().obs()));
  for (int i = 0; i < 3; ++i) EXPECT_EQ(good.step().infos(i).elapsed_steps(), 1u);
}

TEST_F(ServerTest, WrongActionLengthIsInvalidArgument) {
  auto client = Connect();
  const uint64_t h = MakeHandle(client.get(), 2, 0);
  ExpectOk(client->Call(Reset(h)));
  ExpectError(client->Call(Step(h, {1.0})), v1::Error::INVALID_ARGUMENT, "got 1");
  ExpectError(client->Call(Step(h, {1.0, 2.0, 3.0})), v1::Error::INVALID_ARGUMENT, "= 2");
  ExpectError(client->Call(Step(h, {})), v1::Error::INVALID_ARGUMENT);
  const v1::Reply good = client->Call(Step(h, {1.0, 2.0}));
  ExpectOk(good);
  EXPECT_EQ(good.step().infos(0).elapsed_steps(), 1u);
}

TEST_F(ServerTest, StepBeforeResetIsFailedPrecondition) {
  auto client = Connect();
  const uint64_t h = MakeHandle(client.get(), 1, 0);
  ExpectError(client->Call(Step(h, {0.0})), v1::Error::FAILED_PRECONDITION, "call Reset first");
  ExpectOk(client->Call(Reset(h)));
  ExpectOk(client->Call(Step(h, {0.0})));
}

TEST_F(ServerTest, BadResetsAreInvalidArgument) {
  auto client = Connect();
  const uint64_t h = MakeHandle(client.get(), 3, 0);
  ExpectError(client->Call(Reset(h, {1, 2})), v1::Error::INVALID_ARGUMENT, "got 2");
  ExpectError(client->Call(Reset(h, {}, {{0, 0, 0}})), v1::Error::INVALID_ARGUMENT,
              "state_dim = 4");
  ExpectError(client->Call(Reset(h, {}, {{0, 0, 0, 0}, {0, 0, 0, 0}})),
              v1::Error::INVALID_ARGUMENT);
  ExpectError(client->Call(Reset(h, {}, {{0, 0, std::nan(""), 0}})), v1::Error::INVALID_ARGUMENT,
              "not finite");
  // none of them counted as a reset
  ExpectError(client->Call(Step(h, {0, 0, 0})), v1::Error::FAILED_PRECONDITION);
  ExpectOk(client->Call(Reset(h)));
}

TEST_F(ServerTest, BatchOverTheLimitIsResourceExhausted) {
  ServerConfig config;
  config.max_batch = 8;
  config.max_envs_per_client = 12;
  StartServer(config);
  auto client = Connect();
  ExpectError(client->Call(Make(kEnv, 9, 0)), v1::Error::RESOURCE_EXHAUSTED, "--max-batch");
  MakeHandle(client.get(), 8, 0);
  ExpectError(client->Call(Make(kEnv, 5, 0)), v1::Error::RESOURCE_EXHAUSTED,
              "--max-envs-per-client");
  MakeHandle(client.get(), 4, 0);
  ExpectServing(client.get());
}

TEST_F(ServerTest, EpisodesOverTheLimitAreResourceExhaustedNamingTheFlag) {
  ServerConfig config;
  config.max_episodes = 3;
  StartServer(config);
  auto client = Connect();
  v1::Request demonstrate;
  v1::Demonstrate* d = demonstrate.mutable_demonstrate();
  d->set_env_id(kEnv);
  d->set_teacher_id("bangbang-pd");
  d->set_episodes(4);
  d->set_duration_s(0.1);
  ExpectError(client->Call(demonstrate), v1::Error::RESOURCE_EXHAUSTED, "--max-episodes");
  v1::Request evaluate;
  evaluate.mutable_evaluate()->set_env_id(kEnv);
  evaluate.mutable_evaluate()->set_teacher_id("bangbang-pd");
  evaluate.mutable_evaluate()->set_protocol("random:4,1");
  evaluate.mutable_evaluate()->set_duration_s(0.1);
  ExpectError(client->Call(evaluate), v1::Error::RESOURCE_EXHAUSTED, "--max-episodes");
  d->set_episodes(3);
  ExpectOk(client->Call(demonstrate));
}

TEST_F(ServerTest, OversizedMessageIsResourceExhausted) {
  ServerConfig config;
  config.max_message_bytes = 512;
  StartServer(config);
  auto client = Connect();
  const uint64_t h = MakeHandle(client.get(), 1, 0);
  ExpectOk(client->Call(Reset(h)));
  v1::Request big = Step(h, std::vector<double>(200, 0.0));
  big.set_request_id(31337);
  const v1::Reply reply = client->Call(big);
  ExpectError(reply, v1::Error::RESOURCE_EXHAUSTED, "--max-message-bytes");
  EXPECT_EQ(reply.request_id(), 31337u);
  const v1::Reply good = client->Call(Step(h, {0.0}));
  ExpectOk(good);
  EXPECT_EQ(good.step().infos(0).elapsed_steps(), 1u);
}

TEST_F(ServerTest, TooManyClientsIsResourceExhausted) {
  ServerConfig config;
  config.max_clients = 2;
  StartServer(config);
  auto first = Connect();
  auto second = Connect();
  auto third = Connect();
  const uint64_t h = MakeHandle(first.get(), 1, 0);
  MakeHandle(second.get(), 1, 0);
  ExpectError(third->Call(Make(kEnv, 1, 0)), v1::Error::RESOURCE_EXHAUSTED, "--max-clients");
  // stateless requests need no slot, and the others are unaffected
  ExpectServing(third.get());
  ExpectOk(first->Call(Reset(h)));
  // a slot frees up when a client closes its last handle
  ExpectOk(first->Call(Close(h)));
  MakeHandle(third.get(), 1, 0);
  ExpectError(first->Call(Make(kEnv, 1, 0)), v1::Error::RESOURCE_EXHAUSTED, "--max-clients");
}

// ---------------------------------------------------------------- expiry and memory

TEST_F(ServerTest, AnIdleHandleExpiresWhileItsClientUsesAnother) {
  ServerConfig config;
  config.idle_expiry_s = 0.3;
  StartServer(config);
  auto client = Connect();
  const uint64_t idle = MakeHandle(client.get(), 1, 0);
  const uint64_t busy = MakeHandle(client.get(), 1, 0);
  ExpectOk(client->Call(Reset(busy)));
  for (int i = 0; i < 12; ++i) {
    ExpectOk(client->Call(Step(busy, {0.0})));
    std::this_thread::sleep_for(milliseconds(70));
  }
  ExpectError(client->Call(Reset(idle)), v1::Error::NOT_FOUND, "expired after");
  ExpectError(client->Call(Reset(idle)), v1::Error::NOT_FOUND, "--idle-expiry-s");
  ExpectOk(client->Call(Step(busy, {0.0})));
}

TEST_F(ServerTest, ExpiredTombstonesAreBounded) {
  ServerConfig config;
  config.idle_expiry_s = 0.05;
  config.expired_tombstones = 2;
  StartServer(config);
  auto client = Connect();
  std::vector<uint64_t> ids;
  for (int i = 0; i < 3; ++i) ids.push_back(MakeHandle(client.get(), 1, 0));
  std::this_thread::sleep_for(milliseconds(400));
  // the oldest tombstone is gone; the two newest still say "expired"
  ExpectError(client->Call(Reset(ids[0])), v1::Error::NOT_FOUND, "never made or has been closed");
  ExpectError(client->Call(Reset(ids[1])), v1::Error::NOT_FOUND, "expired");
  ExpectError(client->Call(Reset(ids[2])), v1::Error::NOT_FOUND, "expired");
}

// Memory in use by this process [bytes]: the resident set size
// (/proc/self/statm), or under AddressSanitizer, whose quarantine keeps freed
// memory resident, the live heap bytes its allocator reports.
double ResidentBytes() {
#ifdef DEMOGYM_TEST_ASAN
  return static_cast<double>(__sanitizer_get_current_allocated_bytes());
#else
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (f == nullptr) return 0.0;
  long pages_total = 0;
  long pages_resident = 0;
  const int n = std::fscanf(f, "%ld %ld", &pages_total, &pages_resident);
  std::fclose(f);
  return n == 2 ? static_cast<double>(pages_resident) * sysconf(_SC_PAGESIZE) : 0.0;
#endif
}

// Memory stays flat across 10,000 Make/Close cycles: after a warm-up of
// 1,000 cycles (allocator pools, protobuf arenas) the memory in use may grow by at most
// 4 MiB, i.e. less than 420 bytes per cycle, while one leaked env would be
// tens of kilobytes per cycle.
TEST_F(ServerTest, MemoryStaysFlatAcrossMakeCloseCycles) {
  StartServer();
  auto client = Connect();
  const auto cycle = [&] {
    const v1::Reply made = client->Call(Make(kEnv, 2, 0));
    ASSERT_EQ(made.error().code(), v1::Error::OK) << made.error().message();
    const v1::Reply closed = client->Call(Close(made.make().handle()));
    ASSERT_EQ(closed.error().code(), v1::Error::OK) << closed.error().message();
  };
  for (int i = 0; i < 1000; ++i) cycle();
  const double before = ResidentBytes();
  for (int i = 0; i < 10000; ++i) cycle();
  const double after = ResidentBytes();
  ASSERT_GT(before, 0.0);
  std::printf("memory in use %.1f MiB before, %.1f MiB after 10000 make/close cycles (%+.1f KiB)\n",
              before / 1048576.0, after / 1048576.0, (after - before) / 1024.0);
  EXPECT_LT(after - before, 4.0 * 1048576.0);
  ExpectServing(client.get());
}

// Expired handles free their envs too: 20 rounds of 50 handles that expire.
TEST_F(ServerTest, MemoryStaysFlatAcrossExpiringHandles) {
  ServerConfig config;
  config.idle_expiry_s = 0.02;
  StartServer(config);
  auto client = Connect();
  double after_warm_up = 0.0;
  for (int round = 0; round < 20; ++round) {
    for (int i = 0; i < 50; ++i) MakeHandle(client.get(), 2, 0);
    std::this_thread::sleep_for(milliseconds(80));
    if (round == 4) after_warm_up = ResidentBytes();
  }
  const double after = ResidentBytes();
  std::printf("memory in use %.1f MiB after 5 rounds, %.1f MiB after 20 (%+.1f KiB)\n",
              after_warm_up / 1048576.0, after / 1048576.0, (after - after_warm_up) / 1024.0);
  EXPECT_LT(after - after_warm_up, 4.0 * 1048576.0);
}

}  // namespace
}  // namespace demogym
