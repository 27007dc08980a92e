// The wire readers of Step and Reset replies (clients/cpp/step_reply_reader.h) give
// what the Protobuf parser gives, for replies in the layout the server
// writes and in others a valid encoder may write (which fall back to the
// parser): directly, through RemoteVectorEnv/RemoteEnv against a fake
// server answering with those bytes, and against a real server.
#include "clients/cpp/step_reply_reader.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "clients/cpp/client.h"
#include "envs/common/registry.h"
#include "proto/message_conversion.h"
#include "tests/clients/loopback_server.h"

namespace demogym {
namespace {

constexpr char kCartPole[] = "CartPoleSwingUp-v0";
constexpr int kObsDim = 4;  // CartPoleSwingUp-v0's

// --------------------------------------------------- a small wire encoder

std::string Varint(uint64_t value) {
  std::string out;
  while (value >= 0x80) {
    out.push_back(static_cast<char>((value & 0x7F) | 0x80));
    value >>= 7;
  }
  out.push_back(static_cast<char>(value));
  return out;
}
std::string Key(int field, int wire_type) { return Varint(field << 3 | wire_type); }
std::string Field(int field, const std::string& bytes) {
  return Key(field, 2) + Varint(bytes.size()) + bytes;
}
std::string VarintField(int field, uint64_t value) { return Key(field, 0) + Varint(value); }
std::string Raw(double value) {
  std::string out(8, '\0');
  std::memcpy(&out[0], &value, 8);
  return out;
}
// Repeated doubles, packed or one fixed64 field each.
std::string Doubles(int field, const std::vector<double>& values, bool packed = true) {
  std::string out;
  for (double v : values) out += packed ? Raw(v) : Key(field, 1) + Raw(v);
  return packed ? Field(field, out) : out;
}
// Repeated bools, packed one byte each (or two bytes: a longer varint).
std::string Bools(int field, const std::vector<bool>& values, bool long_varints = false) {
  std::string out;
  for (bool v : values) out += long_varints ? std::string{char(0x80 | v), 0} : std::string(1, v);
  return Field(field, out);
}

// How a test encodes a reply.
struct Layout {
  bool reversed = false;        // every message's fields in reverse order
  bool unpacked = false;        // obs as one fixed64 field per value
  bool unpacked_state = false;  // Info.state likewise
  bool unknown_body = false;    // an unknown field in StepReply
  bool unknown_info = false;    // an unknown field in the first Info
  bool unknown_top = false;     // an unknown field in Reply
  bool long_bools = false;      // packed bools as two-byte varints
  bool twice = false;           // rewards in two packed runs
  bool no_infos = false;        // an older server's reply without infos
};

std::string Join(std::vector<std::string> parts, bool reversed) {
  std::string out;
  if (reversed) std::reverse(parts.begin(), parts.end());
  for (const std::string& part : parts) out += part;
  return out;
}

// Info i of a test batch: every field varies over the envs (seeds and
// steps past one varint byte, the optional arrays only on some envs).
std::string InfoBytes(int i, const Layout& layout) {
  std::vector<std::string> parts;
  if (i % 2) parts.push_back(VarintField(1, 1));
  if (i % 3 == 0) parts.push_back(VarintField(2, 1));
  if (i % 6 == 0) parts.push_back(VarintField(3, 1));
  if (i % 5 == 1) parts.push_back(VarintField(4, 1));
  parts.push_back(VarintField(5, (uint64_t{0xdead} << 40) + i));
  if (i > 0) parts.push_back(VarintField(6, 100 * i));
  parts.push_back(Doubles(7, {0.5 * i, -1.0, 1e-300, 3.0 + i}, !layout.unpacked_state));
  if (i % 4 == 2) parts.push_back(Doubles(8, {-0.25 * i}));
  if (i % 3 == 1) parts.push_back(Doubles(9, {1.5 * i}));
  if (layout.unknown_info && i == 0) parts.push_back(VarintField(77, 5));
  return Join(parts, layout.reversed);
}

// A StepReply (step) or ResetReply body of n envs.
std::string BodyBytes(int n, bool step, const Layout& layout) {
  std::vector<double> obs, rewards;
  std::vector<bool> terminated, truncated;
  for (int i = 0; i < n * kObsDim; ++i) obs.push_back(0.125 * i - 3.0);
  for (int i = 0; i < n; ++i) {
    rewards.push_back(-0.5 * i);
    terminated.push_back(i % 7 == 3);
    truncated.push_back(i % 5 == 4);
  }
  std::vector<std::string> parts = {Doubles(1, obs, !layout.unpacked)};
  if (step) {
    if (layout.twice) {
      parts.push_back(Doubles(2, std::vector<double>(rewards.begin(), rewards.begin() + n / 2)));
      parts.push_back(Doubles(2, std::vector<double>(rewards.begin() + n / 2, rewards.end())));
    } else {
      parts.push_back(Doubles(2, rewards));
    }
    parts.push_back(Bools(3, terminated, layout.long_bools));
    parts.push_back(Bools(4, truncated));
  }
  if (layout.unknown_body) parts.push_back(Field(9, "?"));
  if (!layout.no_infos) {
    for (int i = 0; i < n; ++i) parts.push_back(Field(step ? 5 : 2, InfoBytes(i, layout)));
  }
  return Join(parts, layout.reversed);
}

std::string ReplyBytes(uint64_t request_id, int n, bool step, const Layout& layout) {
  std::vector<std::string> parts = {VarintField(1, request_id),
                                    Field(step ? 14 : 13, BodyBytes(n, step, layout))};
  if (layout.unknown_top) parts.push_back(VarintField(40, 1));
  return Join(parts, layout.reversed);
}

// ------------------------------------------------------------ comparisons

void ExpectSameInfo(const StepInfo& a, const StepInfo& b, int i) {
  SCOPED_TRACE("env " + std::to_string(i));
  EXPECT_EQ(a.action_clipped, b.action_clipped);
  EXPECT_EQ(a.has_success, b.has_success);
  EXPECT_EQ(a.success, b.success);
  EXPECT_EQ(a.autoreset, b.autoreset);
  EXPECT_EQ(a.episode_seed, b.episode_seed);
  EXPECT_EQ(a.elapsed_steps, b.elapsed_steps);
  EXPECT_EQ(a.state, b.state);
  EXPECT_EQ(a.teacher_action, b.teacher_action);
  EXPECT_EQ(a.applied_action, b.applied_action);
}

std::vector<double> DoublesOf(const char* bytes, int count) {
  std::vector<double> out;
  for (int i = 0; i < count; ++i) out.push_back(DoubleAt(bytes + 8 * i));
  return out;
}
std::vector<bool> BoolsOf(const uint8_t* bytes, int count) {
  return std::vector<bool>(bytes, bytes + count);
}

// The wire readers on `bytes` (true when they took them) against the
// Protobuf parser; equal when they took them.
bool ReadAndCompare(const std::string& bytes) {
  v1::Reply parsed;
  EXPECT_TRUE(parsed.ParseFromString(bytes));
  WireReply wire;
  BatchArrays arrays;
  std::vector<StepInfo> infos;
  if (!ReadWireReply(bytes.data(), bytes.size(), &wire) || !ReadBatchBody(wire, &arrays, &infos)) {
    return false;
  }
  EXPECT_EQ(wire.request_id, parsed.request_id());
  EXPECT_EQ(wire.body, parsed.body_case());
  const bool step = parsed.has_step();
  const BatchArrays expected = step ? ArraysOf(parsed.step()) : ArraysOf(parsed.reset());
  EXPECT_EQ(DoublesOf(arrays.obs, arrays.num_obs), DoublesOf(expected.obs, expected.num_obs));
  EXPECT_EQ(DoublesOf(arrays.rewards, arrays.num_rewards),
            DoublesOf(expected.rewards, expected.num_rewards));
  EXPECT_EQ(BoolsOf(arrays.terminated, arrays.num_terminated),
            BoolsOf(expected.terminated, expected.num_terminated));
  EXPECT_EQ(BoolsOf(arrays.truncated, arrays.num_truncated),
            BoolsOf(expected.truncated, expected.num_truncated));
  const auto& wire_infos = step ? parsed.step().infos() : parsed.reset().infos();
  EXPECT_EQ(static_cast<int>(infos.size()), wire_infos.size());
  for (int i = 0; i < wire_infos.size() && i < static_cast<int>(infos.size()); ++i) {
    ExpectSameInfo(infos[i], InfoFromWire(wire_infos[i]), i);
  }
  return true;
}

TEST(StepReplyReaderTest, ReadsTheServersLayoutAndOtherFieldOrders) {
  for (bool step : {true, false}) {
    for (int n : {1, 3, 40}) {
      Layout layout;
      EXPECT_TRUE(ReadAndCompare(ReplyBytes(7, n, step, layout))) << n;
      layout.reversed = true;  // another field order at every level
      EXPECT_TRUE(ReadAndCompare(ReplyBytes(1ull << 60, n, step, layout))) << n;
      layout = Layout();
      layout.no_infos = true;
      EXPECT_TRUE(ReadAndCompare(ReplyBytes(8, n, step, layout))) << n;
    }
  }
  // the server's own encoder, a default (empty) message, a lone request_id
  v1::Reply reply;
  reply.set_request_id(3);
  v1::StepReply* body = reply.mutable_step();
  EXPECT_TRUE(ReadAndCompare(reply.SerializeAsString()));
  body->add_obs(1.0);
  body->add_rewards(2.0);
  body->add_terminated(true);
  body->add_truncated(false);
  StepInfo info;
  info.episode_seed = ~uint64_t{0};
  info.state = Eigen::VectorXd::Constant(3, -2.0);
  InfoToWire(info, body->add_infos());
  EXPECT_TRUE(ReadAndCompare(reply.SerializeAsString()));
  WireReply wire;
  EXPECT_FALSE(ReadWireReply("\x08\x01", 2, &wire));  // no body
}

TEST(StepReplyReaderTest, LeavesOtherEncodingsToProtobuf) {
  const auto with = [](void (*set)(Layout*)) {
    Layout layout;
    set(&layout);
    return ReplyBytes(9, 5, true, layout);
  };
  EXPECT_FALSE(ReadAndCompare(with([](Layout* l) { l->unpacked = true; })));
  EXPECT_FALSE(ReadAndCompare(with([](Layout* l) { l->unpacked_state = true; })));
  EXPECT_FALSE(ReadAndCompare(with([](Layout* l) { l->unknown_body = true; })));
  EXPECT_FALSE(ReadAndCompare(with([](Layout* l) { l->unknown_info = true; })));
  EXPECT_FALSE(ReadAndCompare(with([](Layout* l) { l->unknown_top = true; })));
  EXPECT_FALSE(ReadAndCompare(with([](Layout* l) { l->long_bools = true; })));
  EXPECT_FALSE(ReadAndCompare(with([](Layout* l) { l->twice = true; })));
  // an error reply, a Pong
  v1::Reply error;
  error.set_request_id(2);
  error.mutable_error()->set_code(v1::Error::NOT_FOUND);
  error.mutable_step();
  EXPECT_FALSE(ReadAndCompare(error.SerializeAsString()));
  v1::Reply pong;
  pong.mutable_pong()->set_server("x");
  WireReply wire;
  const std::string bytes = pong.SerializeAsString();
  EXPECT_FALSE(ReadWireReply(bytes.data(), bytes.size(), &wire));
  // truncated bytes: neither reader takes them
  const std::string good = ReplyBytes(9, 5, true, Layout());
  for (std::size_t cut : {std::size_t{1}, good.size() / 2, good.size() - 1}) {
    BatchArrays arrays;
    std::vector<StepInfo> infos;
    EXPECT_FALSE(ReadWireReply(good.data(), cut, &wire) && ReadBatchBody(wire, &arrays, &infos));
  }
}

// ------------------------------------------ through the client, fake server

// A ROUTER that answers Make and Close like a server and every Reset or
// Step with the frames `answer` returns for it.
class FakeServer {
 public:
  using Answer = std::function<std::vector<std::string>(const v1::Request&)>;
  explicit FakeServer(Answer answer) : router_(context_, zmq::socket_type::router) {
    answer_ = std::move(answer);
    router_.set(zmq::sockopt::linger, 0);
    router_.bind("tcp://127.0.0.1:*");
    endpoint_ = router_.get(zmq::sockopt::last_endpoint);
    thread_ = std::thread([this] { Run(); });
  }
  ~FakeServer() {
    stop_ = true;
    thread_.join();
  }
  const std::string& endpoint() const { return endpoint_; }

