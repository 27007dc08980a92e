// Clients and handles (docs/design.md §2, §11): the HandleTable on its own
// (lookups, limits, idle expiry, tombstones, forgotten clients), then the
// same over the wire.
#include "server/handle_table.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "core/status.h"
#include "proto/demogym.pb.h"
#include "server/request_in_progress.h"
#include "server/server.h"
#include "tests/server/server_fixture.h"

namespace demogym {
namespace server_test {
namespace {

// ---------------------------------------------------------------- the table

using server_internal::Clock;
using server_internal::Handle;
using server_internal::HandleTable;
using std::chrono::seconds;

// a handle of `num_envs` envs of `owner`, last used at `last_used`, in `table`
Handle* AddHandle(HandleTable* table, const std::string& owner, int num_envs,
                  Clock::time_point last_used) {
  auto h = std::make_unique<Handle>();
  h->id = table->NewHandleId();
  h->owner = owner;
  h->num_envs = num_envs;
  h->last_used = last_used;
  return table->Add(std::move(h));
}

// the message of the Error `f` throws with `code`, or "" (a failure)
std::string MessageOf(const std::function<void()>& f, ErrorCode code) {
  try {
    f();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), code) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no error";
  return "";
}

bool Has(const std::string& text, const std::string& fragment) {
  return text.find(fragment) != std::string::npos;
}

TEST(ServerHandleTableTest, LookupSaysWhyAHandleIsNotThere) {
  ServerConfig config;
  config.idle_expiry_s = 2;
  HandleTable table(config);
  const Clock::time_point t0 = Clock::now();
  Handle* h = AddHandle(&table, "a", 1, t0);
  const uint64_t id = h->id;
  EXPECT_EQ(&table.Lookup("a", id), h);
  EXPECT_EQ(table.Find(id), h);
  const auto lookup = [&](const std::string& client, uint64_t handle) {
    return MessageOf([&] { table.Lookup(client, handle); }, ErrorCode::kNotFound);
  };
  EXPECT_TRUE(Has(lookup("b", id), "not one of yours"));
  EXPECT_TRUE(Has(lookup("a", id + 1), "never made or has been closed"));
  table.AddTombstone(*h);
  table.Remove(h);
  EXPECT_EQ(table.Find(id), nullptr);
  EXPECT_TRUE(Has(lookup("a", id), "expired after 2 s idle (--idle-expiry-s)"));
  EXPECT_TRUE(Has(lookup("b", id), "never made")) << "only its owner hears why";
}

TEST(ServerHandleTableTest, HandleIdsAreNeverReused) {
  ServerConfig config;
  HandleTable table(config);
  Handle* first = AddHandle(&table, "a", 1, Clock::now());
  const uint64_t id = first->id;
  EXPECT_EQ(id, 1u);
  table.Remove(first);
  EXPECT_EQ(AddHandle(&table, "a", 1, Clock::now())->id, id + 1);
  EXPECT_EQ(table.num_handles(), 1u);
}

TEST(ServerHandleTableTest, EnvsCountInHandlesAndInMakesInFlight) {
  ServerConfig config;
  config.max_batch = 8;
  config.max_envs_per_client = 10;
  HandleTable table(config);
  table.Touch("a", Clock::now());
  table.CheckRoomFor("a", 8);
  EXPECT_TRUE(Has(MessageOf([&] { table.CheckRoomFor("a", 9); }, ErrorCode::kResourceExhausted),
                  "--max-batch"));
  table.BeginMake("a", 6);
  EXPECT_TRUE(table.client("a").holds_envs());
  EXPECT_TRUE(Has(MessageOf([&] { table.CheckRoomFor("a", 5); }, ErrorCode::kResourceExhausted),
                  "--max-envs-per-client"));
  table.CheckRoomFor("a", 4);
  table.EndMake("a", 6, /*made=*/false);
  EXPECT_FALSE(table.client("a").holds_envs());
  EXPECT_EQ(table.client("a").envs, 0);

  table.BeginMake("a", 6);
  table.EndMake("a", 6, /*made=*/true);
  Handle* h = AddHandle(&table, "a", 6, Clock::now());
  EXPECT_EQ(table.client("a").envs, 6);
  EXPECT_EQ(table.client("a").handles.size(), 1u);
  EXPECT_TRUE(table.Remove(h).empty());
  EXPECT_EQ(table.client("a").envs, 0);
  EXPECT_FALSE(table.client("a").holds_envs());
}

TEST(ServerHandleTableTest, MaxClientsCountsClientsHoldingEnvs) {
  ServerConfig config;
  config.max_clients = 1;
  HandleTable table(config);
  table.Touch("a", Clock::now());
  table.Touch("b", Clock::now());
  table.CheckRoomFor("b", 1);  // nobody holds envs yet
  table.BeginMake("a", 1);
  EXPECT_TRUE(Has(MessageOf([&] { table.CheckRoomFor("b", 1); }, ErrorCode::kResourceExhausted),
                  "--max-clients"));
  table.CheckRoomFor("a", 1);  // already one of them
  table.EndMake("a", 1, /*made=*/false);
  table.CheckRoomFor("b", 1);
}

TEST(ServerHandleTableTest, IdleHandlesLongestIdleFirstAndNeverWhileBusy) {
  ServerConfig config;
  config.idle_expiry_s = 1.0;
  HandleTable table(config);
  const Clock::time_point t0 = Clock::now();
  Handle* a = AddHandle(&table, "a", 1, t0 + seconds(1));
  Handle* b = AddHandle(&table, "a", 1, t0);
  AddHandle(&table, "b", 1, t0 + seconds(2));  // idle 1 s: not yet
  Handle* busy = AddHandle(&table, "b", 1, t0);
  busy->current = std::make_unique<server_internal::Op>();
  EXPECT_EQ(table.IdleHandles(t0 + seconds(3)), (std::vector<Handle*>{b, a}));
  EXPECT_TRUE(table.IdleHandles(t0 + seconds(1)).empty());

  ServerConfig never;
  never.idle_expiry_s = 0;  // never
  HandleTable forever(never);
  AddHandle(&forever, "a", 1, t0);
  EXPECT_TRUE(forever.IdleHandles(t0 + seconds(100000)).empty());

  const ServerConfig defaults;  // the backstop: an hour
  HandleTable backstop(defaults);
  Handle* old = AddHandle(&backstop, "a", 1, t0);
  EXPECT_TRUE(backstop.IdleHandles(t0 + seconds(3599)).empty());
  EXPECT_EQ(backstop.IdleHandles(t0 + seconds(3601)), (std::vector<Handle*>{old}));
}

TEST(ServerHandleTableTest, TombstonesAreBoundedOldestForgottenFirst) {
  ServerConfig config;
  config.idle_expiry_s = 1.0;
  config.expired_tombstones = 2;
  HandleTable table(config);
  std::vector<uint64_t> ids;
  for (int i = 0; i < 3; ++i) {
    Handle* h = AddHandle(&table, "a", 1, Clock::now());
    ids.push_back(h->id);
    table.AddTombstone(*h);
    table.Remove(h);
  }
  const auto lookup = [&](uint64_t id) {
    return MessageOf([&] { table.Lookup("a", id); }, ErrorCode::kNotFound);
  };
  EXPECT_TRUE(Has(lookup(ids[0]), "never made"));
  EXPECT_TRUE(Has(lookup(ids[1]), "expired"));
  EXPECT_TRUE(Has(lookup(ids[2]), "expired"));
}

TEST(ServerHandleTableTest, IdleClientsWithoutEnvsAreForgotten) {
  ServerConfig config;
  HandleTable table(config);
  const Clock::time_point t0 = Clock::now();
  EXPECT_TRUE(table.Touch("idle", t0));
  EXPECT_TRUE(table.Touch("holder", t0));
  EXPECT_FALSE(table.Touch("holder", t0)) << "known by now";
  table.BeginMake("holder", 1);
  table.Touch("recent", t0 + seconds(50));
  const auto after = t0 + seconds(1) +
                     std::chrono::duration_cast<Clock::duration>(
                         std::chrono::duration<double>(HandleTable::kForgetIdleClientS));
  EXPECT_EQ(table.ForgetIdleClients(after), std::vector<std::string>{"idle"});
  EXPECT_FALSE(table.HasClient("idle"));
  EXPECT_TRUE(table.HasClient("holder"));
  EXPECT_TRUE(table.HasClient("recent"));
  EXPECT_EQ(table.num_clients(), 2u);
  EXPECT_TRUE(table.Touch("idle", after)) << "new again";
}

// ---------------------------------------------------------------- over the wire

TEST_F(ServerTest, IdleHandlesExpire) {
  ServerConfig config;
  config.idle_expiry_s = 0.2;
  auto client = StartAndConnect(config);
  const uint64_t h = MakeResetHandle(client.get(), 2, 0);
  std::this_thread::sleep_for(milliseconds(700));
  ExpectError(client->Call(Step(h, {0.0, 0.0})), v1::Error::NOT_FOUND, "expired");
  // the client can start again
  MakeResetHandle(client.get(), 2, 0);
}

TEST_F(ServerTest, UnknownHandleIsNotFound) {
  auto client = Connect();
  ExpectError(client->Call(Step(987654, {0.0})), v1::Error::NOT_FOUND, "987654");
  ExpectError(client->Call(Reset(987654)), v1::Error::NOT_FOUND);
  ExpectError(client->Call(Close(987654)), v1::Error::NOT_FOUND);
  ExpectServing(client.get());
}

TEST_F(ServerTest, AnotherClientsHandleIsNotFound) {
  auto owner = Connect();
  auto other = Connect();
  const uint64_t h = MakeHandle(owner.get(), 1, 0);
  ExpectOk(owner->Call(Reset(h, {1})));
  ExpectError(other->Call(Step(h, {0.0})), v1::Error::NOT_FOUND, "not one of yours");
  ExpectError(other->Call(Reset(h)), v1::Error::NOT_FOUND, "not one of yours");
  ExpectError(other->Call(Close(h)), v1::Error::NOT_FOUND, "not one of yours");
  // untouched for its owner
  const v1::Reply step = owner->Call(Step(h, {0.0}));
  ExpectOk(step);
  EXPECT_EQ(step.step().infos(0).elapsed_steps(), 1u);
  ExpectServing(other.get());
}

TEST_F(ServerTest, BatchOverTheLimitIsResourceExhausted) {
  ServerConfig config;
  config.max_batch = 8;
  config.max_envs_per_client = 12;
  auto client = StartAndConnect(config);
  ExpectError(client->Call(Make(kEnv, 9, 0)), v1::Error::RESOURCE_EXHAUSTED, "--max-batch");
  MakeHandle(client.get(), 8, 0);
  ExpectError(client->Call(Make(kEnv, 5, 0)), v1::Error::RESOURCE_EXHAUSTED,
              "--max-envs-per-client");
  MakeHandle(client.get(), 4, 0);
  ExpectServing(client.get());
}

TEST_F(ServerTest, TooManyClientsIsResourceExhausted) {
  ServerConfig config;
  config.max_clients = 2;
  StartServer(config);
  auto first = Connect();
  auto second = Connect();
  auto third = Connect();
  const uint64_t h = MakeHandle(first.get(), 1, 0);
  MakeHandle(second.get(), 1, 0);
  ExpectError(third->Call(Make(kEnv, 1, 0)), v1::Error::RESOURCE_EXHAUSTED, "--max-clients");
  // stateless requests need no slot, and the others are unaffected
  ExpectServing(third.get());
  ExpectOk(first->Call(Reset(h)));
  // a slot frees up when a client closes its last handle
  ExpectOk(first->Call(Close(h)));
  MakeHandle(third.get(), 1, 0);
  ExpectError(first->Call(Make(kEnv, 1, 0)), v1::Error::RESOURCE_EXHAUSTED, "--max-clients");
}

// ---------------------------------------------------------------- expiry and memory

TEST_F(ServerTest, AnIdleHandleExpiresWhileItsClientUsesAnother) {
  ServerConfig config;
  config.idle_expiry_s = 0.3;
  auto client = StartAndConnect(config);
  const uint64_t idle = MakeHandle(client.get(), 1, 0);
  const uint64_t busy = MakeResetHandle(client.get(), 1, 0);
  for (int i = 0; i < 12; ++i) {
    ExpectOk(client->Call(Step(busy, {0.0})));
    std::this_thread::sleep_for(milliseconds(70));
  }
  ExpectError(client->Call(Reset(idle)), v1::Error::NOT_FOUND, "expired after");
  ExpectError(client->Call(Reset(idle)), v1::Error::NOT_FOUND, "--idle-expiry-s");
  ExpectOk(client->Call(Step(busy, {0.0})));
}

TEST_F(ServerTest, ExpiredTombstonesAreBounded) {
  ServerConfig config;
  config.idle_expiry_s = 0.05;
  config.expired_tombstones = 2;
  auto client = StartAndConnect(config);
  std::vector<uint64_t> ids;
  for (int i = 0; i < 3; ++i) ids.push_back(MakeHandle(client.get(), 1, 0));
  std::this_thread::sleep_for(milliseconds(400));
  // the oldest tombstone is gone; the two newest still say "expired"
  ExpectError(client->Call(Reset(ids[0])), v1::Error::NOT_FOUND, "never made or has been closed");
  ExpectError(client->Call(Reset(ids[1])), v1::Error::NOT_FOUND, "expired");
  ExpectError(client->Call(Reset(ids[2])), v1::Error::NOT_FOUND, "expired");
}

// Expired handles free their envs too: 20 rounds of 50 handles that expire.
TEST_F(ServerTest, MemoryStaysFlatAcrossExpiringHandles) {
  ServerConfig config;
  config.idle_expiry_s = 0.02;
  auto client = StartAndConnect(config);
  double after_warm_up = 0.0;
  for (int round = 0; round < 20; ++round) {
    for (int i = 0; i < 50; ++i) MakeHandle(client.get(), 2, 0);
    std::this_thread::sleep_for(milliseconds(80));
    if (round == 4) after_warm_up = ResidentBytes();
  }
  const double after = ResidentBytes();
  std::printf("memory in use %.1f MiB after 5 rounds, %.1f MiB after 20 (%+.1f KiB)\n",
              after_warm_up / 1048576.0, after / 1048576.0, (after - after_warm_up) / 1024.0);
  EXPECT_LT(after - after_warm_up, 4.0 * 1048576.0);
}

}  // namespace
}  // namespace server_test
}  // namespace demogym
