// A shared server no single client can stall or lock out (docs/design.md
// §2.9, §11.8, §11.9): the front end steps no heavy Step, one Step's compute is
// bounded (--max-step-substeps), disconnected clients within their grace
// are evicted before a live client is refused, undefined enum values and
// seed ranges that wrap past 2^64 - 1 are refused. demogym-server runs as a
// real process where the log matters; the fixture's server otherwise.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>

#include "core/status.h"
#include "envs/common/registry.h"
#include "proto/demogym.pb.h"
#include "tests/server/server_fixture.h"

namespace demogym {
namespace server_test {
namespace {

using std::chrono::seconds;
using Clock = std::chrono::steady_clock;

constexpr uint64_t kMaxSeed = std::numeric_limits<uint64_t>::max();

// demogym-server as a child process with its stderr in a pipe; killed (and
// reaped) when it goes out of scope, also when a test fails.
class ServerProcess {
 public:
  explicit ServerProcess(std::vector<std::string> args) {
    int fds[2];
    if (pipe(fds) != 0) throw std::runtime_error("pipe failed");
    pid_ = fork();
    if (pid_ == 0) {
      dup2(fds[1], 2);
      close(fds[0]);
      args.insert(args.begin(), {"--bind", "tcp://127.0.0.1:*"});
      std::vector<char*> argv = {const_cast<char*>(DEMOGYM_SERVER_PATH)};
      for (std::string& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(DEMOGYM_SERVER_PATH, argv.data());
      _exit(127);
    }
    close(fds[1]);
    stderr_fd_ = fds[0];
    fcntl(stderr_fd_, F_SETFL, O_NONBLOCK);
    ReadUntil("listening on ", seconds(20));
    const size_t at = log_.find("listening on ");
    if (at != std::string::npos) {
      const size_t end = log_.find('\n', at);
      if (end != std::string::npos) endpoint_ = log_.substr(at + 13, end - at - 13);
    }
  }
  ~ServerProcess() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (stderr_fd_ >= 0) close(stderr_fd_);
  }
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  const std::string& endpoint() const { return endpoint_; }
  // reads stderr until the log holds `marker` (true) or `limit` passes
  bool ReadUntil(const std::string& marker, Clock::duration limit) {
    const auto deadline = Clock::now() + limit;
    for (;;) {
      char buffer[4096];
      ssize_t n;
      while ((n = read(stderr_fd_, buffer, sizeof(buffer))) > 0) log_.append(buffer, n);
      if (log_.find(marker) != std::string::npos) return true;
      if (Clock::now() >= deadline) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  const std::string& log() const { return log_; }

 private:
  pid_t pid_ = -1;
  int stderr_fd_ = -1;
  std::string log_;
  std::string endpoint_;
};

v1::Request FlexArmMake(uint32_t num_envs) {
  // the costliest Step per env the env options allow: 10,000 substeps of
  // a 16-segment arm
  return Make("FlexArm-v0", num_envs, 1, {{"segments", 16}, {"physics_dt", 1e-6}});
}

size_t Count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// ---------------------------------------------------------------- item: the front end

// With --threads 1 and 2, another client's Ping is answered while a heavy
// Step runs: the thread that reads the sockets does not step it.
TEST(FrontEndTest, PingIsAnsweredWhileAHeavyStepRuns) {
  for (const char* threads : {"1", "2"}) {
    ServerProcess server({"--threads", threads, "--quiet"});
    ASSERT_FALSE(server.endpoint().empty()) << server.log();
    zmq::context_t context;
    TestClient heavy(&context, server.endpoint());
    TestClient light(&context, server.endpoint());
    const v1::Reply made = heavy.Call(FlexArmMake(6));  // 60,000 substeps a Step
    ASSERT_FALSE(made.has_error()) << made.error().message();
    const uint64_t handle = made.make().handle();
    ASSERT_FALSE(heavy.Call(Reset(handle)).has_error());
    const int act_dim = static_cast<int>(made.make().spec().action_space().shape(0));

    // time one Step alone, then one with a Ping sent while it runs
    auto started = Clock::now();
    ASSERT_FALSE(heavy.Call(Step(handle, std::vector<double>(6 * act_dim, 0.0))).has_error());
    const double step_s = std::chrono::duration<double>(Clock::now() - started).count();
    ASSERT_GT(step_s, 0.2) << "the Step is too cheap to tell";

    heavy.Send(Step(handle, std::vector<double>(6 * act_dim, 0.0)));
    std::this_thread::sleep_for(std::chrono::duration<double>(step_s / 10));
    started = Clock::now();
    const v1::Reply pong = light.Call(Ping());
    const double ping_s = std::chrono::duration<double>(Clock::now() - started).count();
    EXPECT_TRUE(pong.has_pong());
    // the Ping did not wait for the Step (which still had ~90 % to run)
    EXPECT_LT(ping_s, step_s / 2) << "--threads " << threads << ": Ping " << ping_s
                                  << " s, Step alone " << step_s << " s";
    const std::optional<v1::Reply> stepped = heavy.Receive(milliseconds(60000));
    ASSERT_TRUE(stepped.has_value());
    EXPECT_FALSE(stepped->has_error());
  }
}

// ---------------------------------------------------------------- item: fair scheduling

// One worker (--threads 1): a light client's Steps are answered while a
// heavy client's 20-env Step (about 2 s of CPU) is still running, because
// the worker serves the clients round-robin and cuts the heavy Step
// between envs. Order only: the light replies come before the heavy one,
// whose bytes are those of the same Step run alone.
TEST(FairSchedulingTest, ALightClientsStepsAreAnsweredBeforeAHeavyStepEnds) {
  ServerProcess server({"--threads", "1", "--quiet"});
  ASSERT_FALSE(server.endpoint().empty()) << server.log();
  zmq::context_t context;
  TestClient heavy(&context, server.endpoint());
  TestClient light(&context, server.endpoint());
  const v1::Reply made = heavy.Call(FlexArmMake(20));  // 200,000 substeps a Step
  ASSERT_FALSE(made.has_error()) << made.error().message();
  const uint64_t handle = made.make().handle();
  ASSERT_FALSE(heavy.Call(Reset(handle)).has_error());
  const int act_dim = static_cast<int>(made.make().spec().action_space().shape(0));
  const v1::Reply light_made = light.Call(Make(kEnv, 1, 7));
  ASSERT_FALSE(light_made.has_error()) << light_made.error().message();
  const uint64_t light_handle = light_made.make().handle();
  ASSERT_FALSE(light.Call(Reset(light_handle)).has_error());

  heavy.Send(Step(handle, std::vector<double>(20 * act_dim, 0.0)));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the heavy Step is running
  for (int i = 0; i < 3; ++i) {
    light.Send(Step(light_handle, {0.1}));
    const std::optional<v1::Reply> stepped = light.Receive(milliseconds(60000));
    ASSERT_TRUE(stepped.has_value());
    ASSERT_FALSE(stepped->has_error()) << stepped->error().message();
    EXPECT_FALSE(heavy.Receive(milliseconds(0)).has_value())
        << "the heavy Step was answered before the light client's Step " << i;
  }
  const std::optional<v1::Reply> stepped = heavy.Receive(milliseconds(120000));
  ASSERT_TRUE(stepped.has_value());
  ASSERT_FALSE(stepped->has_error()) << stepped->error().message();
  // the Step that was cut for the light client has the bytes of the same
  // Step on a server with nobody else (request ids aside)
  ServerProcess alone({"--threads", "1", "--quiet"});
  TestClient again(&context, alone.endpoint());
  const v1::Reply made_alone = again.Call(FlexArmMake(20));
  ASSERT_FALSE(made_alone.has_error()) << made_alone.error().message();
  ASSERT_FALSE(again.Call(Reset(made_alone.make().handle())).has_error());
  again.Send(Step(made_alone.make().handle(), std::vector<double>(20 * act_dim, 0.0)));
  const std::optional<v1::Reply> whole = again.Receive(milliseconds(120000));
  ASSERT_TRUE(whole.has_value());
  EXPECT_EQ(whole->step().SerializeAsString(), stepped->step().SerializeAsString());
}

v1::Request LongDemonstrate(uint32_t episodes, double duration_s) {
  v1::Request request;
  v1::Demonstrate* d = request.mutable_demonstrate();
  d->set_env_id(kEnv);
  d->set_teacher_id("bangbang-pd");
  d->set_episodes(episodes);
  d->set_duration_s(duration_s);
  d->set_seed(11);
  return request;
}

// One worker: a light client's 1-episode Demonstrate is answered while a
// heavy client's 200-episode one runs (the batch thread serves clients
// round-robin, a chunk of episodes at a time), and the heavy reply has the
// same bytes as the same request run alone. Order only.
TEST(FairSchedulingTest, ALightDemonstrateIsAnsweredBeforeAHeavyOneEnds) {
  ServerProcess server({"--threads", "1", "--quiet"});
  ASSERT_FALSE(server.endpoint().empty()) << server.log();
  zmq::context_t context;
  TestClient heavy(&context, server.endpoint());
  TestClient light(&context, server.endpoint());
  v1::Request big = LongDemonstrate(200, 10.0);
  big.set_request_id(1);
  heavy.Send(big);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the heavy job is running
  for (int i = 0; i < 2; ++i) {
    light.Send(LongDemonstrate(1, 0.5));
    const std::optional<v1::Reply> small = light.Receive(milliseconds(60000));
    ASSERT_TRUE(small.has_value());
    ASSERT_FALSE(small->has_error()) << small->error().message();
    EXPECT_EQ(small->demonstrate().episodes_size(), 1);
    EXPECT_FALSE(heavy.Receive(milliseconds(0)).has_value())
        << "the 200-episode Demonstrate was answered before the light client's " << i;
  }
  const std::optional<v1::Reply> cut = heavy.Receive(milliseconds(120000));
  ASSERT_TRUE(cut.has_value());
  ASSERT_FALSE(cut->has_error()) << cut->error().message();
  EXPECT_EQ(cut->demonstrate().episodes_size(), 200);
  // the same request on a server with nobody else: the same bytes
  ServerProcess alone({"--threads", "2", "--quiet"});
  TestClient again(&context, alone.endpoint());
  again.Send(big);
  const std::optional<v1::Reply> whole = again.Receive(milliseconds(120000));
  ASSERT_TRUE(whole.has_value());
  EXPECT_EQ(whole->SerializeAsString(), cut->SerializeAsString());
}

// ---------------------------------------------------------------- item: bounded Step

class StepBudgetTest : public ServerTest {};

TEST_F(StepBudgetTest, MakeBeyondMaxStepSubstepsIsRefusedNamingTheFlag) {
  ServerConfig config;
  config.max_step_substeps = 60000;
  config.max_batch = 10000;
  config.max_envs_per_client = 20000;
  auto client = StartAndConnect(config);
  // 6 envs x 10,000 substeps fit; 7 do not
  const v1::Reply fits = client->Call(FlexArmMake(6));
  ExpectOk(fits);
  ExpectError(client->Call(FlexArmMake(7)), v1::Error::RESOURCE_EXHAUSTED,
              "70000 substeps exceeds the server's limit of 60000 per Step "
              "(--max-step-substeps)");
  // default physics: CartPole's 10 substeps a step
  ExpectError(client->Call(Make(kEnv, 6001, 1)), v1::Error::RESOURCE_EXHAUSTED,
              "--max-step-substeps");
  ExpectOk(client->Call(Make(kEnv, 6000, 1)));
  // ListEnvs reports the limit
  EXPECT_EQ(client->Call(ListEnvs()).list_envs().limits().max_step_substeps(), 60000u);
  ExpectServing(client.get());
}

TEST_F(StepBudgetTest, ListEnvsReportsTheMemoryBoundsOfTheSharedServer) {
  ServerConfig config;
  config.max_unread_reply_bytes = 3u << 20;
  config.max_unread_reply_bytes_total = 5u << 20;
  config.max_queued_request_bytes = 7u << 20;
  auto client = StartAndConnect(config);
  const v1::Limits limits = client->Call(ListEnvs()).list_envs().limits();
  EXPECT_EQ(limits.max_unread_reply_bytes(), 3u << 20);
  EXPECT_EQ(limits.max_unread_reply_bytes_total(), 5u << 20);
  EXPECT_EQ(limits.max_queued_request_bytes(), 7u << 20);
}

TEST_F(StepBudgetTest, DefaultBoundsTheCostliestStepAndIsChecked) {
  EXPECT_EQ(ServerConfig().max_step_substeps, 524288);
  ServerConfig bad;
  bad.max_step_substeps = 0;
  Server server(bad, BuiltinEnvs());
  try {
    server.Start();
    FAIL() << "a zero --max-step-substeps was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--max-step-substeps"), std::string::npos) << e.what();
  }
}

// ---------------------------------------------------------------- item: churn

// Clients that Make and vanish (the socket closed without a Close) hold
// their slots only until a live client needs one.
TEST(ChurnTest, GoneClientsAreEvictedOldestFirstBeforeALiveClientIsRefused) {
  ServerProcess server({"--threads", "1", "--max-clients", "8", "--disconnect-grace-s", "30"});
  ASSERT_FALSE(server.endpoint().empty()) << server.log();
  zmq::context_t context;
  for (int i = 0; i < 8; ++i) {
    TestClient vanishing(&context, server.endpoint());
    ASSERT_FALSE(vanishing.Call(Make(kEnv, 1, i)).has_error());
  }  // each socket closes here, its handle stays
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  TestClient newcomer(&context, server.endpoint());
  const v1::Reply made = newcomer.Call(Make(kEnv, 1, 100));
  EXPECT_FALSE(made.has_error()) << made.error().message();
  EXPECT_TRUE(server.ReadUntil("evicted", seconds(5))) << server.log();
  EXPECT_NE(server.log().find("at --max-clients 8"), std::string::npos) << server.log();

  // churn: 40 clients a second for 3 s, each Make succeeds
  const auto churn_end = Clock::now() + seconds(3);
  int churned = 0;
  auto next = Clock::now();
  while (Clock::now() < churn_end) {
    TestClient vanishing(&context, server.endpoint());
    const v1::Reply reply = vanishing.Call(Make(kEnv, 1, 1000 + churned));
    EXPECT_FALSE(reply.has_error()) << "client " << churned << ": " << reply.error().message();
    ++churned;
    next += std::chrono::milliseconds(25);
    std::this_thread::sleep_until(next);
  }
  EXPECT_GE(churned, 40);

  // live holders are never evicted: 7 more live clients fill the slots
  // (the newcomer holds one), the next is refused
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  std::vector<std::unique_ptr<TestClient>> live;
  for (int i = 0; i < 7; ++i) {
    live.push_back(std::make_unique<TestClient>(&context, server.endpoint()));
    const v1::Reply reply = live.back()->Call(Make(kEnv, 1, 200 + i));
    ASSERT_FALSE(reply.has_error()) << reply.error().message();
  }
  TestClient refused(&context, server.endpoint());
  const v1::Reply no = refused.Call(Make(kEnv, 1, 300));
  ASSERT_TRUE(no.has_error());
  EXPECT_EQ(no.error().code(), v1::Error::RESOURCE_EXHAUSTED);
  EXPECT_NE(no.error().message().find("--max-clients 8"), std::string::npos)
      << no.error().message();
  // the live clients' handles still serve
  for (auto& client : live) EXPECT_TRUE(client->Call(Ping()).has_pong());
  EXPECT_FALSE(newcomer.Call(Reset(made.make().handle())).has_error());
}

// Default flags (--max-clients 256, a 30 s disconnect grace): 40 clients a
// second for 10 s (400 clients, so the slots fill after 6.4 s) Make and
// vanish; every new client's Make succeeds.
TEST(ChurnTest, FortyClientsASecondForTenSecondsEachMakeSucceeds) {
  ServerProcess server({"--threads", "1"});
  ASSERT_FALSE(server.endpoint().empty()) << server.log();
  zmq::context_t context;
  const auto churn_end = Clock::now() + seconds(10);
  int churned = 0, failed = 0;
  auto next = Clock::now();
  while (Clock::now() < churn_end) {
    TestClient vanishing(&context, server.endpoint());
    const v1::Reply reply = vanishing.Call(Make(kEnv, 1, 1000 + churned));
    if (reply.has_error()) {
      ++failed;
      ADD_FAILURE() << "client " << churned << ": " << reply.error().message();
    }
    ++churned;
    next += std::chrono::milliseconds(25);
    std::this_thread::sleep_until(next);
  }
  EXPECT_GE(churned, 300) << "the loop fell behind 40 clients a second";
  EXPECT_EQ(failed, 0);
  if (churned > 256) {
    EXPECT_TRUE(server.ReadUntil("evicted", seconds(5))) << server.log();
  }
}

TEST(ChurnTest, GoneClientsAreEvictedAtMaxEnvsTotal) {
  ServerProcess server({"--threads", "1", "--max-envs-total", "16", "--disconnect-grace-s", "30"});
  ASSERT_FALSE(server.endpoint().empty()) << server.log();
  zmq::context_t context;
  for (int i = 0; i < 2; ++i) {
    TestClient vanishing(&context, server.endpoint());
    ASSERT_FALSE(vanishing.Call(Make(kEnv, 8, i)).has_error());
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  TestClient live(&context, server.endpoint());
  const v1::Reply made = live.Call(Make(kEnv, 12, 100));
  EXPECT_FALSE(made.has_error()) << made.error().message();
  // both gone clients had to go (oldest first), for 12 envs
  EXPECT_TRUE(server.ReadUntil("at --max-envs-total 16", seconds(5))) << server.log();
  server.ReadUntil("no such marker", std::chrono::milliseconds(200));
  EXPECT_EQ(Count(server.log(), "evicted"), 2u) << server.log();
  // now a live holder has them: another live client is refused
  TestClient other(&context, server.endpoint());
  const v1::Reply no = other.Call(Make(kEnv, 8, 300));
  ASSERT_TRUE(no.has_error());
  EXPECT_NE(no.error().message().find("--max-envs-total"), std::string::npos);
}

// ---------------------------------------------------------------- item: enums and seeds

class RequestCheckTest : public ServerTest {};

v1::Request Demonstrate(uint64_t seed, uint32_t episodes, uint32_t first_episode = 0) {
  v1::Request request;
  v1::Demonstrate* d = request.mutable_demonstrate();
  d->set_env_id(kEnv);
  d->set_teacher_id("bangbang-pd");
  d->set_episodes(episodes);
  d->set_first_episode(first_episode);
  d->set_duration_s(0.05);
  d->set_seed(seed);
  return request;
}

TEST_F(RequestCheckTest, UndefinedInitModeIsRefusedNamingTheValidValues) {
  auto client = Connect();
  v1::Request request = Demonstrate(1, 1);
  request.mutable_demonstrate()->set_init_mode(static_cast<v1::Demonstrate::InitMode>(7));
  ExpectError(client->Call(request), v1::Error::INVALID_ARGUMENT,
              "Demonstrate.init_mode = 7 is not a defined value; valid values: INIT_FIXED (0), "
              "INIT_RANDOM (1), INIT_EXPLICIT (2)");
  for (const auto mode : {v1::Demonstrate::INIT_FIXED, v1::Demonstrate::INIT_RANDOM}) {
    request.mutable_demonstrate()->set_init_mode(mode);
    ExpectOk(client->Call(request));
  }
}

TEST_F(RequestCheckTest, SeedRangesThatWrapPast2To64AreRefused) {
  auto client = Connect();
  // Make: env i's stream starts at seed + i
  ExpectError(client->Call(Make(kEnv, 2, kMaxSeed)), v1::Error::INVALID_ARGUMENT,
              "Make.seed = 18446744073709551615 with 2 envs");
  ExpectError(client->Call(Make(kEnv, 2, kMaxSeed)), v1::Error::INVALID_ARGUMENT,
              "use a seed of at most 2^64 - 2 = 18446744073709551614");
  ExpectOk(client->Call(Make(kEnv, 1, kMaxSeed)));
  const uint64_t handle = MakeHandle(client.get(), 2, kMaxSeed - 1);
  // Reset with one seed: env i gets seed + i
  ExpectError(client->Call(Reset(handle, {kMaxSeed})), v1::Error::INVALID_ARGUMENT,
              "Reset.seeds[0]");
  ExpectOk(client->Call(Reset(handle, {kMaxSeed - 1})));
  // Demonstrate: episode k = first_episode + i gets seed + k
  ExpectError(client->Call(Demonstrate(kMaxSeed - 1, 3)), v1::Error::INVALID_ARGUMENT,
              "Demonstrate.seed");
  ExpectError(client->Call(Demonstrate(kMaxSeed - 2, 1, 3)), v1::Error::INVALID_ARGUMENT,
              "past 2^64 - 1");
  const v1::Reply last = client->Call(Demonstrate(kMaxSeed - 2, 3));
  ExpectOk(last);
  ASSERT_EQ(last.demonstrate().episodes_size(), 3);
  EXPECT_EQ(last.demonstrate().episodes(2).seed(), kMaxSeed);
  // Evaluate: grid36 episode k gets seed + k, random:N,SEED gets SEED + k
  v1::Request evaluate;
  evaluate.mutable_evaluate()->set_env_id(kEnv);
  evaluate.mutable_evaluate()->set_teacher_id("bangbang-pd");
  evaluate.mutable_evaluate()->set_duration_s(0.05);
  evaluate.mutable_evaluate()->set_protocol("grid36");
  evaluate.mutable_evaluate()->set_seed(kMaxSeed - 10);
  ExpectError(client->Call(evaluate), v1::Error::INVALID_ARGUMENT, "Evaluate.seed");
  evaluate.mutable_evaluate()->set_protocol("random:3,18446744073709551614");
  evaluate.mutable_evaluate()->set_seed(0);
  ExpectError(client->Call(evaluate), v1::Error::INVALID_ARGUMENT, "Evaluate.protocol");
  evaluate.mutable_evaluate()->set_protocol("random:3,18446744073709551613");
  ExpectOk(client->Call(evaluate));
}

}  // namespace
}  // namespace server_test
}  // namespace demogym
