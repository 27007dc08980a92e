// The server's front end over real sockets (docs/design.md §2, §11): a Server
// on tcp://127.0.0.1:* and raw DEALER/REQ sockets speaking demogym.v1;
// lifecycle, the poll loop, decoding and routing; a Server on inproc:// and a
// socket in its context; direct mode (no sockets) at the end.
#include "server/server.h"

#include <gtest/gtest.h>
#include <zmq.h>

#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/random.h"
#include "core/status.h"
#include "envs/common/registry.h"
#include "proto/demogym.pb.h"
#include "tests/server/server_fixture.h"

namespace demogym {
namespace server_test {
namespace {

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

// ---------------------------------------------------------------- routing

TEST_F(ServerTest, PipelinedRequestsOnOneHandleAreServedInOrder) {
  ServerConfig config;
  config.threads = 2;
  auto client = StartAndConnect(config);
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

TEST_F(ServerTest, OversizedMessageIsResourceExhausted) {
  ServerConfig config;
  config.max_message_bytes = 512;
  auto client = StartAndConnect(config);
  const uint64_t h = MakeResetHandle(client.get(), 1, 0);
  v1::Request big = Step(h, std::vector<double>(200, 0.0));
  big.set_request_id(31337);
  const v1::Reply reply = client->Call(big);
  ExpectError(reply, v1::Error::RESOURCE_EXHAUSTED, "--max-message-bytes");
  EXPECT_EQ(reply.request_id(), 31337u);
  const v1::Reply good = client->Call(Step(h, {0.0}));
  ExpectOk(good);
  EXPECT_EQ(good.step().infos(0).elapsed_steps(), 1u);
}

// ---------------------------------------------------------------- inproc

TEST(ServerInprocTest, ServesASocketMadeInItsContext) {
  // the in-process embedded server's way in (server/embedded.h): a message
  // of an inproc:// connection has no fd, and the front end serves it
  ServerConfig config;
  config.bind = "inproc://demogym-test";
  config.threads = 2;
  config.log = false;
  Server server(config, BuiltinEnvs());
  server.Start();
  EXPECT_EQ(server.endpoint(), "inproc://demogym-test");
  // libzmq's own API: cppzmq makes sockets only in a context_t of its own.
  // Closed before the server goes, also when an assertion returns early
  // (the context's end waits for its sockets).
  const std::unique_ptr<void, int (*)(void*)> owned(zmq_socket(server.zmq_context(), ZMQ_DEALER),
                                                    zmq_close);
  void* socket = owned.get();
  ASSERT_NE(socket, nullptr);
  const int linger = 0;
  zmq_setsockopt(socket, ZMQ_LINGER, &linger, sizeof(linger));
  ASSERT_EQ(zmq_connect(socket, "inproc://demogym-test"), 0);
  const auto call = [&](v1::Request request, uint64_t id) {
    request.set_request_id(id);
    const std::string bytes = request.SerializeAsString();
    EXPECT_EQ(zmq_send(socket, bytes.data(), bytes.size(), 0), static_cast<int>(bytes.size()));
    zmq_pollitem_t item = {socket, 0, ZMQ_POLLIN, 0};
    v1::Reply reply;
    if (zmq_poll(&item, 1, 10000) != 1) {
      ADD_FAILURE() << "no reply over inproc within 10 s";
      return reply;
    }
    zmq_msg_t message;
    zmq_msg_init(&message);
    EXPECT_GE(zmq_msg_recv(&message, socket, 0), 0);
    EXPECT_TRUE(
        reply.ParseFromArray(zmq_msg_data(&message), static_cast<int>(zmq_msg_size(&message))));
    zmq_msg_close(&message);
    EXPECT_EQ(reply.request_id(), id);
    return reply;
  };
  EXPECT_EQ(call(Ping(), 1).pong().protocol_version(), 1u);
  const v1::Reply made = call(Make(kEnv, 3, 7), 2);
  ASSERT_EQ(made.error().code(), v1::Error::OK) << made.error().message();
  EXPECT_EQ(call(Reset(made.make().handle()), 3).reset().obs_size(), 12);
  const v1::Reply stepped = call(Step(made.make().handle(), {1.0, 0.0, -1.0}), 4);
  ASSERT_EQ(stepped.error().code(), v1::Error::OK) << stepped.error().message();
  EXPECT_EQ(stepped.step().infos(2).elapsed_steps(), 1u);
}

// ---------------------------------------------------------------- direct mode

TEST(ServerDirectTest, HandleDirectAnswersOnTheCallingThread) {
  // the fuzz target's way in: the same decode, dispatch and reply path
  ServerConfig config;
  config.log = false;
  Server server(config, BuiltinEnvs());
  EXPECT_THROW(server.HandleDirect("c", Ping().SerializeAsString()), Error) << "before StartDirect";
  server.StartDirect();
  EXPECT_THROW(server.Start(), Error) << "already started";
  const auto call = [&](v1::Request request) {
    const std::vector<std::string> replies = server.HandleDirect("c", request.SerializeAsString());
    EXPECT_EQ(replies.size(), 1u);
    v1::Reply reply;
    EXPECT_TRUE(!replies.empty() && reply.ParseFromString(replies.back()));
    EXPECT_EQ(reply.request_id(), request.request_id());
    return reply;
  };
  v1::Request ping = Ping();
  ping.set_request_id(3);
  EXPECT_TRUE(call(ping).has_pong());
  v1::Request make = Make(kEnv, 3, 0);
  make.set_request_id(4);
  const v1::Reply made = call(make);
  ASSERT_EQ(made.error().code(), v1::Error::OK) << made.error().message();
  EXPECT_EQ(made.make().num_envs(), 3u);
  v1::Request reset = Reset(made.make().handle());
  reset.set_request_id(5);
  EXPECT_EQ(call(reset).reset().obs_size(), 12);
  // a retry is answered from the cache, and garbage gets an error reply
  EXPECT_EQ(call(make).make().handle(), made.make().handle());
  const std::vector<std::string> garbage = server.HandleDirect("c", "\xff\xff");
  ASSERT_EQ(garbage.size(), 1u);
  v1::Reply error;
  ASSERT_TRUE(error.ParseFromString(garbage[0]));
  EXPECT_EQ(error.error().code(), v1::Error::INVALID_ARGUMENT);
}

}  // namespace
}  // namespace server_test
}  // namespace demogym
