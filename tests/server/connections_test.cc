// Which connection each client is on and which clients have gone
// (docs/design.md §11.8): the ConnectionTable's bookkeeping, the owner keys,
// the ROUTER's monitor on real sockets (with and without CURVE) and a server
// that frees the envs of a client gone for longer than --disconnect-grace-s.
#include "server/connections.h"

#include <gtest/gtest.h>
#include <stdlib.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>

#include "core/curve_keys.h"
#include "server/curve_auth.h"
#include "server/log.h"
#include "server/request_in_progress.h"
#include "tests/server/server_fixture.h"

namespace demogym {
namespace server_test {
namespace {

using server_internal::ClientName;
using server_internal::Clock;
using server_internal::ConnectionMonitor;
using server_internal::ConnectionTable;
using server_internal::CurveAuth;
using server_internal::Logger;
using server_internal::OwnerKey;
using server_internal::RouteOf;
using std::chrono::seconds;

TEST(ServerOwnerKeyTest, CurveKeysNameTheKeyAndTheRoutingId) {
  const std::string route("r\0id", 4);
  EXPECT_EQ(OwnerKey(false, "", route), route) << "without CURVE: the routing id alone";
  EXPECT_EQ(RouteOf(false, route), route);
  const std::string key = OwnerKey(true, "KEY", route);
  EXPECT_EQ(key, std::string("KEY\0r\0id", 8));
  EXPECT_NE(key, OwnerKey(true, "OTHER", route)) << "another key, the same routing id";
  EXPECT_EQ(RouteOf(true, key), route);
  EXPECT_EQ(ClientName(true, key), "client 72006964 key KEY");
  EXPECT_EQ(ClientName(false, route), "client 72006964");
}

TEST(ServerConnectionTableTest, AReconnectMovesTheClientAndTheOldCloseIsIgnored) {
  ConnectionTable table;
  const Clock::time_point t0 = Clock::now();
  table.OnMessage("a", "ra", 5, t0);
  table.OnMessage("a", "ra", 7, t0 + seconds(1));  // a Lazy Pirate retry: a new connection
  table.OnDisconnected(5, t0 + seconds(2));
  EXPECT_FALSE(table.IsGone("a")) << "the replaced connection closed, not its current one";
  table.OnDisconnected(7, t0 + seconds(3));
  EXPECT_TRUE(table.IsGone("a"));
  EXPECT_TRUE(table.Gone(t0 + seconds(3) + std::chrono::milliseconds(500), 1.0).empty());
  EXPECT_EQ(table.Gone(t0 + seconds(5), 1.0), std::vector<std::string>{"a"});
  table.OnMessage("a", "ra", 9, t0 + seconds(6));  // back
  EXPECT_FALSE(table.IsGone("a"));
  EXPECT_TRUE(table.Gone(t0 + seconds(100), 1.0).empty());
  table.Forget("a");
  EXPECT_EQ(table.size(), 0u);
  table.OnDisconnected(9, t0 + seconds(7));  // a forgotten client's close
  EXPECT_EQ(table.size(), 0u);
}

TEST(ServerConnectionTableTest, AReusedFdMeansItsFormerClientLostIt) {
  ConnectionTable table;
  const Clock::time_point t0 = Clock::now();
  table.OnMessage("a", "ra", 5, t0);
  table.OnMessage("b", "rb", 5, t0 + seconds(1));  // a's close not seen yet
  EXPECT_TRUE(table.IsGone("a"));
  EXPECT_FALSE(table.IsGone("b"));
  EXPECT_EQ(table.Gone(t0 + seconds(3), 1.0), std::vector<std::string>{"a"});
  table.OnDisconnected(5, t0 + seconds(4));
  EXPECT_TRUE(table.IsGone("b"));
}

TEST(ServerConnectionTableTest, ARoutingIdIsHeldByTheKeyOfItsLatestMessage) {
  ConnectionTable table;
  const Clock::time_point t0 = Clock::now();
  EXPECT_TRUE(table.HoldsRoute("k1", "R")) << "an unknown routing id";
  table.OnMessage("k1", "R", 5, t0);
  EXPECT_TRUE(table.HoldsRoute("k1", "R"));
  table.OnMessage("k2", "R", 6, t0);  // another key forged R
  EXPECT_FALSE(table.HoldsRoute("k1", "R"));
  EXPECT_TRUE(table.HoldsRoute("k2", "R"));
  table.OnMessage("k1", "R", 7, t0);  // its owner is back
  EXPECT_TRUE(table.HoldsRoute("k1", "R"));
  table.OnMessage("k2", "R", 6, t0);
  table.Forget("k2");
  EXPECT_TRUE(table.HoldsRoute("k1", "R"));
}

// A ROUTER with a ConnectionMonitor; a DEALER says hello and closes: the
// message's ZMQ_SRCFD is the fd of the monitor's DISCONNECTED event.
void ExpectCloseIsSeen(zmq::socket_t* router, ConnectionMonitor* monitor, zmq::socket_t* dealer,
                       const std::string& user) {
  router->bind("tcp://127.0.0.1:*");
  dealer->set(zmq::sockopt::linger, 0);
  dealer->set(zmq::sockopt::routing_id, "me");
  dealer->connect(router->get(zmq::sockopt::last_endpoint));
  dealer->send(zmq::str_buffer("hello"), zmq::send_flags::none);
  std::vector<zmq::pollitem_t> items = {{router->handle(), 0, ZMQ_POLLIN, 0}};
  ASSERT_GT(zmq::poll(items, kTimeout), 0);
  zmq::message_t route;
  zmq::message_t body;
  ASSERT_TRUE(router->recv(route));
  ASSERT_TRUE(router->recv(body));
  const int fd = body.get(ZMQ_SRCFD);
  EXPECT_GE(fd, 0);
  if (!user.empty()) {
    EXPECT_EQ(body.gets("User-Id"), user);
  }
  ConnectionTable table;
  const std::string key = OwnerKey(!user.empty(), user, route.to_string());
  table.OnMessage(key, route.to_string(), fd, Clock::now());
  monitor->Drain(&table, Clock::now());
  EXPECT_FALSE(table.IsGone(key));
  dealer->close();
  const auto deadline = Clock::now() + kTimeout;
  std::vector<zmq::pollitem_t> events = {{monitor->socket()->handle(), 0, ZMQ_POLLIN, 0}};
  while (!table.IsGone(key) && Clock::now() < deadline) {
    zmq::poll(events, milliseconds(100));
    monitor->Drain(&table, Clock::now());
  }
  EXPECT_TRUE(table.IsGone(key)) << "no DISCONNECTED event for the message's fd";
}

TEST(ServerConnectionMonitorTest, AClosedConnectionIsTheFdOfItsMessages) {
  zmq::context_t context;
  zmq::socket_t router(context, zmq::socket_type::router);
  router.set(zmq::sockopt::linger, 0);
  ConnectionMonitor monitor(&context, Logger(false));
  EXPECT_EQ(monitor.socket(), nullptr);
  monitor.Attach(&router, /*curve=*/false);
  zmq::socket_t dealer(context, zmq::socket_type::dealer);
  ExpectCloseIsSeen(&router, &monitor, &dealer, "");
  monitor.Close();
}

TEST(ServerConnectionMonitorTest, WithCurveTooAndTheUserIsTheKey) {
  if (!CurveAvailable()) GTEST_SKIP() << "libzmq without CURVE";
  char pattern[] = "/tmp/demogym-connections-XXXXXX";
  ASSERT_NE(mkdtemp(pattern), nullptr);
  const std::string dir = pattern;
  const CurveKeyPair server_keys = NewCurveKeyPair();
  const CurveKeyPair client_keys = NewCurveKeyPair();
  WriteCurveKeyPair(dir + "/server", server_keys);
  std::ofstream(dir + "/allowed") << client_keys.public_key << "\n";
  {
    zmq::context_t context;
    CurveAuth auth(&context, Logger(false));
    struct Shutdown {  // destroyed first: lets ~CurveAuth join
      zmq::context_t* context;
      ~Shutdown() { context->shutdown(); }
    } shutdown{&context};
    zmq::socket_t router(context, zmq::socket_type::router);
    router.set(zmq::sockopt::linger, 0);
    auth.LoadKeys(dir + "/server.key", dir + "/allowed");
    auth.Attach(&router);
    ConnectionMonitor monitor(&context, Logger(false));
    monitor.Attach(&router, /*curve=*/true);
    zmq::socket_t dealer(context, zmq::socket_type::dealer);
    dealer.set(zmq::sockopt::curve_serverkey, server_keys.public_key);
    dealer.set(zmq::sockopt::curve_publickey, client_keys.public_key);
    dealer.set(zmq::sockopt::curve_secretkey, client_keys.secret_key);
    ExpectCloseIsSeen(&router, &monitor, &dealer, client_keys.public_key);
    monitor.Close();
  }
  std::filesystem::remove_all(dir);
}

TEST_F(ServerTest, AClientGoneLongerThanTheGraceLosesItsEnvsAndItsPlace) {
  ServerConfig config;
  config.max_clients = 1;
  config.disconnect_grace_s = 0.2;
  StartServer(config);
  TestClient::Options first_id;
  first_id.routing_id = "dg-first";
  auto first = std::make_unique<TestClient>(&context_, server_->endpoint(),
                                            zmq::socket_type::dealer, first_id);
  const uint64_t handle = MakeResetHandle(first.get(), 1, 3);
  auto second = Connect();
  ExpectError(second->Call(Make(kEnv, 1, 4)), v1::Error::RESOURCE_EXHAUSTED, "--max-clients");
  first.reset();  // the connection closes
  const auto deadline = Clock::now() + seconds(10);
  v1::Reply made;
  do {
    std::this_thread::sleep_for(milliseconds(50));
    made = second->Call(Make(kEnv, 1, 4));
  } while (made.has_error() && Clock::now() < deadline);
  ExpectOk(made);
  // the first comes back too late: its handle expired, saying why
  first = std::make_unique<TestClient>(&context_, server_->endpoint(), zmq::socket_type::dealer,
                                       first_id);
  ExpectError(first->Call(Step(handle, {0.0})), v1::Error::NOT_FOUND, "disconnected");
}

}  // namespace
}  // namespace server_test
}  // namespace demogym