 private:
  void Run() {
    const std::unique_ptr<Env> env = BuiltinEnvs().Make(kCartPole, Options());
    while (!stop_) {
      std::vector<zmq::message_t> frames;
      zmq::pollitem_t items[] = {{router_.handle(), 0, ZMQ_POLLIN, 0}};
      zmq::poll(items, 1, std::chrono::milliseconds(20));
      if (!zmq::recv_multipart(router_, std::back_inserter(frames), zmq::recv_flags::dontwait)) {
        continue;
      }
      v1::Request request;
      request.ParseFromArray(frames.back().data(), static_cast<int>(frames.back().size()));
      std::vector<std::string> payloads;
      v1::Reply reply;
      reply.set_request_id(request.request_id());
      if (request.has_make()) {
        reply.mutable_make()->set_handle(1);
        reply.mutable_make()->set_num_envs(request.make().num_envs());
        EnvSpecToWire(env->spec(), reply.mutable_make()->mutable_spec());
        payloads.push_back(reply.SerializeAsString());
      } else if (request.has_close()) {
        reply.mutable_close();
        payloads.push_back(reply.SerializeAsString());
      } else {
        payloads = answer_(request);
      }
      for (const std::string& payload : payloads) {
        router_.send(zmq::buffer(frames[0].data(), frames[0].size()), zmq::send_flags::sndmore);
        router_.send(zmq::buffer(payload), zmq::send_flags::none);
      }
    }
  }

