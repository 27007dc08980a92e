// The whole server's budgets (docs/design.md §11): --max-envs-total,
// --max-policy-weights, --max-request-steps, --max-reply-bytes-in-flight and
// --max-cached-reply-bytes.
// For each: the request at the budget is served, the one just over it is
// refused with RESOURCE_EXHAUSTED naming the flag, and the server keeps
// answering the others. Plus the flags' checks at Start, ListEnvs' limits and
// the C++ client sizing its Demonstrate requests within them.
#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <fstream>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "clients/cpp/client.h"
#include "clients/cpp/demonstrations.h"
#include "core/status.h"
#include "envs/cartpole.h"
#include "envs/common/registry.h"
#include "learners/mlp.h"
#include "proto/policy_conversion.h"
#include "server/batch.h"
#include "server/reply_cache.h"
#include "server/server.h"
#include "tests/server/server_fixture.h"

namespace demogym {
namespace server_test {
namespace {

using server_internal::BatchContext;
using server_internal::PlanBatchJob;

v1::Request EvaluateRandom(const std::string& env_id, int episodes, double duration_s) {
  v1::Request r;
  v1::Evaluate* e = r.mutable_evaluate();
  e->set_env_id(env_id);
  e->set_teacher_id("bangbang-pd");
  e->set_protocol("random:" + std::to_string(episodes) + ",1");
  e->set_duration_s(duration_s);
  return r;
}

v1::Request Demonstrate(int episodes, double duration_s) {
  v1::Request r;
  v1::Demonstrate* d = r.mutable_demonstrate();
  d->set_env_id(kEnv);
  d->set_teacher_id("bangbang-pd");
  d->set_episodes(episodes);
  d->set_duration_s(duration_s);
  d->set_init_mode(v1::Demonstrate::INIT_RANDOM);
  return r;
}

// a cart-pole policy of layer sizes {5, hidden, 1}: 6·hidden + hidden + 1 weights
v1::Mlp CartPolePolicy(int hidden) {
  Mlp net({5, hidden, 1}, {Activation::kTansig, Activation::kPurelin});
  Policy policy(std::move(net));
  policy.env_id = kEnv;
  policy.observation_layout = {"x", "x_dot", "sin(theta)", "cos(theta)", "theta_dot"};
  policy.action_layout = {"u"};
  v1::Mlp wire;
  PolicyToWire(policy, &wire);
  return wire;
}

v1::Request EvaluatePolicy(const v1::Mlp& policy) {
  v1::Request r = EvaluateRandom(kEnv, 1, 0.5);
  r.mutable_evaluate()->clear_teacher_id();
  *r.mutable_evaluate()->mutable_policy() = policy;
  return r;
}

// the reply bytes the server predicts for `request` (as it counts them in flight)
std::size_t PredictedReplyBytes(const v1::Request& request) {
  BatchContext c;
  c.envs = &BuiltinEnvs();
  c.teachers = &BuiltinTeachers();
  return static_cast<std::size_t>(std::ceil(PlanBatchJob(request, c).reply_bytes));
}

// the peak resident set of this process so far [bytes] (VmHWM)
double PeakResidentBytes() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return 1024.0 * std::stod(line.substr(6));
  }
  return 0.0;
}

// a server without sockets (Server::StartDirect) and its clients
class DirectServer {
 public:
  explicit DirectServer(ServerConfig config) : server_(AddQuiet(config), BuiltinEnvs()) {
    server_.StartDirect();
  }
  v1::Reply Call(const std::string& client, v1::Request request) {
    request.set_request_id(++next_id_);
    const std::vector<std::string> frames =
        server_.HandleDirect(client, request.SerializeAsString());
    v1::Reply reply;
    EXPECT_EQ(frames.size(), 1u);
    if (!frames.empty()) {
      EXPECT_TRUE(reply.ParseFromString(frames[0]));
    }
    return reply;
  }

