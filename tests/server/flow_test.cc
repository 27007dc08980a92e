// Bounded memory for unread replies and queued requests (docs/design.md
// §11.9), against demogym-server as a real process on tcp://127.0.0.1:*: a
// client that never reads is refused new work and still gets every reply
// when it reads; padded and wrong-length Step floods are refused on arrival;
// the server's peak resident set (/proc/PID/status VmHWM) stays bounded and
// another client's Pings are answered meanwhile.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "proto/demogym.pb.h"

namespace demogym {
namespace {

using std::chrono::milliseconds;

constexpr double kMiB = 1024.0 * 1024.0;

// The server binary: the one built with the test, or $DEMOGYM_FLOW_TEST_SERVER
// (to run these tests against another build).
const char* ServerPath() {
  const char* other = std::getenv("DEMOGYM_FLOW_TEST_SERVER");
  return other != nullptr && other[0] != '\0' ? other : DEMOGYM_SERVER_PATH;
}

// demogym-server as a child process, killed (and reaped) when it goes.
class ServerProcess {
 public:
  explicit ServerProcess(const std::vector<std::string>& flags) {
    const char* path = ServerPath();
    int pipe_fds[2];
    EXPECT_EQ(pipe(pipe_fds), 0);
    pid_ = fork();
    if (pid_ == 0) {
      dup2(pipe_fds[1], 2);
      close(pipe_fds[0]);
      std::vector<std::string> args = {"--bind", "tcp://127.0.0.1:*", "--quiet"};
      args.insert(args.end(), flags.begin(), flags.end());
      std::vector<char*> argv = {const_cast<char*>(path)};
      for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      execv(path, argv.data());
      _exit(127);
    }
    close(pipe_fds[1]);
    stderr_fd_ = pipe_fds[0];
    fcntl(stderr_fd_, F_SETFL, O_NONBLOCK);
    std::string text;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (text.find('\n') == std::string::npos && std::chrono::steady_clock::now() < deadline) {
      char buffer[512];
      const ssize_t n = read(stderr_fd_, buffer, sizeof(buffer));
      if (n > 0) {
        text.append(buffer, n);
      } else {
        std::this_thread::sleep_for(milliseconds(5));
      }
    }
    const size_t at = text.find("listening on ");
    if (at != std::string::npos) {
      endpoint_ = text.substr(at + 13, text.find('\n', at) - at - 13);
    } else {
      ADD_FAILURE() << "demogym-server did not start: " << text;
    }
  }
  ~ServerProcess() {
    kill(pid_, SIGKILL);
    int status = 0;
    waitpid(pid_, &status, 0);
    close(stderr_fd_);
  }
  const std::string& endpoint() const { return endpoint_; }
  // a field of /proc/PID/status in bytes (VmRSS, VmHWM)
  double StatusBytes(const std::string& field) const {
    std::ifstream in("/proc/" + std::to_string(pid_) + "/status");
    std::string line;
    while (std::getline(in, line)) {
      if (line.rfind(field + ":", 0) == 0) return std::stod(line.substr(field.size() + 1)) * 1024;
    }
    ADD_FAILURE() << "no " << field << " in /proc/" << pid_ << "/status";
    return 0;
  }

