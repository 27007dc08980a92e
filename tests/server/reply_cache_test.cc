// Exactly-once retries (docs/design.md §2, §11): the ReplyCache on its own,
// then duplicates over the wire answered from it.
#include "server/reply_cache.h"

#include <gtest/gtest.h>

#include <string>
#include <zmq.hpp>

#include "proto/demogym.pb.h"
#include "tests/server/server_fixture.h"

namespace demogym {
namespace server_test {
namespace {

// ---------------------------------------------------------------- the cache

using server_internal::ReplyCache;
using Status = ReplyCache::Status;

zmq::message_t Message(const std::string& text) { return zmq::message_t(text.data(), text.size()); }

std::string Text(const zmq::message_t& message) {
  return std::string(static_cast<const char*>(message.data()), message.size());
}

TEST(ServerReplyCacheTest, MissUntilRememberedThenHitWithTheSameBytes) {
  ReplyCache cache;
  EXPECT_EQ(cache.Lookup("a", 0, 7).status, Status::kMiss);
  zmq::message_t reply = Message("seven");
  cache.Remember("a", 0, 7, &reply);
  EXPECT_EQ(Text(reply), "seven") << "the message to send keeps its bytes";
  ReplyCache::Answer answer = cache.Lookup("a", 0, 7);
  ASSERT_EQ(answer.status, Status::kHit);
  EXPECT_EQ(Text(answer.reply), "seven");
  EXPECT_EQ(cache.Lookup("a", 0, 7).status, Status::kHit) << "a second retry too";
  // another request_id, another client, a handle's scope: not retries
  EXPECT_EQ(cache.Lookup("a", 0, 8).status, Status::kMiss);
  EXPECT_EQ(cache.Lookup("b", 0, 7).status, Status::kMiss);
  EXPECT_EQ(cache.Lookup("a", 3, 7).status, Status::kMiss);
}

TEST(ServerReplyCacheTest, EachScopeRemembersItsLastReplyOnly) {
  ReplyCache cache;
  zmq::message_t first = Message("first");
  zmq::message_t second = Message("second");
  cache.Remember("a", 0, 1, &first);
  cache.Remember("a", 0, 2, &second);
  EXPECT_EQ(cache.Lookup("a", 0, 1).status, Status::kMiss);
  EXPECT_EQ(Text(cache.Lookup("a", 0, 2).reply), "second");
  cache.Remember("a", 5, 1, &first);
  cache.Remember("a", 5, 2, &second);
  EXPECT_EQ(cache.Lookup("a", 5, 1).status, Status::kMiss);
  EXPECT_EQ(Text(cache.Lookup("a", 5, 2).reply), "second");
  EXPECT_EQ(Text(cache.Lookup("a", 0, 2).reply), "second") << "scopes are independent";
}

TEST(ServerReplyCacheTest, RequestIdZeroIsNeverARetry) {
  ReplyCache cache;
  zmq::message_t reply = Message("zero");
  cache.MarkInFlight("a", 0);
  cache.Remember("a", 0, 0, &reply);
  cache.Remember("a", 4, 0, &reply);
  EXPECT_EQ(cache.Lookup("a", 0, 0).status, Status::kMiss);
  EXPECT_EQ(cache.Lookup("a", 4, 0).status, Status::kMiss);
}

TEST(ServerReplyCacheTest, InFlightUntilItsReplyIsRemembered) {
  ReplyCache cache;
  cache.MarkInFlight("a", 5);
  cache.MarkInFlight("a", 6);
  EXPECT_EQ(cache.Lookup("a", 0, 5).status, Status::kInFlight);
  EXPECT_EQ(cache.Lookup("b", 0, 5).status, Status::kMiss);
  zmq::message_t reply = Message("five");
  cache.Remember("a", 0, 5, &reply);
  EXPECT_EQ(cache.Lookup("a", 0, 5).status, Status::kHit);
  EXPECT_EQ(cache.Lookup("a", 0, 6).status, Status::kInFlight) << "the other is still served";
}

TEST(ServerReplyCacheTest, AHandleScopeAnswersItsOwnerOnly) {
  ReplyCache cache;
  zmq::message_t reply = Message("step");
  cache.Remember("a", 3, 9, &reply);
  EXPECT_EQ(cache.Lookup("a", 3, 9).status, Status::kHit);
  EXPECT_EQ(cache.Lookup("b", 3, 9).status, Status::kMiss);
  EXPECT_EQ(cache.Lookup("a", 4, 9).status, Status::kMiss);
  EXPECT_EQ(cache.Lookup("a", 0, 9).status, Status::kMiss);
}

TEST(ServerReplyCacheTest, ForgottenScopesMiss) {
  ReplyCache cache;
  zmq::message_t reply = Message("x");
  cache.Remember("a", 3, 9, &reply);
  cache.Remember("a", 0, 10, &reply);
  cache.MarkInFlight("a", 11);
  cache.ForgetHandle(3);
  EXPECT_EQ(cache.Lookup("a", 3, 9).status, Status::kMiss);
  EXPECT_EQ(cache.Lookup("a", 0, 10).status, Status::kHit);
  cache.ForgetClient("a");
  EXPECT_EQ(cache.Lookup("a", 0, 10).status, Status::kMiss);
  EXPECT_EQ(cache.Lookup("a", 0, 11).status, Status::kMiss);
}

TEST(ServerReplyCacheTest, LargeRepliesBeyondTheBudgetAreDroppedOldestFirst) {
  // a budget of 2.5 large droppable replies: the third drops the first;
  // small ones and those not droppable (a large Make) stay
  const std::size_t large = ReplyCache::kEvictableBytes;
  ReplyCache cache(2 * large + large / 2);
  zmq::message_t a(large), b(large), c(large), made(large), small = Message("small");
  cache.Remember("a", 0, 1, &a, true);
  cache.Remember("s", 0, 1, &small, true);
  cache.Remember("m", 0, 1, &made);
  cache.Remember("b", 0, 1, &b, true);
  EXPECT_EQ(cache.evictable_bytes(), 2 * large);
  EXPECT_EQ(cache.Lookup("a", 0, 1).status, Status::kHit);
  cache.Remember("c", 0, 1, &c, true);
  EXPECT_EQ(cache.evictable_bytes(), 2 * large);
  EXPECT_EQ(cache.Lookup("a", 0, 1).status, Status::kMiss) << "the oldest large reply goes";
  EXPECT_EQ(cache.Lookup("b", 0, 1).status, Status::kHit);
  EXPECT_EQ(cache.Lookup("c", 0, 1).status, Status::kHit);
  EXPECT_EQ(cache.Lookup("s", 0, 1).status, Status::kHit) << "small replies never go";
  EXPECT_EQ(cache.Lookup("m", 0, 1).status, Status::kHit) << "nor those not droppable";
  // a client's next reply replaces its large one in the books; forgetting frees it
  zmq::message_t b2 = Message("small now");
  cache.Remember("b", 0, 2, &b2, true);
  EXPECT_EQ(cache.evictable_bytes(), large);
  cache.ForgetClient("c");
  EXPECT_EQ(cache.evictable_bytes(), 0u);
  // one reply larger than the whole budget is not kept at all
  ReplyCache tiny(large / 2);
  zmq::message_t d(large);
  tiny.Remember("d", 0, 1, &d, true);
  EXPECT_EQ(tiny.Lookup("d", 0, 1).status, Status::kMiss);
  EXPECT_EQ(d.size(), large) << "the message to send keeps its bytes";
}

// ---------------------------------------------------------------- over the wire

TEST_F(ServerTest, DuplicateStepIsAnsweredFromTheCacheAndAppliedOnce) {
  auto client = Connect();
  const uint64_t h = MakeHandle(client.get(), 1, 5);
  ExpectOk(client->Call(Reset(h, {5})));
  v1::Request step = Step(h, {2.0});
  step.set_request_id(500);
  const v1::Reply first = client->Call(step);
  const v1::Reply again = client->Call(step);  // a Lazy Pirate retry
  ExpectOk(again);
  EXPECT_EQ(again.SerializeAsString(), first.SerializeAsString());
  EXPECT_EQ(again.step().infos(0).elapsed_steps(), 1u);
  const v1::Reply next = client->Call(Step(h, {2.0}));
  EXPECT_EQ(next.step().infos(0).elapsed_steps(), 2u) << "the duplicate stepped the env";
}

TEST_F(ServerTest, DuplicateMakeAndCloseAreAnsweredFromTheCache) {
  auto client = Connect();
  v1::Request make = Make(kEnv, 2, 0);
  make.set_request_id(600);
  const v1::Reply made = client->Call(make);
  ExpectOk(made);
  const v1::Reply again = client->Call(make);
  EXPECT_EQ(again.make().handle(), made.make().handle()) << "the duplicate made a handle";
  v1::Request close = Close(made.make().handle());
  close.set_request_id(601);
  ExpectOk(client->Call(close));
  ExpectOk(client->Call(close));  // not NOT_FOUND: the same CloseReply
  // a new Close (new id) of the closed handle is NOT_FOUND
  ExpectError(client->Call(Close(made.make().handle())), v1::Error::NOT_FOUND);
}

TEST_F(ServerTest, DuplicateErrorIsAnsweredTheSame) {
  auto client = Connect();
  const uint64_t h = MakeHandle(client.get(), 1, 0);
  v1::Request step = Step(h, {0.0});
  step.set_request_id(700);
  ExpectError(client->Call(step), v1::Error::FAILED_PRECONDITION, "Reset");
  ExpectError(client->Call(step), v1::Error::FAILED_PRECONDITION, "Reset");
}

}  // namespace
}  // namespace server_test
}  // namespace demogym
