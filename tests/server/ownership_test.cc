// Handles and cached replies belong to the owner key (docs/design.md §11.8):
// with CURVE, another allowed key that forges a client's routing id is another
// client, and the log names both by routing id and key. The process-level
// version (the victim's env untouched, after it left too) is
// tests/clients/python/test_ownership.py.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "core/curve_keys.h"
#include "envs/common/registry.h"
#include "server/server.h"
#include "tests/server/server_fixture.h"

namespace demogym {
namespace server_test {
namespace {

class ServerOwnershipTest : public ServerTest {
 protected:
  void SetUp() override {
    if (!CurveAvailable()) GTEST_SKIP() << "libzmq without CURVE";
    char pattern[] = "/tmp/demogym-ownership-XXXXXX";
    ASSERT_NE(mkdtemp(pattern), nullptr);
    dir_ = pattern;
    server_keys_ = NewCurveKeyPair();
    alice_ = NewCurveKeyPair();
    bob_ = NewCurveKeyPair();
    WriteCurveKeyPair(dir_ + "/server", server_keys_);
    std::ofstream(dir_ + "/allowed") << alice_.public_key << "\n" << bob_.public_key << "\n";
  }
  void TearDown() override {
    if (server_ != nullptr) server_->Stop();
    if (!dir_.empty()) std::filesystem::remove_all(dir_);
  }

  std::unique_ptr<TestClient> Connect(const CurveKeyPair& keys, const std::string& route) {
    TestClient::Options options;
    options.routing_id = route;
    options.curve_server_key = server_keys_.public_key;
    options.curve_public_key = keys.public_key;
    options.curve_secret_key = keys.secret_key;
    return std::make_unique<TestClient>(&context_, server_->endpoint(), zmq::socket_type::dealer,
                                        options);
  }

  std::string dir_;
  CurveKeyPair server_keys_;
  CurveKeyPair alice_;
  CurveKeyPair bob_;
};

TEST_F(ServerOwnershipTest, AForgedRoutingIdOwnsNothingAndTheLogNamesTheKeys) {
  ServerConfig config;
  config.bind = "tcp://127.0.0.1:*";
  config.threads = 1;
  config.curve_secret_key_file = dir_ + "/server.key";
  config.allow_keys_file = dir_ + "/allowed";
  server_ = std::make_unique<Server>(config, BuiltinEnvs());  // logging on
  server_->Start();
  ::testing::internal::CaptureStderr();
  auto alice = Connect(alice_, "dg-alice");
  const uint64_t handle = MakeResetHandle(alice.get(), 1, 7);  // request_ids 1, 2
  auto bob = Connect(bob_, "dg-alice");
  v1::Reply pong = bob->Call(Ping());  // request_id 1: Alice's Make was 1
  EXPECT_TRUE(pong.has_pong()) << pong.DebugString();
  // request_id 2: Alice's Reset on the handle was 2
  ExpectError(bob->Call(Step(handle, {0.0})), v1::Error::NOT_FOUND, "not one of yours");
  ExpectError(bob->Call(Reset(handle)), v1::Error::NOT_FOUND, "not one of yours");
  ExpectError(bob->Call(Close(handle)), v1::Error::NOT_FOUND, "not one of yours");
  const std::string log = ::testing::internal::GetCapturedStderr();
  const std::string route_hex = "client 64672d616c696365";  // "dg-alice"
  EXPECT_NE(log.find("new " + route_hex + " key " + alice_.public_key), std::string::npos) << log;
  EXPECT_NE(log.find("new " + route_hex + " key " + bob_.public_key), std::string::npos) << log;
  EXPECT_NE(log.find("from " + route_hex + " key " + bob_.public_key + ": handle"),
            std::string::npos)
      << log;
}

}  // namespace
}  // namespace server_test
}  // namespace demogym