 private:
  pid_t pid_ = -1;
  int stderr_fd_ = -1;
  std::string endpoint_;
};

// A DEALER that reads slowly: RCVHWM 1 and a 4 KiB kernel receive buffer.
zmq::socket_t Dealer(zmq::context_t* context, const std::string& endpoint, bool slow) {
  zmq::socket_t socket(*context, zmq::socket_type::dealer);
  socket.set(zmq::sockopt::linger, 0);
  if (slow) {
    socket.set(zmq::sockopt::rcvhwm, 1);
    socket.set(zmq::sockopt::rcvbuf, 4096);
  }
  socket.connect(endpoint);
  return socket;
}

void SendBytes(zmq::socket_t* socket, const std::string& bytes) {
  socket->send(zmq::buffer(bytes), zmq::send_flags::none);
}

void Send(zmq::socket_t* socket, const v1::Request& request) {
  SendBytes(socket, request.SerializeAsString());
}

std::optional<v1::Reply> Receive(zmq::socket_t* socket, milliseconds timeout) {
  std::vector<zmq::pollitem_t> items = {{socket->handle(), 0, ZMQ_POLLIN, 0}};
  if (zmq::poll(items, timeout) == 0) return std::nullopt;
  zmq::message_t frame;
  if (!socket->recv(frame)) return std::nullopt;
  v1::Reply reply;
  if (!reply.ParseFromArray(frame.data(), static_cast<int>(frame.size()))) return std::nullopt;
  return reply;
}

v1::Reply Call(zmq::socket_t* socket, const v1::Request& request) {
  Send(socket, request);
  std::optional<v1::Reply> reply = Receive(socket, milliseconds(20000));
  if (!reply) {
    ADD_FAILURE() << "no reply to request_id " << request.request_id();
    return v1::Reply();
  }
  EXPECT_EQ(reply->request_id(), request.request_id());
  return *reply;
}

v1::Request Ping(uint64_t id) {
  v1::Request r;
  r.set_request_id(id);
  r.mutable_ping();
  return r;
}

// a handle of `num_envs` envs, reset; *act_dim (if given) gets its action size
uint64_t MakeReset(zmq::socket_t* socket, const std::string& env_id, int num_envs,
                   const std::vector<std::pair<std::string, double>>& options, uint64_t* id,
                   int* act_dim = nullptr) {
  v1::Request make;
  make.set_request_id((*id)++);
  make.mutable_make()->set_env_id(env_id);
  make.mutable_make()->set_num_envs(num_envs);
  for (const auto& [name, value] : options) {
    (*make.mutable_make()->mutable_options())[name].set_number(value);
  }
  const v1::Reply made = Call(socket, make);
  EXPECT_TRUE(made.has_make()) << made.DebugString();
  if (act_dim != nullptr) {
    *act_dim = made.make().spec().action_space().shape_size() > 0
                   ? static_cast<int>(made.make().spec().action_space().shape(0))
                   : 1;
  }
  v1::Request reset;
  reset.set_request_id((*id)++);
  reset.mutable_reset()->set_handle(made.make().handle());
  const v1::Reply was_reset = Call(socket, reset);
  EXPECT_TRUE(was_reset.has_reset()) << was_reset.DebugString();
  return made.make().handle();
}

v1::Request Step(uint64_t id, uint64_t handle, int actions) {
  v1::Request r;
  r.set_request_id(id);
  r.mutable_step()->set_handle(handle);
  r.mutable_step()->mutable_actions()->Resize(actions, 0.0);
  return r;
}

// `request` serialized, then an unknown length-delimited field (number
// 1000) of `padding` bytes: protobuf parses it into the unknown fields
std::string Padded(const v1::Request& request, size_t padding) {
  std::string bytes = request.SerializeAsString();
  auto varint = [&bytes](uint64_t v) {
    while (v >= 0x80) {
      bytes.push_back(static_cast<char>((v & 0x7f) | 0x80));
      v >>= 7;
    }
    bytes.push_back(static_cast<char>(v));
  };
  varint((1000 << 3) | 2);
  varint(padding);
  bytes.append(padding, 'x');
  return bytes;
}

// Pings the server every 50 ms from its own client until stopped; counts
// the pings not answered within 5 s.
class Pinger {
 public:
  explicit Pinger(const std::string& endpoint)
      : thread_([this, endpoint] {
          zmq::context_t context;
          zmq::socket_t socket = Dealer(&context, endpoint, false);
          for (uint64_t id = 1; !stop_; ++id) {
            Send(&socket, Ping(id));
            const std::optional<v1::Reply> reply = Receive(&socket, milliseconds(5000));
            if (reply && reply->has_pong() && reply->request_id() == id) {
              ++answered_;
            } else {
              ++unanswered_;
              break;  // the socket may hold a late reply now
            }
            std::this_thread::sleep_for(milliseconds(50));
          }
        }) {}
  ~Pinger() { Stop(); }
  void Stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  int answered() const { return answered_; }
  int unanswered() const { return unanswered_; }

