// Asynchronous vector steps (docs/design.md §2.5.1) against real servers on
// tcp://127.0.0.1:*: RemoteVectorEnv::StepAsync/StepWait and RemoteEnvPool's
// Send/Recv give byte for byte the results of one handle whatever order the
// slices' replies come in (one half on a demogym-server process that is
// stopped with SIGSTOP for 50 ms), retries of replies lost mid-flight, a
// server killed with two slices in flight, the double-buffered loop, the
// errors, and the server computing two handles' Steps as they arrive.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Core>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "clients/cpp/client.h"
#include "clients/cpp/step_reply_reader.h"
#include "core/status.h"
#include "tests/clients/loopback_server.h"

namespace demogym {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

constexpr char kHome[] = "CartPoleSwingUpHome-v0";  // terminates off the track
constexpr char kCartPole[] = "CartPoleSwingUp-v0";  // never terminates
constexpr int kEnvs = 8;
constexpr int kHalf = 4;

// Short episodes, so that autoresets happen within the tests' steps.
Options ShortEpisodes() {
  Options options;
  options["max_episode_steps"] = 25.0;
  return options;
}

// The action of env i at its step t: deterministic, large enough that
// carts leave the track now and then.
double ActionOf(int env, int t) { return ((env * 7 + t * 3) % 11 - 5) * 4.0; }

Eigen::MatrixXd ActionsAt(int t, int num_envs = kEnvs) {
  Eigen::MatrixXd actions(num_envs, 1);
  for (int i = 0; i < num_envs; ++i) actions(i, 0) = ActionOf(i, t);
  return actions;
}

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

// Env `env` of `got` (row `row`) equals env `env` of `want` byte for byte:
// observation, reward, flags and every info field.
void ExpectSameEnv(const RemoteVectorEnv::StepResult& want, int env,
                   const RemoteVectorEnv::StepResult& got, int row, const std::string& where) {
  SCOPED_TRACE(where + ", env " + std::to_string(env));
  const Eigen::VectorXd want_obs = want.obs.row(env);
  const Eigen::VectorXd got_obs = got.obs.row(row);
  ASSERT_EQ(want_obs.size(), got_obs.size());
  EXPECT_EQ(std::memcmp(want_obs.data(), got_obs.data(), 8 * want_obs.size()), 0);
  EXPECT_EQ(std::memcmp(&want.rewards[env], &got.rewards[row], 8), 0);
  EXPECT_EQ(want.terminated[env], got.terminated[row]);
  EXPECT_EQ(want.truncated[env], got.truncated[row]);
  const StepInfo& a = want.infos[env];
  const StepInfo& b = got.infos[row];
  EXPECT_EQ(a.autoreset, b.autoreset);
  EXPECT_EQ(a.episode_seed, b.episode_seed);
  EXPECT_EQ(a.elapsed_steps, b.elapsed_steps);
  EXPECT_EQ(a.action_clipped, b.action_clipped);
  EXPECT_EQ(a.has_success, b.has_success);
  EXPECT_EQ(a.success, b.success);
  EXPECT_EQ(a.state, b.state);
  EXPECT_EQ(a.applied_action, b.applied_action);
}

// Expects `body` to throw an Error of `code` whose message holds `words`.
template <typename Body>
void ExpectError(ErrorCode code, const std::string& words, Body body) {
  try {
    body();
    ADD_FAILURE() << "expected " << ErrorCodeName(code) << " naming '" << words << "'";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), code) << e.what();
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
  }
}

