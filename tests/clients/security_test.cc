// Remote mode (docs/design.md §2, §11): CurveZMQ with a ZAP allow-list. An allowed key
// is served; a key not on the list and a client without CURVE get no reply
// at all, and the server logs the refusal. A non-loopback bind without CURVE
// is refused unless insecure.
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Core>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "clients/cpp/client.h"
#include "core/curve_keys.h"
#include "core/status.h"
#include "envs/common/registry.h"
#include "server/server.h"

namespace demogym {
namespace {

namespace fs = std::filesystem;

class SecurityTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!CurveAvailable()) GTEST_SKIP() << "libzmq without CURVE";
    char pattern[] = "/tmp/demogym-security-XXXXXX";
    ASSERT_NE(mkdtemp(pattern), nullptr);
    dir_ = pattern;
    server_keys_ = NewCurveKeyPair();
    allowed_keys_ = NewCurveKeyPair();
    WriteCurveKeyPair(dir_ + "/server", server_keys_);
    WriteCurveKeyPair(dir_ + "/alice", allowed_keys_);
    std::ofstream(dir_ + "/allowed") << "# the clients we serve\n"
                                     << allowed_keys_.public_key << "  alice\n";
  }
  void TearDown() override {
    client_.reset();
    if (server_ != nullptr) server_->Stop();
    if (!dir_.empty()) fs::remove_all(dir_);
  }

  void StartServer() {
    ServerConfig config;
    config.bind = "tcp://127.0.0.1:*";
    config.curve_secret_key_file = dir_ + "/server.key";
    config.allow_keys_file = dir_ + "/allowed";
    server_ = std::make_unique<Server>(config, BuiltinEnvs());
    server_->Start();
  }

  ClientConfig CurveClient(const CurveKeyPair& keys) const {
    ClientConfig config;
    config.timeout_s = 0.5;
    config.max_tries = 1;
    config.curve_server_key = server_keys_.public_key;
    config.curve_secret_key = keys.secret_key;
    return config;
  }

  std::string dir_;
  CurveKeyPair server_keys_;
  CurveKeyPair allowed_keys_;
  std::unique_ptr<Server> server_;
  std::unique_ptr<Client> client_;
};

TEST_F(SecurityTest, AllowedKeyIsServed) {
  testing::internal::CaptureStderr();
  StartServer();
  EXPECT_EQ(server_->curve_public_key(), server_keys_.public_key);
  ClientConfig config = CurveClient(allowed_keys_);
  config.timeout_s = 5.0;
  Client client(server_->endpoint(), config);
  EXPECT_EQ(client.Ping().rfind("demogym-server", 0), 0u);
  RemoteEnv env(&client, "CartPoleSwingUp-v0");
  env.Reset(1);
  EXPECT_EQ(env.Step(Eigen::VectorXd::Zero(1)).info.elapsed_steps, 1);
  env.Close();
  const std::string log = testing::internal::GetCapturedStderr();
  EXPECT_NE(log.find("CURVE on: server public key " + server_keys_.public_key), std::string::npos)
      << log;
}

TEST_F(SecurityTest, KeyNotOnTheListGetsNoReplyAndIsLogged) {
  testing::internal::CaptureStderr();
  StartServer();
  const CurveKeyPair stranger = NewCurveKeyPair();
  Client client(server_->endpoint(), CurveClient(stranger));
  EXPECT_THROW(client.Ping(), TimeoutError);
  server_->Stop();
  const std::string log = testing::internal::GetCapturedStderr();
  EXPECT_NE(log.find("its public key " + stranger.public_key + " is not on the allow list"),
            std::string::npos)
      << log;
}

TEST_F(SecurityTest, ClientWithoutCurveGetsNoReplyAndIsLogged) {
  testing::internal::CaptureStderr();
  StartServer();
  ClientConfig config;
  config.timeout_s = 0.5;
  config.max_tries = 1;
  Client client(server_->endpoint(), config);
  EXPECT_THROW(client.Ping(), TimeoutError);
  // the wrong server key fails the handshake too
  ClientConfig wrong = CurveClient(allowed_keys_);
  wrong.curve_server_key = NewCurveKeyPair().public_key;
  Client confused(server_->endpoint(), wrong);
  EXPECT_THROW(confused.Ping(), TimeoutError);
  server_->Stop();
  const std::string log = testing::internal::GetCapturedStderr();
  EXPECT_NE(log.find("the CURVE handshake failed"), std::string::npos) << log;
  EXPECT_EQ(log.find("new client"), std::string::npos) << "a refused client reached the server";
}

TEST_F(SecurityTest, BadKeyFilesFailAtStart) {
  ServerConfig config;
  config.bind = "tcp://127.0.0.1:*";
  config.log = false;
  config.curve_secret_key_file = dir_ + "/no-such.key";
  config.allow_keys_file = dir_ + "/allowed";
  Server server(config, BuiltinEnvs());
  try {
    server.Start();
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("demogym keygen"), std::string::npos) << e.what();
  }
  ServerConfig half;
  half.bind = "tcp://127.0.0.1:*";
  half.curve_secret_key_file = dir_ + "/server.key";
  EXPECT_THROW(Server(half, BuiltinEnvs()).Start(), Error);
}

TEST(RemoteBindTest, NonLoopbackBindWithoutCurveIsRefused) {
  for (const std::string bind : {"tcp://0.0.0.0:*", "tcp://*:*", "tcp://192.168.1.1:5555"}) {
    ServerConfig config;
    config.bind = bind;
    config.log = false;
    Server server(config, BuiltinEnvs());
    try {
      server.Start();
      FAIL() << bind << " was bound";
    } catch (const Error& e) {
      const std::string message = e.what();
      EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
      EXPECT_NE(message.find("without CURVE"), std::string::npos) << message;
      EXPECT_NE(message.find("--insecure"), std::string::npos) << message;
    }
  }
  // loopback binds need nothing
  for (const std::string bind : {"tcp://127.0.0.1:*", "ipc:///tmp/demogym-bind-test.ipc"}) {
    ServerConfig config;
    config.bind = bind;
    config.log = false;
    Server server(config, BuiltinEnvs());
    EXPECT_NO_THROW(server.Start()) << bind;
    server.Stop();
  }
}

}  // namespace
}  // namespace demogym
