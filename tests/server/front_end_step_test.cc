// Where a Step's envs run (docs/design.md §2.9): a Step whose handle's
// previous Step was short runs its first shard on the front end's thread
// (the others on their workers meanwhile) when nothing else waits; the
// first Step after a Reset and a Step after a long one run on the workers
// that own the shards; a shard that turns out long on the front end is cut
// after a worker's slice and its rest runs on its worker. Seen through an
// env that records the thread it was made on and the thread each of its
// steps ran on.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "envs/cartpole.h"
#include "proto/demogym.pb.h"
#include "server/server.h"
#include "tests/server/server_fixture.h"

namespace demogym {
namespace server_test {
namespace {

// the threads of every live ThreadProbeEnv: made on, last stepped on
struct Threads {
  std::thread::id made_on, stepped_on;
  int index = -1;  // in its handle: the cart position it was reset to, in dm
};
std::mutex probe_mutex;
std::map<const void*, Threads> probes;

// Cart-pole that records its threads; an action above 10 N makes its step
// take 2 ms of busy time (a Step far longer than the front end may run).
class ThreadProbeEnv : public CartPoleEnv {
 public:
  explicit ThreadProbeEnv(const Options& options) : CartPoleEnv(Task::kSwingUp, options) {
    std::lock_guard<std::mutex> lock(probe_mutex);
    probes[this].made_on = std::this_thread::get_id();
  }
  ~ThreadProbeEnv() override {
    std::lock_guard<std::mutex> lock(probe_mutex);
    probes.erase(this);
  }

 protected:
  void SetPlantState(const Eigen::Ref<const Eigen::VectorXd>& state) override {
    {
      std::lock_guard<std::mutex> lock(probe_mutex);
      probes[this].index = static_cast<int>(std::lround(state[0] * 10.0));
    }
    CartPoleEnv::SetPlantState(state);
  }
  void AdvancePlant(const Eigen::Ref<const Eigen::VectorXd>& action) override {
    {
      std::lock_guard<std::mutex> lock(probe_mutex);
      probes[this].stepped_on = std::this_thread::get_id();
    }
    if (action[0] > 10.0) {
      const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(2);
      while (std::chrono::steady_clock::now() < until) {
      }
    }
    CartPoleEnv::AdvancePlant(action);
  }
};

class FrontEndStepTest : public ::testing::Test {
 protected:
  // a 2-worker server whose CartPoleSwingUp-v0 is the probe; a Make of
  // `n` envs (2 shards), reset
  void SetUp() override {
    registry_.Add(kEnv, [](const Options& o) { return std::make_unique<ThreadProbeEnv>(o); });
    ServerConfig config;
    config.bind = "tcp://127.0.0.1:*";
    config.log = false;
    config.threads = 2;
    server_ = std::make_unique<Server>(config, registry_);
    server_->Start();
    client_ = std::make_unique<TestClient>(&context_, server_->endpoint());
  }
  // a Make of `n` envs, reset so that env i's cart is at i / 10 m (its index)
  uint64_t MakeReset(int n) {
    const v1::Reply made = client_->Call(Make(kEnv, n, 1));
    EXPECT_FALSE(made.has_error()) << made.error().message();
    const uint64_t handle = made.make().handle();
    ResetOk(handle, n);
    return handle;
  }
  void ResetOk(uint64_t handle, int n) {
    std::vector<std::vector<double>> states;
    for (int i = 0; i < n; ++i) states.push_back({0.1 * i, 0.0, 3.0, 0.0});
    const v1::Reply reply = client_->Call(Reset(handle, {}, states));
    ASSERT_FALSE(reply.has_error()) << reply.error().message();
  }
  // the threads of the handle's envs, by index: env 0 is made on the front
  // end (a Make's first env checks the options), the others on their
  // shards' workers
  static std::vector<Threads> Snapshot(int n) {
    std::lock_guard<std::mutex> lock(probe_mutex);
    std::vector<Threads> out(n);
    for (const auto& entry : probes) {
      if (entry.second.index >= 0 && entry.second.index < n) out[entry.second.index] = entry.second;
    }
    return out;
  }
  void StepOk(uint64_t handle, const std::vector<double>& actions) {
    const v1::Reply reply = client_->Call(Step(handle, actions));
    ASSERT_FALSE(reply.has_error()) << reply.error().message();
  }