// demogym-server as a child process on tcp://127.0.0.1:*, killed when it goes.
class ServerProcess {
 public:
  ServerProcess() {
    int fds[2];
    EXPECT_EQ(pipe(fds), 0);
    pid_ = fork();
    if (pid_ == 0) {
      dup2(fds[1], 2);
      close(fds[0]);
      execl(DEMOGYM_SERVER_PATH, DEMOGYM_SERVER_PATH, "--bind", "tcp://127.0.0.1:*", "--threads",
            "1", "--quiet", static_cast<char*>(nullptr));
      _exit(127);
    }
    close(fds[1]);
    std::string text;
    char buffer[256];
    ssize_t n = 0;
    while (text.find('\n') == std::string::npos && (n = read(fds[0], buffer, sizeof(buffer))) > 0) {
      text.append(buffer, n);
    }
    stderr_fd_ = fds[0];  // open while it runs (a write to a closed pipe would stop it)
    const size_t at = text.find("listening on ");
    if (at == std::string::npos) {
      ADD_FAILURE() << "demogym-server did not start: " << text;
    } else {
      endpoint_ = text.substr(at + 13, text.find('\n', at) - at - 13);
    }
  }
  ~ServerProcess() {
    Kill();
    close(stderr_fd_);
  }
  // kill(2) returns before a SIGSTOP has stopped the process, so for SIGSTOP
  // this waits until every thread of it is stopped (state 'T' in
  // /proc/PID/task/TID/stat): only then can no reply of it come.
  void Signal(int signal) const {
    kill(pid_, signal);
    if (signal != SIGSTOP) return;
    const std::string tasks = "/proc/" + std::to_string(pid_) + "/task";
    for (int tries = 0; tries < 2000; ++tries) {
      bool all_stopped = true;
      for (const auto& task : std::filesystem::directory_iterator(tasks)) {
        std::ifstream stat(task.path() / "stat");
        std::string line;
        std::getline(stat, line);
        const size_t paren = line.rfind(')');
        if (paren == std::string::npos || paren + 2 >= line.size() || line[paren + 2] != 'T') {
          all_stopped = false;
          break;
        }
      }
      if (all_stopped) return;
      std::this_thread::sleep_for(std::chrono::microseconds(100));
    }
    ADD_FAILURE() << "server " << pid_ << " did not stop within 0.2 s of SIGSTOP";
  }
  void Kill() {
    if (pid_ <= 0) return;
    kill(pid_, SIGKILL);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
  }
  const std::string& endpoint() const { return endpoint_; }

 private:
  pid_t pid_ = -1;
  int stderr_fd_ = -1;
  std::string endpoint_;
};

// Stops `server` now and lets it go on after 50 ms, on a thread of its own.
std::thread StopFor50ms(const ServerProcess& server) {
  server.Signal(SIGSTOP);
  return std::thread([&server] {
    std::this_thread::sleep_for(milliseconds(50));
    server.Signal(SIGCONT);
  });
}

// Two server processes; the async envs have one half on each ("A,B": Make
// goes round-robin), the reference one handle of all envs on A.
class AsyncTwoServersTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_FALSE(a_.endpoint().empty());
    ASSERT_FALSE(b_.endpoint().empty());
    reference_client_ = std::make_unique<Client>(a_.endpoint());
    both_ = std::make_unique<Client>(a_.endpoint() + "," + b_.endpoint());
  }
  ServerProcess a_, b_;
  std::unique_ptr<Client> reference_client_, both_;
};

TEST_F(AsyncTwoServersTest, StepWaitIsByteIdenticalToOneHandleWhateverHalfIsSlow) {
  // 40 steps (about 0.3 s: six of them wait 50 ms for a stopped half)
  RemoteVectorEnv reference(reference_client_.get(), kHome, kEnvs, ShortEpisodes(), 11);
  RemoteVectorEnv halves(both_.get(), kHome, kEnvs, ShortEpisodes(), 11, kHalf);
  ASSERT_EQ(halves.num_slices(), 2);
  const RemoteVectorEnv::ResetResult want_reset = reference.Reset({5});
  const RemoteVectorEnv::ResetResult got_reset = halves.Reset({5});
  EXPECT_EQ(want_reset.obs, got_reset.obs);
  for (int i = 0; i < kEnvs; ++i) {
    EXPECT_EQ(want_reset.infos[i].episode_seed, got_reset.infos[i].episode_seed);
  }
  int autoresets = 0;
  for (int t = 0; t < 40; ++t) {
    const RemoteVectorEnv::StepResult want = reference.Step(ActionsAt(t));
    std::thread resume;
    if (t % 7 == 3) resume = StopFor50ms(b_);  // the second half comes last
    if (t % 7 == 5) resume = StopFor50ms(a_);  // the first half comes last
    halves.StepAsync(ActionsAt(t));
    const RemoteVectorEnv::StepResult& got = halves.StepWait();
    if (resume.joinable()) resume.join();
    for (int i = 0; i < kEnvs; ++i) {
      ExpectSameEnv(want, i, got, i, "step " + std::to_string(t));
      autoresets += got.infos[i].autoreset ? 1 : 0;
    }
  }
  EXPECT_GT(autoresets, 0) << "no episode ended within the steps: the test checks too little";
}

