// Exactly-once retries (docs/design.md §2, §11): a client that sends a
// request again with the same nonzero request_id (a Lazy Pirate retry after a
// lost reply) gets the reply of the first one, and the request is applied
// once. The cache has two kinds of scope, each remembering one reply:
//   - a handle: the last Reset/Step reply on it (looked up once the handle is
//     idle, so the retry of a request still being served waits for it);
//   - a client: its last handle-less reply (Make, Close, Demonstrate,
//     Evaluate) and the request_ids of those still being served.
// Replies are kept as zmq messages that share the sent bytes (reference
// counted), never copied. The large client-scope replies of requests that
// may run again (Demonstrate and Evaluate; at least kEvictableBytes) count
// against a byte budget
// (--max-cached-reply-bytes); beyond it the least recently remembered are
// dropped and a retry of one runs again (those requests change no state and
// are seeded, so the reply is the same bytes). Front end thread only.
#ifndef DEMOGYM_SERVER_REPLY_CACHE_H_
#define DEMOGYM_SERVER_REPLY_CACHE_H_

#include <cstddef>
#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <unordered_map>
#include <zmq.hpp>

namespace demogym {
namespace server_internal {

class ReplyCache {
 public:
  enum class Status {
    kMiss,      // not a retry: serve it
    kInFlight,  // a retry of a request still being served: its reply answers both
    kHit,       // a retry of the last request of the scope: send `reply` again
  };
  struct Answer {
    Status status = Status::kMiss;
    zmq::message_t reply;  // with kHit: the remembered reply (shared bytes)
  };

  // Droppable client-scope replies of this size or more count against the
  // budget; smaller ones and the others (Make, Close) are never dropped.
  static constexpr std::size_t kEvictableBytes = 64 << 10;

  // `max_evictable_bytes`: the budget of the large client-scope replies.
  explicit ReplyCache(std::size_t max_evictable_bytes = SIZE_MAX)
      : max_evictable_bytes_(max_evictable_bytes) {}

  // What to do with request `request_id` from `client`, in the client's scope
  // (handle == 0) or in handle `handle`'s, which only its owner hits.
  // request_id 0 is never a retry.
  Answer Lookup(const std::string& client, uint64_t handle, uint64_t request_id);
  // Notes that `request_id` of `client` is being served (client scope) until
  // Remember(client, 0, request_id, ...).
  void MarkInFlight(const std::string& client, uint64_t request_id);
  // Remembers `reply` (sharing its bytes) as the answer to `request_id` in
  // the scope, replacing the scope's previous one; with handle == 0 the
  // request is no longer in flight. Nothing for request_id 0. `droppable`:
  // the request changes no state and gives the same reply when run again
  // (Demonstrate, Evaluate), so its reply may be dropped for the budget.
  void Remember(const std::string& client, uint64_t handle, uint64_t request_id,
                zmq::message_t* reply, bool droppable = false);
  // A closed or expired handle, a forgotten client: their scope goes.
  void ForgetHandle(uint64_t handle) { handles_.erase(handle); }
  void ForgetClient(const std::string& client);
  void Clear();
  // The bytes of the large client-scope replies kept now.
  std::size_t evictable_bytes() const { return evictable_bytes_; }

 private:
  struct HandleScope {
    std::string owner;
    uint64_t request_id = 0;
    zmq::message_t reply;
  };
  struct ClientScope {
    uint64_t request_id = 0;
    zmq::message_t reply;
    std::set<uint64_t> in_flight;
    uint64_t stamp = 0;  // its key in evictable_ when the reply is large, else 0
  };
  // Drops the reply of `scope` from the budget's books (not the in-flight ids).
  void Unaccount(ClientScope* scope);

  std::unordered_map<uint64_t, HandleScope> handles_;
  std::unordered_map<std::string, ClientScope> clients_;
  const std::size_t max_evictable_bytes_;
  std::size_t evictable_bytes_ = 0;
  std::map<uint64_t, std::string> evictable_;  // stamp -> client, oldest first
  uint64_t next_stamp_ = 1;
};

}  // namespace server_internal
}  // namespace demogym

#endif  // DEMOGYM_SERVER_REPLY_CACHE_H_