  EnvRegistry registry_;
  zmq::context_t context_;
  std::unique_ptr<Server> server_;
  std::unique_ptr<TestClient> client_;
};

TEST_F(FrontEndStepTest, ShortStepsRunOnTheFrontEndAfterAFirstStepOnTheWorkers) {
  // 4 envs: shard 0 = envs 0, 1 on one worker, shard 1 = envs 2, 3 on the other
  const uint64_t handle = MakeReset(4);
  StepOk(handle, std::vector<double>(4, 0.0));
  std::vector<Threads> t = Snapshot(4);
  ASSERT_EQ(t.size(), 4u);
  // the first Step after a Reset: each shard on its own worker
  const std::thread::id front_end = t[0].made_on;
  const std::thread::id worker_a = t[1].made_on, worker_b = t[3].made_on;
  EXPECT_NE(worker_a, worker_b);
  EXPECT_NE(front_end, worker_a);
  EXPECT_NE(front_end, worker_b);
  EXPECT_EQ(t[0].stepped_on, worker_a);
  EXPECT_EQ(t[1].stepped_on, worker_a);
  EXPECT_EQ(t[3].stepped_on, worker_b);
  // then short Steps: shard 0 on the front end, shard 1 on its worker
  int on_front_end = 0;
  for (int i = 0; i < 20; ++i) {
    StepOk(handle, std::vector<double>(4, 0.5));
    t = Snapshot(4);
    on_front_end += t[0].stepped_on == front_end && t[1].stepped_on == front_end &&
                    t[2].stepped_on == worker_b && t[3].stepped_on == worker_b;
  }
  // a Step measured longer than the bound on a loaded machine goes to the
  // workers once; most must not
  EXPECT_GE(on_front_end, 15) << "of 20 short Steps, " << on_front_end << " ran on the front end";
  // a new Reset: its first Step goes to the workers again
  ResetOk(handle, 4);
  StepOk(handle, std::vector<double>(4, 0.0));
  t = Snapshot(4);
  EXPECT_EQ(t[1].stepped_on, worker_a);
  EXPECT_EQ(t[3].stepped_on, worker_b);
}

TEST_F(FrontEndStepTest, ALongStepStartedOnTheFrontEndIsCutAndFinishedOnTheWorkers) {
  const uint64_t handle = MakeReset(4);
  for (int i = 0; i < 5; ++i) StepOk(handle, std::vector<double>(4, 0.0));
  std::vector<Threads> t = Snapshot(4);
  const std::thread::id front_end = t[0].made_on;
  const std::thread::id worker_a = t[1].made_on, worker_b = t[3].made_on;
  ASSERT_EQ(t[1].stepped_on, front_end) << "the short Steps did not run on the front end";
  // every env's step now takes 2 ms: shard 1 goes to its worker, the front
  // end runs env 0 (past its budget), then hands env 1 to shard 0's worker
  StepOk(handle, std::vector<double>(4, 15.0));
  t = Snapshot(4);
  EXPECT_EQ(t[0].stepped_on, front_end);
  EXPECT_EQ(t[1].stepped_on, worker_a);
  EXPECT_EQ(t[2].stepped_on, worker_b);
  EXPECT_EQ(t[3].stepped_on, worker_b);
  // the next Step follows a long one: all on the workers
  StepOk(handle, std::vector<double>(4, 15.0));
  t = Snapshot(4);
  EXPECT_EQ(t[0].stepped_on, worker_a);
  EXPECT_EQ(t[1].stepped_on, worker_a);
  EXPECT_EQ(t[2].stepped_on, worker_b);
}

}  // namespace
}  // namespace server_test
}  // namespace demogym