TEST_F(AsyncTwoServersTest, EnvPoolRecvReturnsTheHalfThatFinishedFirst) {
  // the double-buffered loop, 30 half-steps each (about 0.3 s)
  RemoteVectorEnv reference(reference_client_.get(), kHome, kEnvs, ShortEpisodes(), 3);
  RemoteEnvPool pool(both_.get(), kHome, kEnvs, kHalf, ShortEpisodes(), 3);
  reference.Reset({0});
  pool.Reset({0});
  std::vector<RemoteVectorEnv::StepResult> want;
  for (int t = 0; t < 30; ++t) want.push_back(reference.Step(ActionsAt(t)));

  // both halves in flight, the first half's server stopped: the second
  // half comes first
  std::vector<int> all = {7, 6, 5, 4, 3, 2, 1, 0};  // any order, rows follow
  Eigen::MatrixXd first(kEnvs, 1);
  for (int j = 0; j < kEnvs; ++j) first(j, 0) = ActionOf(all[j], 0);
  // the first half's server is stopped until the second half has come and
  // at least 50 ms have passed: only the second half can come first
  a_.Signal(SIGSTOP);
  Clock::time_point stopped = Clock::now();
  pool.Send(first, all);
  int expect_half = 1;  // the half that must come next (-1: either)
  int order_checked = 0;
  std::vector<int> steps_of_half = {0, 0};
  // The second half's last Send waits until the second stop: else, on a
  // loaded machine, it could finish all its steps while the first half is
  // still before its stop, and nothing but the stopped server's reply would
  // be left to come.
  Eigen::MatrixXd held_back;
  std::vector<int> held_back_ids;
  for (int received = 0; received < 60; ++received) {
    const RemoteEnvPool::Batch& got = pool.Recv();
    ASSERT_EQ(got.env_ids.size(), static_cast<size_t>(kHalf));
    const int half = got.env_ids[0] / kHalf;
    if (expect_half >= 0) {
      EXPECT_EQ(half, expect_half) << "the half of the stopped server came first";
      std::this_thread::sleep_until(stopped + milliseconds(50));
      a_.Signal(SIGCONT);
      expect_half = -1;
      ++order_checked;
    }
    const int t = steps_of_half[half]++;
    ASSERT_LT(t, 30);
    for (int j = 0; j < kHalf; ++j) {
      EXPECT_EQ(got.env_ids[j], half * kHalf + j);
      ExpectSameEnv(want[t], got.env_ids[j], got, j, "half-step " + std::to_string(t));
    }
    if (t + 1 == 30) continue;
    Eigen::MatrixXd next(kHalf, 1);
    for (int j = 0; j < kHalf; ++j) next(j, 0) = ActionOf(got.env_ids[j], t + 1);
    if (half == 1 && t + 2 == 30 && order_checked < 2) {
      held_back = next;
      held_back_ids = got.env_ids;
      continue;
    }
    if (half == 0 && order_checked == 1 && expect_half < 0 &&
        (t >= 10 || !held_back_ids.empty())) {  // this half waits on a stopped server
      a_.Signal(SIGSTOP);
      stopped = Clock::now();
      expect_half = 1;  // the second half is in flight, or goes now
      pool.Send(next, got.env_ids);
      if (!held_back_ids.empty()) pool.Send(held_back, held_back_ids);
      held_back_ids.clear();
      continue;
    }
    pool.Send(next, got.env_ids);
  }
  EXPECT_EQ(order_checked, 2);
  EXPECT_EQ(steps_of_half[0], 30);
  EXPECT_EQ(steps_of_half[1], 30);
}

