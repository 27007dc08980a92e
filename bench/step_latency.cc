// Step latency (docs/design.md §10): the median round trip of a single-env Step
// through the server, divided by the median round trip of a raw ZeroMQ
// DEALER<->ROUTER ping-pong that moves the same number of bytes each way
// over the same transport (tcp loopback) in the same process.
#include <atomic>
#include <chrono>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "bench/bench.h"
#include "clients/cpp/client.h"
#include "core/status.h"

namespace demogym {
namespace bench {
namespace {

using Clock = std::chrono::steady_clock;

constexpr char kEnvId[] = "CartPoleSwingUp-v0";

double MicrosecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::micro>(Clock::now() - start).count();
}

// A ROUTER on its own thread that answers every frame with `reply_bytes`
// bytes: the raw transport cost of one request/reply pair.
class EchoServer {
 public:
  EchoServer(zmq::context_t* context, std::size_t reply_bytes)
      : router_(*context, zmq::socket_type::router), reply_(reply_bytes, 'r') {
    router_.set(zmq::sockopt::linger, 0);
    router_.bind("tcp://127.0.0.1:*");
    endpoint_ = router_.get(zmq::sockopt::last_endpoint);
    thread_ = std::thread([this] { Run(); });
  }
  ~EchoServer() {
    stop_ = true;
    thread_.join();
  }
  EchoServer(const EchoServer&) = delete;
  EchoServer& operator=(const EchoServer&) = delete;

  const std::string& endpoint() const { return endpoint_; }

 private:
  void Run() {
    // poll with a short timeout so that the destructor can stop us
    std::vector<zmq::message_t> frames;
    while (!stop_) {
      zmq::pollitem_t items[] = {{router_.handle(), 0, ZMQ_POLLIN, 0}};
      zmq::poll(items, 1, std::chrono::milliseconds(50));
      if (!(items[0].revents & ZMQ_POLLIN)) continue;
      frames.clear();
      if (!zmq::recv_multipart(router_, std::back_inserter(frames), zmq::recv_flags::dontwait)) {
        continue;
      }
      if (frames.size() < 2) continue;
      router_.send(frames[0], zmq::send_flags::sndmore);
      router_.send(zmq::buffer(reply_), zmq::send_flags::none);
    }
  }

  zmq::socket_t router_;
  std::string reply_;
  std::string endpoint_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// Times `count` raw round trips of request -> reply on `dealer`.
void TimeRawRoundTrips(zmq::socket_t* dealer, const std::string& request, int count,
                       std::vector<double>* samples) {
  zmq::message_t reply;
  for (int i = 0; i < count; ++i) {
    const Clock::time_point start = Clock::now();
    dealer->send(zmq::buffer(request), zmq::send_flags::none);
    if (!dealer->recv(reply, zmq::recv_flags::none)) {
      throw Internal("raw ZeroMQ echo did not answer within 5 s");
    }
    if (samples != nullptr) samples->push_back(MicrosecondsSince(start));
  }
}

// Times `count` Steps of `env`, resetting (untimed) when an episode ends.
void TimeServerSteps(RemoteEnv* env, int count, std::vector<double>* samples) {
  const Eigen::VectorXd action = Eigen::VectorXd::Zero(env->act_dim());
  for (int i = 0; i < count; ++i) {
    const Clock::time_point start = Clock::now();
    RemoteEnv::StepResult result = env->Step(action);
    if (samples != nullptr) samples->push_back(MicrosecondsSince(start));
    if (result.terminated || result.truncated) env->Reset();
  }
}

}  // namespace

BenchResult RunStepLatency(const BenchContext& context) {
  const int warmup = context.quick ? 200 : 1000;
  const int rounds = context.quick ? 4 : 10;
  const int per_round = context.quick ? 250 : 1000;

  // the server side: one single-env handle
  Client client(context.endpoint, context.client);
  RemoteEnv env(&client, kEnvId);
  env.Reset(0);

  // payload sizes of one Step request and its reply, as sent on the wire
  v1::Request request;
  request.mutable_step()->set_handle(env.handle());
  for (int i = 0; i < env.act_dim(); ++i) request.mutable_step()->add_actions(0.0);
  request.set_request_id(1000000);
  const std::size_t request_bytes = request.ByteSizeLong();
  const std::size_t reply_bytes = client.Call(request).ByteSizeLong();

  // the baseline: an echo ROUTER moving the same bytes
  zmq::context_t context_raw(1);
  EchoServer echo(&context_raw, reply_bytes);
  zmq::socket_t dealer(context_raw, zmq::socket_type::dealer);
  dealer.set(zmq::sockopt::linger, 0);
  dealer.set(zmq::sockopt::rcvtimeo, 5000);
  dealer.connect(echo.endpoint());
  const std::string raw_request(request_bytes, 'q');

  // warm up both, then interleave rounds so that drift hits both alike
  Progress(context, "step_latency: warm-up");
  TimeRawRoundTrips(&dealer, raw_request, warmup, nullptr);
  TimeServerSteps(&env, warmup, nullptr);
  std::vector<double> raw_us;
  std::vector<double> server_us;
  raw_us.reserve(rounds * per_round);
  server_us.reserve(rounds * per_round);
  for (int round = 0; round < rounds; ++round) {
    TimeRawRoundTrips(&dealer, raw_request, per_round, &raw_us);
    TimeServerSteps(&env, per_round, &server_us);
  }
  env.Close();

  const double server_median = Median(server_us);
  const double raw_median = Median(raw_us);
  const double ratio = server_median / raw_median;
  BenchResult result;
  result.json = {
      {"server_us", server_median},
      {"raw_zmq_us", raw_median},
      {"ratio", ratio},
      {"target", "<=1.15"},
      {"env_id", kEnvId},
      {"request_bytes", request_bytes},
      {"reply_bytes", reply_bytes},
      {"samples", server_us.size()},
      {"transport", "tcp"},
  };
  result.summary = {
      "step latency: server " + FormatFixed(server_median, 1) + " us, raw ZeroMQ " +
          FormatFixed(raw_median, 1) + " us, ratio " + FormatFixed(ratio, 2) + " (target <= 1.15; " +
          std::to_string(request_bytes) + " B out, " + std::to_string(reply_bytes) + " B back, " +
          std::to_string(server_us.size()) + " samples)",
  };
  return result;
}

}  // namespace bench
}  // namespace demogym
