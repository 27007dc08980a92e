// demogym-server: a ZeroMQ ROUTER front end in front of worker threads that
// own the environments (docs/design.md §2).
//
// Threading: the front end thread owns the ROUTER socket, decodes and
// validates every request and keeps the client/handle tables. Each env
// belongs to exactly one worker thread, so env state is touched by one
// thread only and needs no locks. A vector handle's envs are split into
// contiguous shards over the workers; a Step scatters the shard actions and
// gathers the shard results into one reply. Demonstrate and Evaluate run
// whole episodes on a batch thread of their own (server/batch.h).
#ifndef DEMOGYM_SERVER_SERVER_H_
#define DEMOGYM_SERVER_SERVER_H_

#include <memory>
#include <string>
#include <vector>

#include "envs/common/registry.h"
#include "server/config.h"
#include "teachers/common/teacher.h"

namespace demogym {

class Server {
 public:
  Server(ServerConfig config, const EnvRegistry& registry,
         const TeacherRegistry& teachers = BuiltinTeachers());
  ~Server();  // stops and joins
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  // Binds and starts the front end and worker threads. Throws Error on a
  // bad endpoint, a port in use, a non-loopback bind without CURVE (unless
  // insecure) or unreadable key files.
  void Start();
  // The bound endpoint (ZMQ_LAST_ENDPOINT), e.g. "tcp://127.0.0.1:41234".
  std::string endpoint() const;
  // Fuzzing and tests: instead of Start(), serve without sockets or
  // threads. HandleDirect() decodes and dispatches one request frame from
  // client `client` (identity bytes) on the calling thread, with the envs on
  // that thread too and Demonstrate/Evaluate run at once, and returns the
  // serialized replies it produced (usually one). Not thread-safe.
  void StartDirect();
  std::vector<std::string> HandleDirect(const std::string& client, const std::string& frame);
  // Asks the threads to stop and joins them. Idempotent.
  void Stop();
  // Blocks until Stop() is called from another thread.
  void Wait();
  const ServerConfig& config() const;
  // With CURVE: the server's public key (Z85) that clients pass as
  // --curve-server-key; empty otherwise.
  std::string curve_public_key() const;
  // The ZeroMQ context its sockets are made in (libzmq's void*): a client in
  // this process reaches an inproc:// bind through it (server/embedded.h).
  void* zmq_context();

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace demogym

#endif  // DEMOGYM_SERVER_SERVER_H_