TEST(AsyncServerKilled, TwoSlicesInFlightGiveTheUsualTimeoutError) {
  // about 0.6 s: two tries of 0.3 s
  ServerProcess server;
  ClientConfig config;
  config.timeout_s = 0.3;
  config.max_tries = 2;
  Client client(server.endpoint(), config);
  RemoteVectorEnv envs(&client, kHome, kEnvs, Options(), 0, kHalf);
  envs.Reset({0});
  envs.Step(ActionsAt(0));
  server.Signal(SIGSTOP);  // the Steps below stay unanswered ...
  envs.StepAsync(ActionsAt(1));
  server.Kill();  // ... and the server goes with both in flight
  const Clock::time_point start = Clock::now();
  try {
    envs.StepWait();
    FAIL() << "expected a TimeoutError";
  } catch (const TimeoutError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(server.endpoint()), std::string::npos) << message;
    EXPECT_NE(message.find("2 tries"), std::string::npos) << message;
    EXPECT_NE(message.find("is demogym-server running?"), std::string::npos) << message;
  }
  EXPECT_GE(Seconds(start), 0.55);
  EXPECT_LT(Seconds(start), 3.0);
  ExpectError(ErrorCode::kFailedPrecondition, "cannot be used any more",
              [&] { envs.StepAsync(ActionsAt(2)); });
}

// An in-process server that drops chosen Step replies (kept in its reply
// cache) and a client with 0.3 s tries.
class AsyncRetryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ServerConfig config;
    config.drop_reply_for_testing = [this](const v1::Request& request) {
      if (!request.has_step()) return false;
      const uint64_t handle = request.step().handle();
      for (int k = 0; k < 2; ++k) {
        if (drop_[k].load() == handle && handle != 0) {
          drop_[k] = 0;  // once
          dropped_.fetch_add(1);
          return true;
        }
      }
      return false;
    };
    server_ = StartLoopbackServer(config);
    ClientConfig client_config;
    client_config.timeout_s = 0.3;
    client_ = std::make_unique<Client>(server_->endpoint(), client_config);
  }
  void TearDown() override {
    client_.reset();
    server_->Stop();
  }
  std::atomic<uint64_t> drop_[2] = {{0}, {0}};
  std::atomic<int> dropped_{0};
  std::unique_ptr<Server> server_;
  std::unique_ptr<Client> client_;
};

TEST_F(AsyncRetryTest, LostRepliesMidFlightAreRetriedAndAppliedOnce) {
  // about 0.7 s: two retried steps
  RemoteVectorEnv reference(client_.get(), kHome, kEnvs, ShortEpisodes(), 9);
  RemoteVectorEnv halves(client_.get(), kHome, kEnvs, ShortEpisodes(), 9, kHalf);
  reference.Reset({1});
  halves.Reset({1});
  // the second slice's next reply is lost; then both slices' replies
  const std::vector<std::vector<int>> lost = {{1}, {0, 1}, {}};
  for (int t = 0; t < 3; ++t) {
    for (int k : lost[t]) drop_[k] = halves.handle() + k;  // slice k's handle
    const int dropped_before = dropped_.load();
    const Clock::time_point start = Clock::now();
    halves.StepAsync(ActionsAt(t));
    const RemoteVectorEnv::StepResult& got = halves.StepWait();
    const double elapsed = Seconds(start);
    EXPECT_EQ(dropped_.load() - dropped_before, static_cast<int>(lost[t].size()));
    if (!lost[t].empty()) {
      EXPECT_GE(elapsed, 0.29) << "a lost reply cannot be answered before the retry";
    }
    const RemoteVectorEnv::StepResult want = reference.Step(ActionsAt(t));
    for (int i = 0; i < kEnvs; ++i) {
      // a Step run twice would be a step ahead of the reference
      ExpectSameEnv(want, i, got, i, "step " + std::to_string(t));
    }
  }
}

TEST_F(AsyncRetryTest, SynchronousCallMeanwhileKeepsTheSlicesReplies) {
  // a Step of another env of the same Client while both slices are in
  // flight reads their replies first; they are kept, not retried after the
  // 2 s timeout (about 0.05 s)
  ClientConfig config;
  config.timeout_s = 2.0;
  Client client(server_->endpoint(), config);
  RemoteVectorEnv halves(&client, kHome, kEnvs, Options(), 0, kHalf);
  RemoteEnv single(&client, kHome);
  halves.Reset({0});
  single.Reset(0);
  const Clock::time_point start = Clock::now();
  halves.StepAsync(ActionsAt(0));
  std::this_thread::sleep_for(milliseconds(20));  // the slices' replies are in
  single.Step(Eigen::VectorXd::Constant(1, 1.0));
  const RemoteVectorEnv::StepResult& got = halves.StepWait();
  EXPECT_LT(Seconds(start), 1.0) << "the slices' replies were dropped and retried";
  for (int i = 0; i < kEnvs; ++i) EXPECT_EQ(got.infos[i].elapsed_steps, 1);
}