  zmq::context_t context_{1};
  zmq::socket_t router_;
  Answer answer_;
  std::string endpoint_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// What the client must return for `bytes`: their Protobuf reading.
RemoteVectorEnv::StepResult Expected(const std::string& bytes, int n) {
  v1::Reply reply;
  EXPECT_TRUE(reply.ParseFromString(bytes));
  const v1::StepReply& body = reply.step();
  RemoteVectorEnv::StepResult out;
  out.obs.resize(n, kObsDim);
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < kObsDim; ++c) out.obs(r, c) = body.obs(r * kObsDim + c);
  }
  out.rewards = Eigen::Map<const Eigen::VectorXd>(body.rewards().data(), n);
  out.terminated.assign(body.terminated().begin(), body.terminated().end());
  out.truncated.assign(body.truncated().begin(), body.truncated().end());
  for (const v1::Info& info : body.infos()) out.infos.push_back(InfoFromWire(info));
  out.infos.resize(n);
  return out;
}

void ExpectSameStep(const RemoteVectorEnv::StepResult& a, const RemoteVectorEnv::StepResult& b) {
  EXPECT_EQ(a.obs, b.obs);
  EXPECT_EQ(a.rewards, b.rewards);
  EXPECT_EQ(a.terminated, b.terminated);
  EXPECT_EQ(a.truncated, b.truncated);
  ASSERT_EQ(a.infos.size(), b.infos.size());
  for (std::size_t i = 0; i < a.infos.size(); ++i) ExpectSameInfo(a.infos[i], b.infos[i], i);
}

TEST(StepReplyReaderTest, ClientGivesTheParsersResultForEveryLayout) {
  constexpr int kEnvs = 6;
  std::vector<Layout> layouts(8);
  layouts[1].reversed = true;
  layouts[2].unpacked = true;
  layouts[3].unknown_info = true;
  layouts[4].unknown_top = true;
  layouts[5].no_infos = true;
  layouts[6].long_bools = true;
  layouts[7].twice = true;
  Layout layout;
  // every answer is preceded by a late reply to an earlier request id
  FakeServer server([&](const v1::Request& request) {
    const bool step = request.has_step();
    return std::vector<std::string>{ReplyBytes(request.request_id() - 1, kEnvs, step, Layout()),
                                    ReplyBytes(request.request_id(), kEnvs, step, layout)};
  });
  Client client(server.endpoint());
  RemoteVectorEnv envs(&client, kCartPole, kEnvs);
  const Eigen::MatrixXd actions = Eigen::MatrixXd::Zero(kEnvs, 1);
  for (std::size_t k = 0; k < layouts.size(); ++k) {
    SCOPED_TRACE("layout " + std::to_string(k));
    layout = layouts[k];
    ExpectSameStep(envs.Step(actions), Expected(ReplyBytes(1, kEnvs, true, layout), kEnvs));
    const RemoteVectorEnv::ResetResult reset = envs.Reset();
    const RemoteVectorEnv::StepResult expected =
        Expected(ReplyBytes(1, kEnvs, true, layout), kEnvs);
    EXPECT_EQ(reset.obs, expected.obs);
    for (int i = 0; i < kEnvs; ++i) ExpectSameInfo(reset.infos[i], expected.infos[i], i);
  }
}

TEST(StepReplyReaderTest, ClientErrorsAreTheSameOnBothPaths) {
  // wrong counts from the wire reader and from the parser; an error reply
  std::string next;
  FakeServer server([&](const v1::Request& request) {
    return std::vector<std::string>{VarintField(1, request.request_id()) + next};
  });
  Client client(server.endpoint());
  RemoteVectorEnv envs(&client, kCartPole, 3);
  RemoteEnv env(&client, kCartPole);
  const Eigen::MatrixXd actions = Eigen::MatrixXd::Zero(3, 1);
  for (bool unpacked : {false, true}) {
    Layout layout;
    layout.unpacked = unpacked;
    next = Field(14, BodyBytes(2, true, layout));
    EXPECT_THROW(
        {
          try {
            envs.Step(actions);
          } catch (const Error& e) {
            EXPECT_STREQ(e.what(), "the server sent a Step reply for 2 envs, expected 3");
            throw;
          }
        },
        Error);
    EXPECT_THROW(
        {
          try {
            env.Step(Eigen::VectorXd::Zero(1));
          } catch (const Error& e) {
            EXPECT_STREQ(e.what(),
                         "the server sent a Step reply for 2 envs to a single-env handle");
            throw;
          }
        },
        Error);
    next = Field(13, BodyBytes(2, false, layout));
    EXPECT_THROW(envs.Reset(), Error);
    next = Field(13, BodyBytes(3, false, layout));  // a Reset body for a Step
    EXPECT_THROW(envs.Step(actions), Error);
  }
  v1::Reply error;
  error.mutable_error()->set_code(v1::Error::FAILED_PRECONDITION);
  error.mutable_error()->set_message("reset first");
  next = error.SerializeAsString();
  try {
    envs.Step(actions);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kFailedPrecondition);
    EXPECT_STREQ(e.what(), "reset first");
  }
}