 private:
  static ServerConfig AddQuiet(ServerConfig config) {
    config.log = false;
    return config;
  }
  Server server_;
  uint64_t next_id_ = 0;
};

void ExpectRefusedNaming(const v1::Reply& reply, const std::string& flag) {
  EXPECT_EQ(reply.error().code(), v1::Error::RESOURCE_EXHAUSTED)
      << v1::Error::Code_Name(reply.error().code()) << ": " << reply.error().message();
  EXPECT_NE(reply.error().message().find(flag), std::string::npos) << reply.error().message();
}

void ExpectServed(const v1::Reply& reply) {
  EXPECT_EQ(reply.error().code(), v1::Error::OK) << reply.error().message();
  EXPECT_NE(reply.body_case(), v1::Reply::BODY_NOT_SET);
}

class BudgetsTest : public ServerTest {};

TEST_F(BudgetsTest, EachBudgetIsCheckedAtStart) {
  const auto expect_refused = [](ServerConfig config, const std::string& flag) {
    config.bind = "tcp://127.0.0.1:*";
    config.log = false;
    Server server(config, BuiltinEnvs());
    try {
      server.Start();
      ADD_FAILURE() << flag << " 0 was accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
      EXPECT_NE(std::string(e.what()).find(flag), std::string::npos) << e.what();
    }
  };
  ServerConfig c;
  c.max_envs_total = 0;
  expect_refused(c, "--max-envs-total");
  c = ServerConfig();
  c.max_policy_weights = 0;
  expect_refused(c, "--max-policy-weights");
  c = ServerConfig();
  c.max_request_steps = -1;
  expect_refused(c, "--max-request-steps");
  c = ServerConfig();
  c.max_reply_bytes_in_flight = 0;
  expect_refused(c, "--max-reply-bytes-in-flight");
  c = ServerConfig();
  c.max_cached_reply_bytes = 0;
  expect_refused(c, "--max-cached-reply-bytes");
}

TEST_F(BudgetsTest, ARetryOfAReplyDroppedFromTheCacheRunsAgainToTheSameBytes) {
  // --max-cached-reply-bytes 1: no large reply is kept, so the retry (same
  // request_id) runs again; Demonstrate is seeded per episode, so its reply
  // is the first one's bytes
  ServerConfig config;
  config.log = false;
  config.max_cached_reply_bytes = 1;
  Server server(config, BuiltinEnvs());
  server.StartDirect();
  v1::Request request = Demonstrate(4, 5.0);
  request.set_request_id(7);
  const std::vector<std::string> first = server.HandleDirect("a", request.SerializeAsString());
  const std::vector<std::string> retry = server.HandleDirect("a", request.SerializeAsString());
  ASSERT_EQ(first.size(), 1u);
  ASSERT_EQ(retry.size(), 1u);
  ASSERT_GE(first[0].size(), server_internal::ReplyCache::kEvictableBytes);
  v1::Reply reply;
  ASSERT_TRUE(reply.ParseFromString(first[0]));
  ExpectServed(reply);
  EXPECT_TRUE(first[0] == retry[0]) << "the retry's reply differs from the first";
}

TEST_F(BudgetsTest, ListEnvsReportsTheBudgets) {
  ServerConfig config;
  config.max_envs_total = 77;
  config.max_policy_weights = 1234;
  config.max_request_steps = 5678;
  config.max_reply_bytes_in_flight = 9999;
  std::unique_ptr<TestClient> client = StartAndConnect(config);
  const v1::Reply reply = client->Call(ListEnvs());
  ExpectOk(reply);
  const v1::Limits& limits = reply.list_envs().limits();
  EXPECT_EQ(limits.max_envs_total(), 77u);
  EXPECT_EQ(limits.max_policy_weights(), 1234u);
  EXPECT_EQ(limits.max_request_steps(), 5678u);
  EXPECT_EQ(limits.max_reply_bytes_in_flight(), 9999u);
}

TEST_F(BudgetsTest, EnvsOfAllClientsStayWithinMaxEnvsTotal) {
  ServerConfig config;
  config.max_envs_total = 6;
  std::unique_ptr<TestClient> a = StartAndConnect(config);
  std::unique_ptr<TestClient> b = Connect();
  const uint64_t handle = MakeHandle(a.get(), 4, 1);
  // 4 + 3 > 6: refused, whatever the client's own limit
  ExpectRefusedNaming(b->Call(Make(kEnv, 3, 2)), "--max-envs-total");
  ExpectServing(b.get());
  ExpectServing(a.get());
  MakeHandle(b.get(), 2, 3);  // 4 + 2 = 6: at the budget
  ExpectRefusedNaming(a->Call(Make(kEnv, 1, 4)), "--max-envs-total");
  // closed envs give their room back
  ExpectOk(a->Call(Close(handle)));
  MakeHandle(b.get(), 3, 5);
}

TEST_F(BudgetsTest, PolicyWeightsAreCountedFromTheDeclaredSizes) {
  // {5, 6, 1}: 6·6 + 1·7 = 43 weights
  const v1::Mlp policy = CartPolePolicy(6);
  EXPECT_EQ(DeclaredPolicyWeights(policy, 1000), 43);
  EXPECT_EQ(DeclaredPolicyWeights(policy, 42), 43);  // cap + 1
  ServerConfig config;
  config.max_policy_weights = 43;
  DirectServer at(config);
  ExpectServed(at.Call("a", EvaluatePolicy(policy)));
  config.max_policy_weights = 42;
  DirectServer over(config);
  ExpectRefusedNaming(over.Call("a", EvaluatePolicy(policy)), "--max-policy-weights");
  ExpectServed(over.Call("b", Ping()));
  // the same for a Demonstrate's pupil
  v1::Request d = Demonstrate(1, 0.5);
  *d.mutable_demonstrate()->mutable_pupil() = policy;
  d.mutable_demonstrate()->set_beta(0.5);
  ExpectRefusedNaming(over.Call("a", d), "--max-policy-weights");
  ExpectServed(at.Call("a", d));
}

TEST_F(BudgetsTest, APolicyClaimingABillionWeightsIsRefusedWithoutAllocating) {
  // {5, 40000, 25000, 1}: 40000·6 + 25000·40001 + 25001 ≈ 1.0e9 weights, none sent
  v1::Mlp huge = CartPolePolicy(6);
  huge.clear_layer_sizes();
  huge.clear_weights();
  for (uint32_t n : {5u, 40000u, 25000u, 1u}) huge.add_layer_sizes(n);
  huge.clear_activations();
  for (const char* a : {"tansig", "tansig", "purelin"}) huge.add_activations(a);
  EXPECT_GT(DeclaredPolicyWeights(huge, int64_t{1} << 40), 1000000000);
  // sizes near 2^32 do not overflow the count
  v1::Mlp wide = huge;
  wide.clear_layer_sizes();
  for (uint32_t n : {4294967295u, 4294967295u, 4294967295u}) wide.add_layer_sizes(n);
  EXPECT_EQ(DeclaredPolicyWeights(wide, int64_t{1} << 62), (int64_t{1} << 62) + 1);

  const double before = PeakResidentBytes();
  DirectServer server{ServerConfig()};
  ExpectRefusedNaming(server.Call("a", EvaluatePolicy(huge)), "--max-policy-weights");
  ExpectServed(server.Call("b", Ping()));
  // below the implementation's own cap (2^28) but not carried by the message:
  // refused before the network is built (it would take 2 GB)
  v1::Mlp big = huge;
  big.clear_layer_sizes();
  for (uint32_t n : {5u, 16000u, 16000u, 1u}) big.add_layer_sizes(n);
  try {
    PolicyFromWire(big);
    ADD_FAILURE() << "a policy without its weights was built";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("weights"), std::string::npos) << e.what();
  }
  EXPECT_LT(PeakResidentBytes() - before, 200e6);  // the peak: nothing was built and freed
}

