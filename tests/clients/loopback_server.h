// What the client tests share: a Server started on tcp://127.0.0.1:* (a free
// port) with the built-in envs and its log off, and a fixture with one
// Client connected to it.
#ifndef DEMOGYM_TESTS_CLIENTS_LOOPBACK_SERVER_H_
#define DEMOGYM_TESTS_CLIENTS_LOOPBACK_SERVER_H_

#include <gtest/gtest.h>

#include <memory>
#include <utility>

#include "clients/cpp/client.h"
#include "envs/common/registry.h"
#include "server/server.h"

namespace demogym {

// `config` with its bind and log overridden; Start() has returned.
inline std::unique_ptr<Server> StartLoopbackServer(ServerConfig config = {}) {
  config.bind = "tcp://127.0.0.1:*";
  config.log = false;
  auto server = std::make_unique<Server>(std::move(config), BuiltinEnvs());
  server->Start();
  return server;
}

// A loopback server with default limits and one Client of it, per test.
class LoopbackClientTest : public ::testing::Test {
 protected:
  void SetUp() override {
    server_ = StartLoopbackServer();
    client_ = std::make_unique<Client>(server_->endpoint());
  }
  void TearDown() override {
    client_.reset();
    server_->Stop();
  }
  std::unique_ptr<Server> server_;
  std::unique_ptr<Client> client_;
};

}  // namespace demogym

#endif  // DEMOGYM_TESTS_CLIENTS_LOOPBACK_SERVER_H_
