// Where a Step's envs run (docs/design.md §2.9): a Step whose handle's
// previous Step was short runs on the front end's thread, every shard in
// turn, when nothing else waits; the first Step after a Reset and a long
// Step run on the workers that own the shards; a Step that turns out long
// on the front end is cut after a worker's slice and its rest runs on the
// workers. Seen through an env that records the thread it was made on and
// the thread each of its steps ran on.
#include <gtest/gtest.h>

#include <chrono>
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
};
std::mutex probe_mutex;
std::map<const void*, Threads> probes;
std::vector<const void*> probe_order;  // in the order the envs were made

// Cart-pole that records its threads; an action above 10 N makes its step
// take 2 ms of busy time (a Step far longer than the front end may run).
class ThreadProbeEnv : public CartPoleEnv {
 public:
  explicit ThreadProbeEnv(const Options& options) : CartPoleEnv(Task::kSwingUp, options) {
    std::lock_guard<std::mutex> lock(probe_mutex);
    probes[this].made_on = std::this_thread::get_id();
    probe_order.push_back(this);
  }
  ~ThreadProbeEnv() override {
    std::lock_guard<std::mutex> lock(probe_mutex);
    probes.erase(this);
  }

 protected:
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
    std::lock_guard<std::mutex> lock(probe_mutex);  // the registry's own env is gone
    probe_order.clear();
  }
  uint64_t MakeReset(int n) {
    const v1::Reply made = client_->Call(Make(kEnv, n, 1));
    EXPECT_FALSE(made.has_error()) << made.error().message();
    const uint64_t handle = made.make().handle();
    EXPECT_FALSE(client_->Call(Reset(handle)).has_error());
    return handle;
  }
  // the envs' threads, in the order they were made: the first env of a
  // Make is made on the front end (it checks the options), the others on
  // their shards' workers
  static std::vector<Threads> Snapshot() {
    std::lock_guard<std::mutex> lock(probe_mutex);
    std::vector<Threads> out;
    for (const void* p : probe_order) out.push_back(probes.at(p));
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
  std::vector<Threads> t = Snapshot();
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
  // then short Steps: all four envs on the front end
  int on_front_end = 0;
  for (int i = 0; i < 20; ++i) {
    StepOk(handle, std::vector<double>(4, 0.5));
    t = Snapshot();
    bool all = true;
    for (const Threads& env : t) all &= env.stepped_on == front_end;
    on_front_end += all;
  }
  // a Step measured longer than the bound on a loaded machine goes to the
  // workers once; most must not
  EXPECT_GE(on_front_end, 15) << "of 20 short Steps, " << on_front_end << " ran on the front end";
  // a new Reset: its first Step goes to the workers again
  ASSERT_FALSE(client_->Call(Reset(handle)).has_error());
  StepOk(handle, std::vector<double>(4, 0.0));
  t = Snapshot();
  EXPECT_EQ(t[1].stepped_on, worker_a);
  EXPECT_EQ(t[3].stepped_on, worker_b);
}

TEST_F(FrontEndStepTest, ALongStepStartedOnTheFrontEndIsCutAndFinishedOnTheWorkers) {
  const uint64_t handle = MakeReset(4);
  for (int i = 0; i < 5; ++i) StepOk(handle, std::vector<double>(4, 0.0));
  std::vector<Threads> t = Snapshot();
  const std::thread::id front_end = t[0].made_on;
  const std::thread::id worker_a = t[1].made_on, worker_b = t[3].made_on;
  ASSERT_EQ(t[3].stepped_on, front_end) << "the short Steps did not run on the front end";
  // every env's step now takes 2 ms: the front end runs env 0 (past its
  // budget), then hands env 1 to shard 0's worker and shard 1 to its own
  StepOk(handle, std::vector<double>(4, 15.0));
  t = Snapshot();
  EXPECT_EQ(t[0].stepped_on, front_end);
  EXPECT_EQ(t[1].stepped_on, worker_a);
  EXPECT_EQ(t[2].stepped_on, worker_b);
  EXPECT_EQ(t[3].stepped_on, worker_b);
  // the next Step follows a long one: all on the workers
  StepOk(handle, std::vector<double>(4, 15.0));
  t = Snapshot();
  EXPECT_EQ(t[0].stepped_on, worker_a);
  EXPECT_EQ(t[1].stepped_on, worker_a);
  EXPECT_EQ(t[2].stepped_on, worker_b);
}

}  // namespace
}  // namespace server_test
}  // namespace demogym