TEST_F(AsyncRetryTest, SpreadRequestsMeanwhileKeepTheSlicesReplies) {
  // requests spread over the Client's servers (CallSpread, as a collection
  // or an evaluation sends them) while both slices are in flight read the
  // slices' replies first; they are kept, and with one try a dropped one
  // would be a timeout error after 2 s (about 0.05 s)
  ClientConfig config;
  config.timeout_s = 2.0;
  config.max_tries = 1;
  Client client(server_->endpoint(), config);
  RemoteVectorEnv halves(&client, kHome, kEnvs, Options(), 0, kHalf);
  halves.Reset({0});
  halves.StepAsync(ActionsAt(0));
  std::this_thread::sleep_for(milliseconds(20));  // the slices' replies are in
  int answered = 0;
  SpreadJob job;
  job.count = 2;
  job.request = [](int) {
    v1::Request request;
    request.mutable_list_envs();
    return request;
  };
  job.timeout_s = [](int) { return 2.0; };
  job.on_reply = [&](int, const v1::Reply& reply, int) { answered += reply.has_list_envs(); };
  client.CallSpread(job);
  EXPECT_EQ(answered, 2);
  const RemoteVectorEnv::StepResult& got = halves.StepWait();
  for (int i = 0; i < kEnvs; ++i) EXPECT_EQ(got.infos[i].elapsed_steps, 1);
}

using AsyncErrorsTest = LoopbackClientTest;

TEST_F(AsyncErrorsTest, ClearErrors) {
  // about 0.1 s
  Client* c = client_.get();
  ExpectError(ErrorCode::kInvalidArgument, "must divide num_envs 8",
              [&] { RemoteVectorEnv(c, kCartPole, 8, Options(), 0, 3); });
  ExpectError(ErrorCode::kInvalidArgument, "do not autoreset",
              [&] { RemoteVectorEnv(c, kCartPole, 8, Options(), 0, 1); });
  ExpectError(ErrorCode::kInvalidArgument, "largest seed",
              [&] { RemoteVectorEnv(c, kCartPole, 8, Options(), ~uint64_t{0} - 3, 4); });

  RemoteVectorEnv halves(c, kCartPole, kEnvs, Options(), 0, kHalf);
  ExpectError(ErrorCode::kFailedPrecondition, "StepAsync(actions) first",
              [&] { halves.StepWait(); });
  ExpectError(ErrorCode::kInvalidArgument, "largest Reset seed",
              [&] { halves.Reset({~uint64_t{0} - 2}); });
  ExpectError(ErrorCode::kInvalidArgument, "num_envs = 8 seeds, got 3", [&] {
    halves.Reset({1, 2, 3});
  });
  // a Step before Reset: the server's error, with the slice named
  ExpectError(ErrorCode::kFailedPrecondition, "call Reset first",
              [&] { halves.Step(ActionsAt(0)); });
  halves.Reset({0});
  ExpectError(ErrorCode::kInvalidArgument, "num_envs x act_dim = 8 x 1",
              [&] { halves.StepAsync(ActionsAt(0, 4)); });
  halves.StepAsync(ActionsAt(0));
  ExpectError(ErrorCode::kFailedPrecondition, "already in flight",
              [&] { halves.StepAsync(ActionsAt(1)); });
  ExpectError(ErrorCode::kFailedPrecondition, "Reset while a step is in flight",
              [&] { halves.Reset({0}); });
  EXPECT_EQ(halves.StepWait().infos[5].elapsed_steps, 1);
  // a NaN action in one slice: its error, the other slice still gathered
  Eigen::MatrixXd bad = ActionsAt(1);
  bad(6, 0) = std::nan("");
  ExpectError(ErrorCode::kInvalidArgument, "slice 1 (envs 4..7)", [&] { halves.Step(bad); });
  // slice 0 stepped, slice 1 refused its Step whole (docs/design.md §2.7)
  const RemoteVectorEnv::StepResult after = halves.Step(ActionsAt(2));
  EXPECT_EQ(after.infos[0].elapsed_steps, 3);
  EXPECT_EQ(after.infos[4].elapsed_steps, 2);
  ExpectError(ErrorCode::kFailedPrecondition, "StepAsync(actions) first",
              [&] { halves.StepWait(); });
}

