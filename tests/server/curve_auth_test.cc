// Who may connect (docs/design.md §2 remote mode, §11): the bind policy and
// CurveAuth on a bare ROUTER. The whole server with CURVE is in
// tests/clients/security_test.cc.
#include "server/curve_auth.h"

#include <gtest/gtest.h>
#include <stdlib.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>
#include <zmq.hpp>

#include "core/curve_keys.h"
#include "core/status.h"
#include "server/log.h"
#include "server/server.h"

namespace demogym {
namespace server_test {
namespace {

using server_internal::CheckBindPolicy;
using server_internal::CurveAuth;
using server_internal::IsLoopbackEndpoint;
using server_internal::Logger;

TEST(ServerBindPolicyTest, LoopbackEndpointsAreThoseOnlyThisMachineReaches) {
  for (const char* endpoint :
       {"tcp://127.0.0.1:5555", "tcp://127.1.2.3:1", "tcp://localhost:80", "tcp://[::1]:5555",
        "tcp://lo:5555", "tcp://127.0.0.1:*", "ipc:///tmp/demogym", "inproc://demogym"}) {
    EXPECT_TRUE(IsLoopbackEndpoint(endpoint)) << endpoint;
  }
  for (const char* endpoint : {"tcp://0.0.0.0:5555", "tcp://*:5555", "tcp://192.168.1.2:5555",
                               "tcp://eth0:5555", "tcp://[::]:5555", "tcp://128.0.0.1:5555",
                               "tcp://127.0.0.1", "udp://127.0.0.1:5555", "pgm://127.0.0.1:5555"}) {
    EXPECT_FALSE(IsLoopbackEndpoint(endpoint)) << endpoint;
  }
}

TEST(ServerBindPolicyTest, BindPolicyNeedsCurveOrInsecureBeyondLoopback) {
  ServerConfig config;
  CheckBindPolicy(config);  // the default: tcp://127.0.0.1:5555
  config.bind = "tcp://0.0.0.0:5555";
  try {
    CheckBindPolicy(config);
    ADD_FAILURE() << "a non-loopback bind without CURVE passed";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("--insecure"), std::string::npos) << e.what();
  }
  config.insecure = true;
  CheckBindPolicy(config);
  config.insecure = false;
  config.curve_secret_key_file = "server.key";
  EXPECT_THROW(CheckBindPolicy(config), Error) << "a secret key without an allow list";
  config.allow_keys_file = "allowed";
  CheckBindPolicy(config);
  config.curve_secret_key_file.clear();
  EXPECT_THROW(CheckBindPolicy(config), Error) << "an allow list without a secret key";
}

class ServerCurveAuthTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!CurveAvailable()) GTEST_SKIP() << "libzmq without CURVE";
    char pattern[] = "/tmp/demogym-curve-auth-XXXXXX";
    ASSERT_NE(mkdtemp(pattern), nullptr);
    dir_ = pattern;
    server_keys_ = NewCurveKeyPair();
    allowed_ = NewCurveKeyPair();
    WriteCurveKeyPair(dir_ + "/server", server_keys_);
    std::ofstream(dir_ + "/allowed") << allowed_.public_key << "\n";
  }
  void TearDown() override {
    if (!dir_.empty()) std::filesystem::remove_all(dir_);
  }

  // a DEALER with `keys` that says hello to the ROUTER at `endpoint`
  zmq::socket_t Hello(zmq::context_t* context, const std::string& endpoint,
                      const CurveKeyPair& keys) const {
    zmq::socket_t socket(*context, zmq::socket_type::dealer);
    socket.set(zmq::sockopt::linger, 0);
    socket.set(zmq::sockopt::curve_serverkey, server_keys_.public_key);
    socket.set(zmq::sockopt::curve_publickey, keys.public_key);
    socket.set(zmq::sockopt::curve_secretkey, keys.secret_key);
    socket.connect(endpoint);
    socket.send(zmq::str_buffer("hello"), zmq::send_flags::none);
    return socket;
  }

  std::string dir_;
  CurveKeyPair server_keys_;
  CurveKeyPair allowed_;
};

TEST_F(ServerCurveAuthTest, LoadKeysReadsTheKeysOrRefusesBadFiles) {
  zmq::context_t context;
  CurveAuth auth(&context, Logger(false));
  auth.LoadKeys(dir_ + "/server.key", dir_ + "/allowed");
  EXPECT_EQ(auth.public_key(), server_keys_.public_key);
  EXPECT_EQ(auth.allowed_keys(), 1u);
  CurveAuth missing(&context, Logger(false));
  EXPECT_THROW(missing.LoadKeys(dir_ + "/none.key", dir_ + "/allowed"), Error);
  std::ofstream(dir_ + "/bad") << "not a key\n";
  CurveAuth bad(&context, Logger(false));
  EXPECT_THROW(bad.LoadKeys(dir_ + "/server.key", dir_ + "/bad"), Error);
}

TEST_F(ServerCurveAuthTest, TheRouterHearsAllowedKeysOnly) {
  zmq::context_t context;
  CurveAuth auth(&context, Logger(false));
  // destroyed first: shuts the context down so that ~CurveAuth can join
  struct Shutdown {
    zmq::context_t* context;
    ~Shutdown() { context->shutdown(); }
  } shutdown{&context};
  zmq::socket_t router(context, zmq::socket_type::router);
  router.set(zmq::sockopt::linger, 0);
  auth.LoadKeys(dir_ + "/server.key", dir_ + "/allowed");
  auth.Attach(&router);
  router.bind("tcp://127.0.0.1:*");
  const std::string endpoint = router.get(zmq::sockopt::last_endpoint);
  const auto heard = [&](std::chrono::milliseconds timeout) {
    std::vector<zmq::pollitem_t> items = {{router.handle(), 0, ZMQ_POLLIN, 0}};
    return zmq::poll(items, timeout) > 0;
  };

  zmq::socket_t stranger = Hello(&context, endpoint, NewCurveKeyPair());
  EXPECT_FALSE(heard(std::chrono::milliseconds(500))) << "a key not on the list got through";
  zmq::socket_t friend_ = Hello(&context, endpoint, allowed_);
  ASSERT_TRUE(heard(std::chrono::milliseconds(5000)));
  zmq::message_t identity;
  zmq::message_t body;
  ASSERT_TRUE(router.recv(identity));
  ASSERT_TRUE(router.recv(body));
  EXPECT_EQ(body.to_string(), "hello");
  EXPECT_EQ(body.gets("User-Id"), allowed_.public_key) << "the ZAP handler names the user";
}

}  // namespace
}  // namespace server_test
}  // namespace demogym
