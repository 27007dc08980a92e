// The C interface of server/embedded.h over demogym::Server.
#include "server/embedded.h"

#include <pthread.h>
#include <signal.h>

#include <atomic>
#include <cstdio>
#include <exception>
#include <memory>
#include <string>

#include "envs/common/registry.h"
#include "server/config.h"
#include "server/server.h"

namespace {

struct Embedded {
  std::unique_ptr<demogym::Server> server;
  std::string endpoint;
};

// inproc names are per context, each server has its own: the count keeps an
// endpoint of a stopped server from naming a later one
std::atomic<unsigned> g_started{0};

// Every signal blocked on this thread while it lives (the threads made
// meanwhile inherit the mask), the mask before restored after.
class SignalsBlocked {
 public:
  SignalsBlocked() {
    sigset_t all;
    sigfillset(&all);
    pthread_sigmask(SIG_BLOCK, &all, &before_);
  }
  ~SignalsBlocked() { pthread_sigmask(SIG_SETMASK, &before_, nullptr); }
  SignalsBlocked(const SignalsBlocked&) = delete;
  SignalsBlocked& operator=(const SignalsBlocked&) = delete;

 private:
  sigset_t before_;
};

void SetError(char* error, size_t error_size, const std::string& what) {
  if (error != nullptr && error_size > 0) std::snprintf(error, error_size, "%s", what.c_str());
}

}  // namespace

extern "C" void* demogym_embedded_start(int threads, char* error, size_t error_size) {
  demogym::ServerConfig config;
  config.bind = "inproc://demogym-embedded-" + std::to_string(g_started.fetch_add(1));
  config.threads = threads;
  config.log = false;
  // the threads Start() makes inherit this thread's mask: none takes a signal
  const SignalsBlocked blocked;
  try {
    auto embedded = std::make_unique<Embedded>();
    embedded->server = std::make_unique<demogym::Server>(config, demogym::BuiltinEnvs());
    embedded->server->Start();
    embedded->endpoint = embedded->server->endpoint();
    return embedded.release();
  } catch (const std::exception& e) {
    SetError(error, error_size, e.what());
    return nullptr;
  }
}

extern "C" const char* demogym_embedded_endpoint(void* server) {
  return static_cast<Embedded*>(server)->endpoint.c_str();
}

extern "C" void* demogym_embedded_context(void* server) {
  return static_cast<Embedded*>(server)->server->zmq_context();
}

extern "C" void demogym_embedded_stop(void* server) {
  delete static_cast<Embedded*>(server);  // ~Server stops and joins
}