TEST_F(AsyncErrorsTest, EnvPoolErrors) {
  // about 0.1 s
  RemoteEnvPool pool(client_.get(), kCartPole, kEnvs, kHalf);
  pool.Reset({0});
  ExpectError(ErrorCode::kFailedPrecondition, "Send(actions, env_ids) first", [&] { pool.Recv(); });
  ExpectError(ErrorCode::kInvalidArgument, "slice 1 (envs 4..7) has 2 of its envs", [&] {
    pool.Send(ActionsAt(0, 6), {0, 1, 2, 3, 4, 5});
  });
  ExpectError(ErrorCode::kInvalidArgument, "env id 9 is out of range", [&] {
    pool.Send(ActionsAt(0, 4), {0, 1, 2, 9});
  });
  ExpectError(ErrorCode::kInvalidArgument, "env id 2 appears twice", [&] {
    pool.Send(ActionsAt(0, 4), {2, 1, 2, 3});
  });
  ExpectError(ErrorCode::kInvalidArgument, "one row of act_dim = 1 values per env id", [&] {
    pool.Send(ActionsAt(0, 3), {0, 1, 2, 3});
  });
  pool.Send(ActionsAt(0, 4), {3, 2, 1, 0});
  ExpectError(ErrorCode::kFailedPrecondition, "slice 0 (envs 0..3) already has a Step in flight",
              [&] {
                pool.Send(ActionsAt(0, 4), {0, 1, 2, 3});
              });
  const RemoteEnvPool::Batch& got = pool.Recv();
  EXPECT_EQ(got.env_ids, (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(got.infos[0].elapsed_steps, 1);
}

TEST(AsyncServer, TwoHandlesStepsAreComputedAsTheyArrive) {
  // about 0.2 s: a FlexArm-v0 Step of 10,000 substeps (about 0.1 s) and a
  // cart-pole Step in flight at once; the light one is answered first
  ServerConfig config;
  config.threads = 2;  // the two handles on two workers
  std::unique_ptr<Server> server = StartLoopbackServer(config);
  Client client(server->endpoint());
  Options heavy_options;
  heavy_options["segments"] = 16.0;
  heavy_options["physics_dt"] = 1e-6;
  const MadeHandle heavy = client.Make("FlexArm-v0", heavy_options, 1, 0);
  const MadeHandle light = client.Make(kHome, Options(), 1, 0);
  for (const MadeHandle* made : {&heavy, &light}) {
    v1::Request reset;
    reset.mutable_reset()->set_handle(made->handle);
    client.Call(reset);  // short: the front end spins on the next Step
  }
  PendingCall calls[2];
  v1::Request step;
  step.mutable_step()->set_handle(heavy.handle);
  step.mutable_step()->add_actions(1.0);
  step.mutable_step()->add_actions(1.0);
  client.Send(&step, &calls[0]);
  const Clock::time_point start = Clock::now();
  step.mutable_step()->set_handle(light.handle);
  step.mutable_step()->clear_actions();
  step.mutable_step()->add_actions(1.0);
  client.Send(&step, &calls[1]);
  PendingCall* pending[2] = {&calls[0], &calls[1]};
  WireReply wire;
  v1::Reply reply;
  const AsyncReply first = client.ReceiveAny(pending, 2, &wire, &reply);
  const double light_s = Seconds(start);
  const AsyncReply second = client.ReceiveAny(pending, 2, &wire, &reply);
  const double heavy_s = Seconds(start);
  EXPECT_EQ(first.index, 1) << "the light Step waited for the heavy one";
  EXPECT_EQ(second.index, 0);
  EXPECT_FALSE(first.parsed && reply.has_error());
  EXPECT_LT(light_s, heavy_s / 2) << "light " << light_s << " s, heavy " << heavy_s << " s";
  server->Stop();
}

}  // namespace
}  // namespace demogym