TEST_F(BudgetsTest, EpisodesTimesStepsStayWithinMaxRequestSteps) {
  ServerConfig config;
  config.max_request_steps = 1000;
  DirectServer server(config);
  // 2 x 500 steps (5 s at dt 0.01 s) = 1000: served; 3 x 500 refused
  ExpectServed(server.Call("a", Demonstrate(2, 5.0)));
  ExpectRefusedNaming(server.Call("a", Demonstrate(3, 5.0)), "--max-request-steps");
  ExpectRefusedNaming(server.Call("a", Demonstrate(1, 10.01)), "--max-request-steps");
  ExpectServed(server.Call("b", Ping()));
  ExpectServed(server.Call("b", Make(kEnv, 1, 1)));
  ExpectServed(server.Call("a", EvaluateRandom(kEnv, 2, 5.0)));
  ExpectRefusedNaming(server.Call("a", EvaluateRandom(kEnv, 3, 5.0)), "--max-request-steps");
  // grid36 at the env's own 30 s: 36 x 3000 steps
  v1::Request grid = EvaluateRandom(kEnv, 1, 0.0);
  grid.mutable_evaluate()->set_protocol("grid36");
  ExpectRefusedNaming(server.Call("a", grid), "--max-request-steps");
}

TEST_F(BudgetsTest, AReplyAtTheInFlightBudgetIsServedOneByteOverIsRefused) {
  const v1::Request request = Demonstrate(2, 1.0);
  const std::size_t bytes = PredictedReplyBytes(request);
  ASSERT_GT(bytes, 1000u);
  ServerConfig config;
  config.max_reply_bytes_in_flight = bytes;
  DirectServer at(config);
  const v1::Reply served = at.Call("a", request);
  ExpectServed(served);
  // the prediction bounds the real reply
  EXPECT_LE(served.ByteSizeLong(), bytes + 4096);
  config.max_reply_bytes_in_flight = bytes - 1;
  DirectServer over(config);
  ExpectRefusedNaming(over.Call("a", request), "--max-reply-bytes-in-flight");
  ExpectServed(over.Call("b", Ping()));
  ExpectServed(over.Call("b", Demonstrate(1, 1.0)));
}

