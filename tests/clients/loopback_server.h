// What the client tests share: a Server started on tcp://127.0.0.1:* (a free
// port) with the built-in envs and its log off.
#ifndef DEMOGYM_TESTS_CLIENTS_LOOPBACK_SERVER_H_
#define DEMOGYM_TESTS_CLIENTS_LOOPBACK_SERVER_H_

#include <memory>
#include <utility>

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

}  // namespace demogym

#endif  // DEMOGYM_TESTS_CLIENTS_LOOPBACK_SERVER_H_
