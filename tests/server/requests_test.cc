// The request handlers over the wire (docs/design.md §2): Ping, ListEnvs,
// Make, Reset, Step, Close, sharding over the workers, and the checks that
// refuse a bad request before anything changes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "core/random.h"
#include "proto/demogym.pb.h"
#include "server/server.h"
#include "tests/server/server_fixture.h"

namespace demogym {
namespace server_test {
namespace {

// ---------------------------------------------------------------- basics

TEST_F(ServerTest, ListEnvsReportsSpecsAndLimits) {
  ServerConfig config;
  config.threads = 2;
  config.max_message_bytes = 123456;
  config.max_envs_per_client = 77;
  config.max_batch = 33;
  config.max_clients = 9;
  config.idle_expiry_s = 12.5;
  auto client = StartAndConnect(config);
  const v1::Reply reply = client->Call(ListEnvs());
  ExpectOk(reply);
  std::vector<std::string> ids;
  for (const v1::EnvSpec& spec : reply.list_envs().envs()) ids.push_back(spec.id());
  EXPECT_NE(std::find(ids.begin(), ids.end(), "CartPoleSwingUp-v0"), ids.end());
  EXPECT_NE(std::find(ids.begin(), ids.end(), "CartPoleSwingUpHome-v0"), ids.end());
  for (const v1::EnvSpec& spec : reply.list_envs().envs()) {
    if (spec.id().rfind("CartPole", 0) != 0) continue;
    const v1::Space& obs = spec.observation_space();
    EXPECT_EQ(obs.type(), "Box");
    EXPECT_EQ(obs.dtype(), "float64");
    ASSERT_EQ(obs.shape_size(), 1);
    EXPECT_EQ(obs.shape(0), 4u);
    EXPECT_EQ(obs.low_size(), 4);
    EXPECT_EQ(obs.high_size(), 4);
    EXPECT_EQ(obs.names_size(), 4);
    EXPECT_EQ(obs.units_size(), 4);
    const v1::Space& act = spec.action_space();
    ASSERT_EQ(act.shape_size(), 1);
    EXPECT_EQ(act.shape(0), 1u);
    EXPECT_EQ(act.low(0), -20.0);
    EXPECT_EQ(act.high(0), 20.0);
    EXPECT_EQ(spec.dt(), 0.01);
    EXPECT_EQ(spec.state_dim(), 4u);
    EXPECT_GT(spec.max_episode_steps(), 0u);
    bool has_max_steps = false;
    for (const v1::OptionSpec& option : spec.options()) {
      has_max_steps |= option.name() == "max_episode_steps";
    }
    EXPECT_TRUE(has_max_steps);
  }
  const v1::Limits& limits = reply.list_envs().limits();
  EXPECT_EQ(limits.max_message_bytes(), 123456u);
  EXPECT_EQ(limits.max_envs_per_client(), 77u);
  EXPECT_EQ(limits.max_batch(), 33u);
  EXPECT_EQ(limits.max_clients(), 9u);
  EXPECT_EQ(limits.threads(), 2u);
  EXPECT_EQ(limits.idle_expiry_s(), 12.5);
}

// ---------------------------------------------------------------- lifecycle

TEST_F(ServerTest, SingleHandleMakeResetStepClose) {
  auto client = Connect();
  const v1::Reply made = client->Call(Make(kEnv, 0, 5));
  ExpectOk(made);
  const uint64_t handle = made.make().handle();
  EXPECT_NE(handle, 0u);
  EXPECT_EQ(made.make().num_envs(), 1u);
  EXPECT_EQ(made.make().spec().id(), kEnv);

  const v1::Reply reset = client->Call(Reset(handle, {7}));
  ExpectOk(reset);
  ASSERT_EQ(reset.reset().obs_size(), 4);
  ASSERT_EQ(reset.reset().infos_size(), 1);
  EXPECT_EQ(reset.reset().infos(0).episode_seed(), 7u);
  EXPECT_EQ(reset.reset().infos(0).state_size(), 4);

  for (int k = 1; k <= 3; ++k) {
    const v1::Reply step = client->Call(Step(handle, {1.0}));
    ExpectOk(step);
    ASSERT_EQ(step.step().obs_size(), 4);
    ASSERT_EQ(step.step().rewards_size(), 1);
    ASSERT_EQ(step.step().terminated_size(), 1);
    ASSERT_EQ(step.step().truncated_size(), 1);
    ASSERT_EQ(step.step().infos_size(), 1);
    EXPECT_EQ(step.step().infos(0).elapsed_steps(), static_cast<uint32_t>(k));
    EXPECT_EQ(step.step().infos(0).episode_seed(), 7u);
    EXPECT_FALSE(step.step().infos(0).autoreset());
    ASSERT_EQ(step.step().infos(0).applied_action_size(), 1);
    EXPECT_EQ(step.step().infos(0).applied_action(0), 1.0);
  }
  // an action outside the Box is clipped, not refused
  const v1::Reply clipped = client->Call(Step(handle, {100.0}));
  ExpectOk(clipped);
  EXPECT_TRUE(clipped.step().infos(0).action_clipped());
  EXPECT_EQ(clipped.step().infos(0).applied_action(0), 20.0);

  ExpectOk(client->Call(Close(handle)));
  ExpectError(client->Call(Step(handle, {1.0})), v1::Error::NOT_FOUND);
  ExpectError(client->Call(Close(handle)), v1::Error::NOT_FOUND);
}

TEST_F(ServerTest, HandlesAreUnique) {
  auto client = Connect();
  const uint64_t a = MakeHandle(client.get(), 1, 0);
  const uint64_t b = MakeHandle(client.get(), 3, 0);
  EXPECT_NE(a, b);
  ExpectOk(client->Call(Close(a)));
  const uint64_t c = MakeHandle(client.get(), 1, 0);
  EXPECT_NE(c, a);
  EXPECT_NE(c, b);
}

class ShardingTest : public ServerTest, public ::testing::WithParamInterface<int> {};

// ---------------------------------------------------------------- sharding

TEST_P(ShardingTest, VectorHandleMatchesSingleHandles) {
  // 5 envs sharded over the workers give the numbers of 5 separate handles
  ServerConfig config;
  config.threads = GetParam();
  auto client = StartAndConnect(config);
  const std::vector<std::pair<std::string, double>> options = {{"sensor_noise_deg", 1.0},
                                                               {"actuator_noise_power", 0.1}};
  constexpr int kEnvs = 5;
  const v1::Reply made = client->Call(Make(kEnv, kEnvs, 100, options));
  ExpectOk(made);
  EXPECT_EQ(made.make().num_envs(), static_cast<uint32_t>(kEnvs));
  const uint64_t vec = made.make().handle();
  std::vector<uint64_t> singles;
  for (int i = 0; i < kEnvs; ++i) singles.push_back(MakeHandle(client.get(), 1, 100 + i, options));

  // reset without seeds: each env draws from its own seed stream
  const v1::Reply vec_reset = client->Call(Reset(vec));
  ExpectOk(vec_reset);
  ASSERT_EQ(vec_reset.reset().obs_size(), 4 * kEnvs);
  ASSERT_EQ(vec_reset.reset().infos_size(), kEnvs);
  for (int i = 0; i < kEnvs; ++i) {
    const v1::Reply single = client->Call(Reset(singles[i]));
    ExpectOk(single);
    EXPECT_EQ(std::vector<double>(vec_reset.reset().obs().begin() + 4 * i,
                                  vec_reset.reset().obs().begin() + 4 * i + 4),
              ToVector(single.reset().obs()))
        << "env " << i;
    EXPECT_EQ(vec_reset.reset().infos(i).episode_seed(), single.reset().infos(0).episode_seed());
    EXPECT_EQ(single.reset().infos(0).episode_seed(),
              Rng(100 + i, Stream::kEpisodeSeeds).NextU64());
  }

  for (int t = 0; t < 20; ++t) {
    std::vector<double> actions;
    for (int i = 0; i < kEnvs; ++i) actions.push_back(10.0 * std::sin(0.3 * t + i));
    const v1::Reply vec_step = client->Call(Step(vec, actions));
    ExpectOk(vec_step);
    ASSERT_EQ(vec_step.step().obs_size(), 4 * kEnvs);
    ASSERT_EQ(vec_step.step().rewards_size(), kEnvs);
    for (int i = 0; i < kEnvs; ++i) {
      const v1::Reply single = client->Call(Step(singles[i], {actions[i]}));
      ExpectOk(single);
      EXPECT_EQ(std::vector<double>(vec_step.step().obs().begin() + 4 * i,
                                    vec_step.step().obs().begin() + 4 * i + 4),
                ToVector(single.step().obs()))
          << "env " << i << " step " << t;
      EXPECT_EQ(vec_step.step().rewards(i), single.step().rewards(0));
      EXPECT_EQ(ToVector(vec_step.step().infos(i).state()),
                ToVector(single.step().infos(0).state()));
      EXPECT_EQ(ToVector(vec_step.step().infos(i).applied_action()),
                ToVector(single.step().infos(0).applied_action()));
    }
  }

  // one seed: env i gets seed + i, as a single handle reset with seed + i
  const v1::Reply seeded = client->Call(Reset(vec, {1000}));
  ExpectOk(seeded);
  for (int i = 0; i < kEnvs; ++i) {
    EXPECT_EQ(seeded.reset().infos(i).episode_seed(), 1000u + i);
    const v1::Reply single = client->Call(Reset(singles[i], {1000u + i}));
    EXPECT_EQ(std::vector<double>(seeded.reset().obs().begin() + 4 * i,
                                  seeded.reset().obs().begin() + 4 * i + 4),
              ToVector(single.reset().obs()));
  }
  // a seeded reset restarts the stream: the next unseeded reset is fixed
  const v1::Reply next = client->Call(Reset(vec));
  for (int i = 0; i < kEnvs; ++i) {
    EXPECT_EQ(next.reset().infos(i).episode_seed(), Rng(1000 + i, Stream::kEpisodeSeeds).NextU64());
  }
  // one seed per env
  const v1::Reply each = client->Call(Reset(vec, {9, 8, 7, 6, 5}));
  ExpectOk(each);
  for (int i = 0; i < kEnvs; ++i) EXPECT_EQ(each.reset().infos(i).episode_seed(), 9u - i);
}

// 1: all inline on the front end; 2: one worker thread; 3: uneven shards
INSTANTIATE_TEST_SUITE_P(Threads, ShardingTest, ::testing::Values(1, 2, 3));

// ---------------------------------------------------------------- episodes

TEST_F(ServerTest, SameSeedSameObservationsDifferentSeedDifferent) {
  auto client = Connect();
  const std::vector<std::pair<std::string, double>> noisy = {{"sensor_noise_deg", 1.0}};
  const uint64_t a = MakeHandle(client.get(), 1, 0, noisy);
  const uint64_t b = MakeHandle(client.get(), 1, 0, noisy);
  const uint64_t c = MakeHandle(client.get(), 1, 0, noisy);
  const v1::Reply ra = client->Call(Reset(a, {42}));
  const v1::Reply rb = client->Call(Reset(b, {42}));
  const v1::Reply rc = client->Call(Reset(c, {43}));
  ExpectOk(ra);
  ExpectOk(rc);
  EXPECT_EQ(ra.reset().obs().size(), 4);
  EXPECT_EQ(0, std::memcmp(ra.reset().obs().data(), rb.reset().obs().data(), 4 * sizeof(double)));
  EXPECT_NE(ToVector(ra.reset().obs()), ToVector(rc.reset().obs()));
  for (int t = 0; t < 10; ++t) {
    const v1::Reply sa = client->Call(Step(a, {5.0}));
    const v1::Reply sb = client->Call(Step(b, {5.0}));
    const v1::Reply sc = client->Call(Step(c, {5.0}));
    EXPECT_EQ(0, std::memcmp(sa.step().obs().data(), sb.step().obs().data(), 4 * sizeof(double)));
    EXPECT_NE(ToVector(sa.step().obs()), ToVector(sc.step().obs()));
  }
}

TEST_F(ServerTest, InitialStates) {
  auto client = Connect();
  const uint64_t single = MakeHandle(client.get(), 1, 0);
  const std::vector<double> start = {0.5, 0.0, 0.1, 0.0};
  const v1::Reply one = client->Call(Reset(single, {}, {start}));
  ExpectOk(one);
  EXPECT_EQ(ToVector(one.reset().infos(0).state()), start);
  EXPECT_EQ(ToVector(one.reset().obs()), start);  // no noise, theta in [0, 2 pi)

  const uint64_t vec = MakeHandle(client.get(), 3, 0);
  const v1::Reply all = client->Call(Reset(vec, {}, {start}));
  ExpectOk(all);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(ToVector(all.reset().infos(i).state()), start);
  const std::vector<std::vector<double>> starts = {{0, 0, 1, 0}, {0, 0, 2, 0}, {0, 0, 3, 0}};
  const v1::Reply each = client->Call(Reset(vec, {}, starts));
  ExpectOk(each);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(ToVector(each.reset().infos(i).state()), starts[i]);
}

TEST_F(ServerTest, VectorHandleAutoresetsOnTheNextStep) {
  // Gymnasium NEXT_STEP: the step after the end returns the reset
  auto client = Connect();
  const std::vector<std::pair<std::string, double>> options = {{"max_episode_steps", 3}};
  constexpr int kEnvs = 3;
  const uint64_t vec = MakeResetHandle(client.get(), kEnvs, 50, options);
  const std::vector<double> actions(kEnvs, 2.0);
  for (int t = 1; t <= 3; ++t) {
    const v1::Reply step = client->Call(Step(vec, actions));
    ExpectOk(step);
    for (int i = 0; i < kEnvs; ++i) {
      EXPECT_FALSE(step.step().terminated(i));
      EXPECT_EQ(step.step().truncated(i), t == 3);
      EXPECT_FALSE(step.step().infos(i).autoreset());
      EXPECT_EQ(step.step().infos(i).has_success(), t == 3);
    }
  }
  const v1::Reply reset_step = client->Call(Step(vec, actions));
  ExpectOk(reset_step);
  for (int i = 0; i < kEnvs; ++i) {
    const v1::Info& info = reset_step.step().infos(i);
    EXPECT_TRUE(info.autoreset());
    EXPECT_EQ(reset_step.step().rewards(i), 0.0);
    EXPECT_FALSE(reset_step.step().terminated(i));
    EXPECT_FALSE(reset_step.step().truncated(i));
    EXPECT_EQ(info.elapsed_steps(), 0u);
    // the second draw of the env's seed stream, as a twin reset twice
    Rng stream(50 + i, Stream::kEpisodeSeeds);
    stream.NextU64();
    EXPECT_EQ(info.episode_seed(), stream.NextU64());
    const uint64_t twin = MakeHandle(client.get(), 1, 50 + i, options);
    client->Call(Reset(twin));
    const v1::Reply twin_reset = client->Call(Reset(twin));
    EXPECT_EQ(std::vector<double>(reset_step.step().obs().begin() + 4 * i,
                                  reset_step.step().obs().begin() + 4 * i + 4),
              ToVector(twin_reset.reset().obs()));
  }
  const v1::Reply after = client->Call(Step(vec, actions));
  ExpectOk(after);
  for (int i = 0; i < kEnvs; ++i) {
    EXPECT_FALSE(after.step().infos(i).autoreset());
    EXPECT_EQ(after.step().infos(i).elapsed_steps(), 1u);
  }
}

TEST_F(ServerTest, SingleHandleRefusesStepAfterTheEnd) {
  auto client = Connect();
  const uint64_t h = MakeResetHandle(client.get(), 1, 0, {{"max_episode_steps", 2}});
  ExpectOk(client->Call(Step(h, {0.0})));
  const v1::Reply last = client->Call(Step(h, {0.0}));
  ExpectOk(last);
  EXPECT_TRUE(last.step().truncated(0));
  ExpectError(client->Call(Step(h, {0.0})), v1::Error::FAILED_PRECONDITION, "call Reset");
  ExpectOk(client->Call(Reset(h)));
  ExpectOk(client->Call(Step(h, {0.0})));
}

// ---------------------------------------------------------------- bad input

TEST_F(ServerTest, UnknownEnvIsNotFound) {
  auto client = Connect();
  ExpectError(client->Call(Make("NoSuchEnv-v0", 1, 0)), v1::Error::NOT_FOUND, "CartPoleSwingUp-v0");
  ExpectServing(client.get());
}

TEST_F(ServerTest, BadOptionIsInvalidArgument) {
  auto client = Connect();
  ExpectError(client->Call(Make(kEnv, 2, 0, {{"no_such_option", 1.0}})),
              v1::Error::INVALID_ARGUMENT, "no_such_option");
  v1::Request unset = Make(kEnv, 1, 0);
  (*unset.mutable_make()->mutable_options())["sensor_noise_deg"];
  ExpectError(client->Call(unset), v1::Error::INVALID_ARGUMENT, "sensor_noise_deg");
  ExpectOk(client->Call(Make(kEnv, 1, 0)));
}

TEST_F(ServerTest, NonFiniteActionsAreRefusedWithoutChangingState) {
  ServerConfig config;
  config.threads = 2;
  auto client = StartAndConnect(config);
  const std::vector<std::pair<std::string, double>> noisy = {{"sensor_noise_deg", 1.0}};
  const uint64_t h = MakeHandle(client.get(), 3, 9, noisy);
  const uint64_t twin = MakeHandle(client.get(), 3, 9, noisy);
  ExpectOk(client->Call(Reset(h, {4})));
  ExpectOk(client->Call(Reset(twin, {4})));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  ExpectError(client->Call(Step(h, {1.0, 1.0, nan})), v1::Error::INVALID_ARGUMENT,
              "env 2, component 0");
  ExpectError(client->Call(Step(h, {inf, 1.0, 1.0})), v1::Error::INVALID_ARGUMENT, "infinite");
  ExpectError(client->Call(Step(h, {1.0, -inf, 1.0})), v1::Error::INVALID_ARGUMENT, "env 1");
  const v1::Reply good = client->Call(Step(h, {1.0, 1.0, 1.0}));
  const v1::Reply reference = client->Call(Step(twin, {1.0, 1.0, 1.0}));
  ExpectOk(good);
  EXPECT_EQ(ToVector(good.step().obs()), ToVector(reference.step().obs()));
  for (int i = 0; i < 3; ++i) EXPECT_EQ(good.step().infos(i).elapsed_steps(), 1u);
}

TEST_F(ServerTest, WrongActionLengthIsInvalidArgument) {
  auto client = Connect();
  const uint64_t h = MakeResetHandle(client.get(), 2, 0);
  ExpectError(client->Call(Step(h, {1.0})), v1::Error::INVALID_ARGUMENT, "got 1");
  ExpectError(client->Call(Step(h, {1.0, 2.0, 3.0})), v1::Error::INVALID_ARGUMENT, "= 2");
  ExpectError(client->Call(Step(h, {})), v1::Error::INVALID_ARGUMENT);
  const v1::Reply good = client->Call(Step(h, {1.0, 2.0}));
  ExpectOk(good);
  EXPECT_EQ(good.step().infos(0).elapsed_steps(), 1u);
}

TEST_F(ServerTest, StepBeforeResetIsFailedPrecondition) {
  auto client = Connect();
  const uint64_t h = MakeHandle(client.get(), 1, 0);
  ExpectError(client->Call(Step(h, {0.0})), v1::Error::FAILED_PRECONDITION, "call Reset first");
  ExpectOk(client->Call(Reset(h)));
  ExpectOk(client->Call(Step(h, {0.0})));
}

TEST_F(ServerTest, BadResetsAreInvalidArgument) {
  auto client = Connect();
  const uint64_t h = MakeHandle(client.get(), 3, 0);
  ExpectError(client->Call(Reset(h, {1, 2})), v1::Error::INVALID_ARGUMENT, "got 2");
  ExpectError(client->Call(Reset(h, {}, {{0, 0, 0}})), v1::Error::INVALID_ARGUMENT,
              "state_dim = 4");
  ExpectError(client->Call(Reset(h, {}, {{0, 0, 0, 0}, {0, 0, 0, 0}})),
              v1::Error::INVALID_ARGUMENT);
  ExpectError(client->Call(Reset(h, {}, {{0, 0, std::nan(""), 0}})), v1::Error::INVALID_ARGUMENT,
              "not finite");
  // none of them counted as a reset
  ExpectError(client->Call(Step(h, {0, 0, 0})), v1::Error::FAILED_PRECONDITION);
  ExpectOk(client->Call(Reset(h)));
}

TEST_F(ServerTest, EpisodesOverTheLimitAreResourceExhaustedNamingTheFlag) {
  ServerConfig config;
  config.max_episodes = 3;
  auto client = StartAndConnect(config);
  v1::Request demonstrate;
  v1::Demonstrate* d = demonstrate.mutable_demonstrate();
  d->set_env_id(kEnv);
  d->set_teacher_id("bangbang-pd");
  d->set_episodes(4);
  d->set_duration_s(0.1);
  ExpectError(client->Call(demonstrate), v1::Error::RESOURCE_EXHAUSTED, "--max-episodes");
  v1::Request evaluate;
  evaluate.mutable_evaluate()->set_env_id(kEnv);
  evaluate.mutable_evaluate()->set_teacher_id("bangbang-pd");
  evaluate.mutable_evaluate()->set_protocol("random:4,1");
  evaluate.mutable_evaluate()->set_duration_s(0.1);
  ExpectError(client->Call(evaluate), v1::Error::RESOURCE_EXHAUSTED, "--max-episodes");
  d->set_episodes(3);
  ExpectOk(client->Call(demonstrate));
}

// ---------------------------------------------------------------- memory

// Memory stays flat across 10,000 Make/Close cycles: after a warm-up of
// 1,000 cycles (allocator pools, protobuf arenas) the memory in use may grow by at most
// 4 MiB, i.e. less than 420 bytes per cycle, while one leaked env would be
// tens of kilobytes per cycle.
TEST_F(ServerTest, MemoryStaysFlatAcrossMakeCloseCycles) {
  StartServer();
  auto client = Connect();
  const auto cycle = [&] {
    const v1::Reply made = client->Call(Make(kEnv, 2, 0));
    ASSERT_EQ(made.error().code(), v1::Error::OK) << made.error().message();
    const v1::Reply closed = client->Call(Close(made.make().handle()));
    ASSERT_EQ(closed.error().code(), v1::Error::OK) << closed.error().message();
  };
  for (int i = 0; i < 1000; ++i) cycle();
  const double before = ResidentBytes();
  for (int i = 0; i < 10000; ++i) cycle();
  const double after = ResidentBytes();
  ASSERT_GT(before, 0.0);
  std::printf("memory in use %.1f MiB before, %.1f MiB after 10000 make/close cycles (%+.1f KiB)\n",
              before / 1048576.0, after / 1048576.0, (after - before) / 1024.0);
  EXPECT_LT(after - before, 4.0 * 1048576.0);
  ExpectServing(client.get());
}

}  // namespace
}  // namespace server_test
}  // namespace demogym