// Holds the batch thread: an env id whose factory blocks every thread but
// the first that makes one after Arm() (the front end, planning the job)
// until Open().
class Gate {
 public:
  void Arm() {
    std::lock_guard<std::mutex> lock(mutex_);
    armed_ = true;
  }
  void Open() {
    std::lock_guard<std::mutex> lock(mutex_);
    open_ = true;
    changed_.notify_all();
  }
  void Pass() {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!armed_ || open_) return;
    if (free_ == std::thread::id()) free_ = std::this_thread::get_id();
    if (std::this_thread::get_id() == free_) return;
    ++waiting_;
    changed_.notify_all();
    changed_.wait(lock, [this] { return open_; });
  }
  bool WaitForAWaiter() {
    std::unique_lock<std::mutex> lock(mutex_);
    return changed_.wait_for(lock, kTimeout, [this] { return waiting_ > 0; });
  }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  bool armed_ = false;
  bool open_ = false;
  std::thread::id free_;
  int waiting_ = 0;
};

Gate& TheGate() {
  static Gate* gate = new Gate();  // outlives the server's threads
  return *gate;
}

// the cart-pole under the id Gate-v0, made through the gate
class GateEnv : public CartPoleEnv {
 public:
  explicit GateEnv(const Options& options) : CartPoleEnv(Task::kSwingUp, options) {
    mutable_spec().id = "Gate-v0";
  }
};