TEST(StepReplyReaderTest, RealServerRepliesEqualTheParsersReading) {
  // two handles of the same seeds: one stepped by RemoteVectorEnv (the
  // wire reader), the other by raw Calls read with Protobuf
  std::unique_ptr<Server> server = StartLoopbackServer();
  {
    Client client(server->endpoint());
    constexpr int kEnvs = 5;
    RemoteVectorEnv envs(&client, kCartPole, kEnvs, Options(), 11);
    const MadeHandle twin = client.Make(kCartPole, Options(), kEnvs, 11);
    envs.Reset({3});
    v1::Request reset;
    reset.mutable_reset()->set_handle(twin.handle);
    reset.mutable_reset()->add_seeds(3);
    client.Call(reset);
    Eigen::MatrixXd actions(kEnvs, 1);
    for (int t = 0; t < 300; ++t) {
      for (int i = 0; i < kEnvs; ++i) actions(i, 0) = 15.0 * std::sin(0.1 * t + i);
      v1::Request step;
      step.mutable_step()->set_handle(twin.handle);
      for (int i = 0; i < kEnvs; ++i) step.mutable_step()->add_actions(actions(i, 0));
      const std::string bytes = client.Call(step).SerializeAsString();
      ASSERT_TRUE(ReadAndCompare(bytes));
      ExpectSameStep(envs.Step(actions), Expected(bytes, kEnvs));
    }
    client.CloseHandle(twin.handle);
  }
  {
    // the server's own bytes (not re-encoded) are read by the wire readers
    zmq::context_t context(1);
    zmq::socket_t dealer(context, zmq::socket_type::dealer);
    dealer.set(zmq::sockopt::linger, 0);
    dealer.set(zmq::sockopt::rcvtimeo, 10000);
    dealer.connect(server->endpoint());
    const auto round_trip = [&](v1::Request request, uint64_t id) {
      request.set_request_id(id);
      dealer.send(zmq::buffer(request.SerializeAsString()), zmq::send_flags::none);
      std::vector<zmq::message_t> frames;
      EXPECT_TRUE(zmq::recv_multipart(dealer, std::back_inserter(frames)));
      return frames.empty() ? std::string() : frames.back().to_string();
    };
    v1::Request make;
    make.mutable_make()->set_env_id(kCartPole);
    make.mutable_make()->set_num_envs(3);
    v1::Reply made;
    ASSERT_TRUE(made.ParseFromString(round_trip(make, 1)));
    v1::Request reset;
    reset.mutable_reset()->set_handle(made.make().handle());
    EXPECT_TRUE(ReadAndCompare(round_trip(reset, 2)));
    v1::Request step;
    step.mutable_step()->set_handle(made.make().handle());
    for (int i = 0; i < 3; ++i) step.mutable_step()->add_actions(25.0);  // clipped
    EXPECT_TRUE(ReadAndCompare(round_trip(step, 3)));
  }
  server->Stop();
}

}  // namespace
}  // namespace demogym
