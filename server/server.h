// demogym-server: a ZeroMQ ROUTER front end in front of worker threads that
// own the environments (SPEC §2).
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

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "envs/common/registry.h"
#include "teachers/common/teacher.h"

namespace demogym {

struct ServerConfig {
  std::string bind = "tcp://127.0.0.1:5555";
  int threads = 0;                            // 0: one worker per core
  std::size_t max_message_bytes = 64u << 20;  // --max-message-bytes
  int max_envs_per_client = 4096;             // --max-envs-per-client
  int max_batch = 4096;                       // --max-batch (num_envs of one handle)
  int max_clients = 256;                      // --max-clients
  double idle_expiry_s = 0.0;                 // --idle-expiry-s, 0 = never
  int max_episodes = 256;                     // --max-episodes: of one Demonstrate/Evaluate
  bool log = true;                            // a line per client connect and per error (stderr)
};

class Server {
 public:
  Server(ServerConfig config, const EnvRegistry& registry,
         const TeacherRegistry& teachers = BuiltinTeachers());
  ~Server();  // stops and joins
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  // Binds and starts the front end and worker threads. Throws Error on a
  // bad endpoint or a port in use.
  void Start();
  // The bound endpoint (ZMQ_LAST_ENDPOINT), e.g. "tcp://127.0.0.1:41234".
  std::string endpoint() const;
  // Asks the threads to stop and joins them. Idempotent.
  void Stop();
  // Blocks until Stop() is called from another thread.
  void Wait();
  const ServerConfig& config() const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace demogym

#endif  // DEMOGYM_SERVER_SERVER_H_