// Evaluate of a small policy on Gate-v0 (no teacher drives that id)
v1::Request EvaluateOnGate(int episodes) {
  v1::Mlp policy = CartPolePolicy(3);
  policy.set_env_id("Gate-v0");
  v1::Request r = EvaluatePolicy(policy);
  r.mutable_evaluate()->set_env_id("Gate-v0");
  r.mutable_evaluate()->set_protocol("random:" + std::to_string(episodes) + ",1");
  return r;
}

TEST_F(BudgetsTest, RepliesInFlightOfAllClientsStayWithinTheirBudget) {
  Gate& gate = TheGate();
  static const EnvRegistry* registry = [] {
    auto* r = new EnvRegistry();
    r->Add(kEnv, &MakeCartPoleSwingUp);
    r->Add("Gate-v0", [](const Options& options) -> std::unique_ptr<Env> {
      TheGate().Pass();
      return std::make_unique<GateEnv>(options);
    });
    return r;
  }();
  // the job that runs (held), one that fits beside it exactly, one that does not
  const v1::Request held = EvaluateOnGate(2);
  const v1::Request fits = EvaluateOnGate(1);
  const v1::Request big = EvaluateOnGate(2);
  BatchContext c;
  c.envs = registry;
  c.teachers = &BuiltinTeachers();
  const auto predicted = [&c](const v1::Request& r) {
    return static_cast<std::size_t>(std::ceil(PlanBatchJob(r, c).reply_bytes));
  };
  ServerConfig config;
  config.bind = "tcp://127.0.0.1:*";
  config.log = false;
  config.threads = 2;
  config.max_reply_bytes_in_flight = predicted(held) + predicted(fits);
  ASSERT_GT(predicted(big), predicted(fits));
  server_ = std::make_unique<Server>(config, *registry);
  server_->Start();
  std::unique_ptr<TestClient> a = Connect();
  std::unique_ptr<TestClient> b = Connect();
  struct OpenAtExit {
    ~OpenAtExit() { TheGate().Open(); }
  } open_at_exit;

  gate.Arm();
  a->Send(held);
  ExpectServing(a.get());  // after a's Evaluate: it has been accepted
  ASSERT_TRUE(gate.WaitForAWaiter());
  ExpectRefusedNaming(b->Call(big), "--max-reply-bytes-in-flight");
  ExpectServing(b.get());
  const uint64_t handle = MakeHandle(b.get(), 2, 1);
  ExpectOk(b->Call(Close(handle)));
  b->Send(fits);  // at the budget: accepted, queued behind the held job

  // once answered, their bytes are no longer in flight
  gate.Open();
  const std::optional<v1::Reply> held_reply = a->Receive();
  ASSERT_TRUE(held_reply.has_value());
  ExpectServed(*held_reply);
  EXPECT_EQ(held_reply->evaluate().episodes(), 2u);
  const std::optional<v1::Reply> fits_reply = b->Receive();
  ASSERT_TRUE(fits_reply.has_value());
  ExpectServed(*fits_reply);
  ExpectServed(b->Call(big));
}

TEST_F(BudgetsTest, TheClientSizesItsDemonstrateRequestsWithinMaxRequestSteps) {
  // 500 steps per episode, 1500 per request: 3 episodes per request, where
  // the message size and threads alone would have sent 4
  ServerConfig config;
  config.max_request_steps = 1500;
  StartServer(config);
  Client client(server_->endpoint());
  DemonstrationJob job;
  job.env_id = kEnv;
  job.teacher_id = "bangbang-pd";
  job.episodes = 7;
  job.duration_s = 5.0;
  job.init = "random";
  job.progress = false;
  const Demonstrations out = CollectDemonstrations(&client, job);
  ASSERT_EQ(out.episodes.size(), 7u);
  EXPECT_EQ(out.episodes.back().steps(), 500);
}

}  // namespace
}  // namespace server_test
}  // namespace demogym