 private:
  std::atomic<bool> stop_{false};
  std::atomic<int> answered_{0}, unanswered_{0};
  std::thread thread_;
};

// 2,000 ListEnvs (~30 kB replies, 60 MB in all: within the default budget)
// never read: a ROUTER drops what passes its 1,000-message high-water mark
// (and the kernel's buffers); the server keeps them and delivers all, in
// order, when the client reads.
TEST(FlowTest, UnreadRepliesPastTheHighWaterMarkAreDeliveredNotDropped) {
  ServerProcess server({"--threads", "1"});
  zmq::context_t context;
  zmq::socket_t reader = Dealer(&context, server.endpoint(), /*slow=*/true);
  constexpr int kRequests = 2000;
  for (int i = 1; i <= kRequests; ++i) {
    v1::Request r;
    r.set_request_id(i);
    r.mutable_list_envs();
    Send(&reader, r);
  }
  // let the server answer them all before anything is read
  std::this_thread::sleep_for(milliseconds(3000));
  int received = 0;
  for (int i = 1; i <= kRequests; ++i) {
    const std::optional<v1::Reply> reply = Receive(&reader, milliseconds(10000));
    if (!reply) break;
    EXPECT_EQ(reply->request_id(), static_cast<uint64_t>(i)) << "in order";
    EXPECT_TRUE(reply->has_list_envs());
    ++received;
  }
  EXPECT_EQ(received, kRequests) << "replies were dropped";
}

// The slow reader: Demonstrates of ~6 MB replies every 0.1 s, never read.
// It is refused with RESOURCE_EXHAUSTED naming the budget, the server's
// resident set stays within the budget and a few replies, and when it
// finally reads it gets a reply to every request, in order.
TEST(FlowTest, ASlowReaderIsRefusedAndGetsEveryReplyWhenItReads) {
  constexpr size_t kBudget = 16u << 20;
  ServerProcess server({"--threads", "1", "--max-unread-reply-bytes", std::to_string(kBudget)});
  const double base = server.StatusBytes("VmRSS");
  zmq::context_t context;
  zmq::socket_t reader = Dealer(&context, server.endpoint(), /*slow=*/true);
  Pinger pinger(server.endpoint());
  constexpr int kRequests = 40;
  for (int i = 1; i <= kRequests; ++i) {
    v1::Request r;
    r.set_request_id(i);
    v1::Demonstrate* d = r.mutable_demonstrate();
    d->set_env_id("CartPoleSwingUp-v0");
    d->set_teacher_id("bangbang-pd");
    d->set_episodes(20);
    d->set_duration_s(30);
    d->set_seed(i);  // each its own episodes
    d->set_init_mode(v1::Demonstrate::INIT_RANDOM);
    Send(&reader, r);
    std::this_thread::sleep_for(milliseconds(100));
  }
  // the accepted jobs have run (their replies wait for the reader)
  std::this_thread::sleep_for(milliseconds(3000));
  const double peak = server.StatusBytes("VmHWM");
  pinger.Stop();
  EXPECT_EQ(pinger.unanswered(), 0);
  EXPECT_GT(pinger.answered(), 0);
  int demonstrated = 0, refused = 0;
  size_t largest = 0;
  std::vector<int> replies(kRequests + 1, 0);  // per request_id
  for (int i = 1; i <= kRequests; ++i) {
    // refusals overtake the replies of jobs still running
    const std::optional<v1::Reply> reply = Receive(&reader, milliseconds(60000));
    ASSERT_TRUE(reply) << "only " << i - 1 << " replies to " << kRequests << " requests";
    ASSERT_GE(reply->request_id(), 1u);
    ASSERT_LE(reply->request_id(), static_cast<uint64_t>(kRequests));
    EXPECT_EQ(++replies[reply->request_id()], 1) << "request_id " << reply->request_id();
    if (reply->has_demonstrate()) {
      ++demonstrated;
      largest = std::max(largest, reply->ByteSizeLong());
    } else {
      ASSERT_TRUE(reply->has_error());
      EXPECT_EQ(reply->error().code(), v1::Error::RESOURCE_EXHAUSTED) << reply->error().message();
      EXPECT_NE(reply->error().message().find("--max-unread-reply-bytes"), std::string::npos)
          << reply->error().message();
      ++refused;
    }
  }
  EXPECT_GE(demonstrated, 1);
  EXPECT_GE(refused, kRequests / 2);
  EXPECT_GT(largest, 2u << 20) << "the replies are large";
  // on an unbounded server each accepted ~6 MB reply stays resident
  EXPECT_LT(peak - base, 160 * kMiB) << "peak " << peak / kMiB << " MiB, base " << base / kMiB;
  // having read, it may ask again
  v1::Request again;
  again.set_request_id(kRequests + 1);
  again.mutable_list_envs();
  EXPECT_TRUE(Call(&reader, again).has_list_envs());
}

// 8 valid Steps, each padded with an unknown 64 MB field: refused on
// arrival (not executed), resident set bounded, Pings answered meanwhile.
TEST(FlowTest, PaddedStepsAreRefusedOnArrival) {
  ServerProcess server({"--threads", "1"});
  zmq::context_t context;
  zmq::socket_t flooder = Dealer(&context, server.endpoint(), /*slow=*/false);
  uint64_t id = 1;
  const uint64_t handle = MakeReset(&flooder, "CartPoleSwingUp-v0", 1, {}, &id);
  const double base = server.StatusBytes("VmRSS");
  Pinger pinger(server.endpoint());
  constexpr int kSteps = 8;
  const uint64_t first = id;
  for (int i = 0; i < kSteps; ++i) SendBytes(&flooder, Padded(Step(id++, handle, 1), 64000000));
  for (int i = 0; i < kSteps; ++i) {
    const std::optional<v1::Reply> reply = Receive(&flooder, milliseconds(30000));
    ASSERT_TRUE(reply);
    EXPECT_EQ(reply->request_id(), first + i);
    ASSERT_TRUE(reply->has_error()) << "a padded Step was executed";
    EXPECT_EQ(reply->error().code(), v1::Error::INVALID_ARGUMENT);
    EXPECT_NE(reply->error().message().find("unknown fields"), std::string::npos)
        << reply->error().message();
  }
  const double peak = server.StatusBytes("VmHWM");
  pinger.Stop();
  EXPECT_EQ(pinger.unanswered(), 0);
  EXPECT_LT(peak - base, 1024 * kMiB) << "peak " << peak / kMiB << " MiB";
  // the handle kept its state and serves
  EXPECT_TRUE(Call(&flooder, Step(id++, handle, 1)).has_step());
}

// Wrong-length 64 MB Steps on a handle busy with a long Step: refused on
// arrival, not queued behind it; resident set bounded, Pings answered.
TEST(FlowTest, WrongLengthStepsAreRefusedOnArrivalBehindABusyHandle) {
  ServerProcess server({"--threads", "1"});
  zmq::context_t context;
  zmq::socket_t flooder = Dealer(&context, server.endpoint(), /*slow=*/false);
  uint64_t id = 1;
  // one Step of 6 envs x 10,000 substeps: about 0.6 s of CPU
  int act_dim = 0;
  const uint64_t handle =
      MakeReset(&flooder, "FlexArm-v0", 6, {{"segments", 16}, {"physics_dt", 1e-6}}, &id, &act_dim);
  const double base = server.StatusBytes("VmRSS");
  Pinger pinger(server.endpoint());
  const uint64_t slow = id++;
  Send(&flooder, Step(slow, handle, 6 * act_dim));
  constexpr int kSteps = 10;
  for (int i = 0; i < kSteps; ++i) Send(&flooder, Step(id++, handle, 8000000));
  int refused = 0, refused_before_the_step = 0;
  bool stepped = false;
  for (int i = 0; i < kSteps + 1; ++i) {
    const std::optional<v1::Reply> reply = Receive(&flooder, milliseconds(60000));
    ASSERT_TRUE(reply);
    if (reply->request_id() == slow) {
      EXPECT_TRUE(reply->has_step()) << reply->DebugString();
      stepped = true;
      continue;
    }
    if (!stepped) ++refused_before_the_step;
    ASSERT_TRUE(reply->has_error());
    EXPECT_EQ(reply->error().code(), v1::Error::INVALID_ARGUMENT);
    EXPECT_NE(reply->error().message().find("refused on arrival"), std::string::npos)
        << reply->error().message();
    ++refused;
  }
  EXPECT_TRUE(stepped);
  EXPECT_EQ(refused, kSteps);
  // the first was answered while the Step ran: it did not wait behind it
  EXPECT_GE(refused_before_the_step, 1);
  const double peak = server.StatusBytes("VmHWM");
  pinger.Stop();
  EXPECT_EQ(pinger.unanswered(), 0);
  EXPECT_LT(peak - base, 1024 * kMiB) << "peak " << peak / kMiB << " MiB";
}

}  // namespace
}  // namespace demogym
