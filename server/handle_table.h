// The front end's tables (docs/design.md §2, §11): the clients it has seen,
// the handles they made, tombstones of expired handles, idle expiry and the
// per-client limits (--max-batch, --max-clients, --max-envs-per-client).
// Front end thread only.
#ifndef DEMOGYM_SERVER_HANDLE_TABLE_H_
#define DEMOGYM_SERVER_HANDLE_TABLE_H_

#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <set>
#include <string>
#include <unordered_map>
#include <vector>

#include "envs/common/env.h"
#include "proto/demogym.pb.h"
#include "server/config.h"
#include "server/request_in_progress.h"
#include "server/worker.h"

namespace demogym {
namespace server_internal {

using Clock = std::chrono::steady_clock;

// Why a handle was closed behind its owner's back (the tombstone's message):
// idle, its client gone for longer than the grace, or its client gone and
// evicted within the grace to make room for a live client.
enum class Expiry { kIdle, kDisconnected, kEvicted };

// Which of the whole server's limits a Make would pass (HandleTable::Shortage).
enum class Shortage { kNone, kClients, kEnvsTotal };

// A client: an OwnerKey (server/request_in_progress.h), its routing id and with CURVE its key.
struct Client {
  std::set<uint64_t> handles;
  int64_t envs = 0;  // in its handles and in Makes in flight
  int pending_makes = 0;
  Clock::time_point last_seen;
  // bytes of its requests waiting behind its busy handles (HeldRequestBytes)
  std::shared_ptr<std::size_t> queued_request_bytes = std::make_shared<std::size_t>(0);
  bool holds_envs() const { return !handles.empty() || pending_makes > 0; }
};

// A handle: the envs of one Make, split into shards over the workers.
// A Step's outputs, num_envs rows, written by the workers in place.
struct StepBuffers {
  std::vector<double> obs;  // num_envs x obs_dim
  std::vector<double> rewards;
  std::unique_ptr<bool[]> terminated;
  std::unique_ptr<bool[]> truncated;
};

struct Handle {
  uint64_t id = 0;
  std::string owner;
  EnvSpec spec;
  int num_envs = 0;
  int obs_dim = 0;
  int act_dim = 0;
  std::vector<Job> jobs;  // one per shard (worker, shard, begin, count)
  bool reset_done = false;
  bool episode_over = false;  // single-env handles: the env's episode ended
  // the longest shard of its last Reset/Step (whether the front end spins on the next)
  Clock::duration last_run_time{};
  // its last request was a Step (whether the next one may run its first
  // shard on the front end)
  bool last_was_step = false;
  Clock::time_point last_used;  // the last request on it (idle expiry)
  // the request being served (jobs in flight) and those waiting behind it
  std::unique_ptr<Op> current;
  int pending = 0;
  std::deque<std::unique_ptr<Op>> queue;
  // outputs reused across requests (no allocation on the step path but
  // the reply's message)
  StepBuffers step_out;
  v1::Reply reset_reply;
  std::vector<v1::Info*> reset_infos;
};

class HandleTable {
 public:
  // A client without handles is forgotten after this long without a request.
  static constexpr double kForgetIdleClientS = 60.0;

  // Reads the limits from `config`, which must outlive the table.
  explicit HandleTable(const ServerConfig& config) : config_(config) {}

  // Notes a request from `client` at `now`; true for a client not known yet.
  bool Touch(const std::string& client, Clock::time_point now);
  // The client (made if unknown).
  Client& client(const std::string& id) { return clients_[id]; }
  bool HasClient(const std::string& id) const { return clients_.count(id) > 0; }
  // Throws ResourceExhausted naming the flag unless `client` may make a
  // handle of `n` envs: n <= --max-batch, at most --max-clients clients hold
  // envs (counting this one) and the client's envs stay within
  // --max-envs-per-client, and all clients' envs within --max-envs-total.
  void CheckRoomFor(const std::string& client, int64_t n) const;
  // Whether a Make of `n` envs by `client` would pass --max-clients or
  // --max-envs-total, the limits that evicting gone clients can make room
  // under (docs/design.md §11.8).
  Shortage ShortageFor(const std::string& client, int64_t n) const;
  // A Make of `n` envs in flight counts against the client's limits ...
  void BeginMake(const std::string& client, int64_t n);
  // ... until it ends: made (the handle is Add()ed) or undone.
  void EndMake(const std::string& client, int64_t n, bool made);

  // A fresh handle id (1, 2, ...; never reused).
  uint64_t NewHandleId() { return next_handle_++; }
  // Registers a made handle with its owner.
  Handle* Add(std::unique_ptr<Handle> handle);
  // Handle `id` of `client`. Throws NotFound saying why not: never made or
  // closed, expired (to its owner, while its tombstone lasts) or another
  // client's.
  Handle& Lookup(const std::string& client, uint64_t id);
  Handle* Find(uint64_t id);
  // Takes `h` out of the table and out of its owner's counts and returns
  // the requests that waited on it; `h` is gone after the call.
  std::deque<std::unique_ptr<Op>> Remove(Handle* h);

  // Idle expiry (--idle-expiry-s, none when 0): the handles idle for longer
  // at `now` and not being served, longest idle first (ties: lower id).
  std::vector<Handle*> IdleHandles(Clock::time_point now) const;
  // Remembers expired handle `h` so that its owner hears "expired" (after
  // --idle-expiry-s idle or --disconnect-grace-s disconnected) rather than
  // "never made or closed"; the oldest of more than
  // ServerConfig::expired_tombstones are forgotten.
  void AddTombstone(const Handle& h, Expiry why = Expiry::kIdle);
  // Forgets the clients without envs that sent nothing for more than
  // kForgetIdleClientS at `now`; returns them.
  std::vector<std::string> ForgetIdleClients(Clock::time_point now);
  // Forgets `client` if it holds no envs (a client whose connection went,
  // once its handles are released); true if it is not known now.
  bool ForgetClient(const std::string& client);

  std::size_t num_clients() const { return clients_.size(); }
  std::size_t num_handles() const { return handles_.size(); }
  void Clear();

 private:
  const ServerConfig& config_;
  std::unordered_map<std::string, Client> clients_;
  std::unordered_map<uint64_t, std::unique_ptr<Handle>> handles_;
  struct Tombstone {
    std::string owner;
    Expiry why = Expiry::kIdle;
  };
  std::unordered_map<uint64_t, Tombstone> expired_;  // id -> owner, why
  std::deque<uint64_t> expired_order_;               // oldest first
  uint64_t next_handle_ = 1;
};

}  // namespace server_internal
}  // namespace demogym

#endif  // DEMOGYM_SERVER_HANDLE_TABLE_H_
