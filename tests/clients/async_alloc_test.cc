// The asynchronous hot path allocates nothing of its own once its buffers
// have their sizes (docs/design.md §2.5.1): malloc, calloc and realloc are
// counted on the test's thread while RemoteVectorEnv::StepAsync/StepWait and
// RemoteEnvPool::Send/Recv run against a server on tcp://127.0.0.1:* (its
// threads are not counted). What remains is ZeroMQ's copy of each request
// sent (one message per slice, as for a synchronous Step) and, now and
// then, a chunk of ZeroMQ's pipes.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cstddef>
#include <memory>
#include <numeric>
#include <vector>

#include "clients/cpp/client.h"
#include "tests/clients/loopback_server.h"

extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* pointer, std::size_t size);
}

namespace {
thread_local bool counting = false;
thread_local long allocations = 0;
}  // namespace

extern "C" {
void* malloc(std::size_t size) {
  if (counting) ++allocations;
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) {
  if (counting) ++allocations;
  return __libc_calloc(count, size);
}
void* realloc(void* pointer, std::size_t size) {
  if (counting) ++allocations;
  return __libc_realloc(pointer, size);
}
}

namespace demogym {
namespace {

constexpr char kCartPole[] = "CartPoleSwingUp-v0";
constexpr int kSteps = 60;
constexpr int kEnvs = 16;

// Allocations on this thread while `body` runs.
template <typename Body>
long CountAllocations(Body body) {
  allocations = 0;
  counting = true;
  body();
  counting = false;
  return allocations;
}

using AsyncAllocTest = LoopbackClientTest;

TEST_F(AsyncAllocTest, StepAsyncAndStepWaitAllocateOnlyZeroMQsMessages) {
  // about 0.1 s
  RemoteVectorEnv envs(client_.get(), kCartPole, kEnvs, Options(), 0, kEnvs / 2);
  envs.Reset({0});
  const Eigen::MatrixXd actions = Eigen::MatrixXd::Constant(kEnvs, 1, 2.0);
  for (int warm = 0; warm < 3; ++warm) {
    envs.StepAsync(actions);
    envs.StepWait();
  }
  const long counted = CountAllocations([&] {
    for (int t = 0; t < kSteps; ++t) {
      envs.StepAsync(actions);
      envs.StepWait();
    }
  });
  // two slices: ZeroMQ copies two requests a step; anything of ours (the
  // 32 Info vectors, the results, the requests) would be many more
  EXPECT_LE(counted, 2 * kSteps + kSteps / 4)
      << counted << " allocations in " << kSteps << " steps of 2 slices";

  // the synchronous path of one handle, for contrast: it allocates its results
  RemoteVectorEnv one(client_.get(), kCartPole, kEnvs, Options(), 0);
  one.Reset({0});
  one.Step(actions);
  const long sync_counted = CountAllocations([&] {
    for (int t = 0; t < 10; ++t) one.Step(actions);
  });
  EXPECT_GT(sync_counted, 10 * kEnvs) << "the count sees no allocation at all";
}

TEST_F(AsyncAllocTest, EnvPoolSendAndRecvAllocateOnlyZeroMQsMessages) {
  // about 0.1 s: the double-buffered loop
  RemoteEnvPool pool(client_.get(), kCartPole, kEnvs, kEnvs / 2);
  pool.Reset({0});
  std::vector<int> all(kEnvs);
  std::iota(all.begin(), all.end(), 0);
  const Eigen::MatrixXd actions = Eigen::MatrixXd::Constant(kEnvs, 1, -1.0);
  const Eigen::MatrixXd half = actions.topRows(kEnvs / 2);
  pool.Send(actions, all);
  for (int warm = 0; warm < 6; ++warm) pool.Send(half, pool.Recv().env_ids);
  const long counted = CountAllocations([&] {
    for (int t = 0; t < kSteps; ++t) pool.Send(half, pool.Recv().env_ids);
  });
  EXPECT_LE(counted, kSteps + kSteps / 4)
      << counted << " allocations in " << kSteps << " half-steps";
  pool.Recv();
  pool.Recv();
}

}  // namespace
}  // namespace demogym
