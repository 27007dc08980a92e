// Exactly-once retries (docs/design.md §2, §11): a client that sends a
// request again with the same nonzero request_id (a Lazy Pirate retry after a
// lost reply) gets the reply of the first one, and the request is applied
// once. The cache has two kinds of scope, each remembering one reply:
//   - a handle: the last Reset/Step reply on it (looked up once the handle is
//     idle, so the retry of a request still being served waits for it);
//   - a client: its last handle-less reply (Make, Close, Demonstrate,
//     Evaluate) and the request_ids of those still being served.
// Replies are kept as zmq messages that share the sent bytes (reference
// counted), never copied. Front end thread only.
#ifndef DEMOGYM_SERVER_REPLY_CACHE_H_
#define DEMOGYM_SERVER_REPLY_CACHE_H_

#include <cstdint>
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

  // What to do with request `request_id` from `client`, in the client's scope
  // (handle == 0) or in handle `handle`'s, which only its owner hits.
  // request_id 0 is never a retry.
  Answer Lookup(const std::string& client, uint64_t handle, uint64_t request_id);
  // Notes that `request_id` of `client` is being served (client scope) until
  // Remember(client, 0, request_id, ...).
  void MarkInFlight(const std::string& client, uint64_t request_id);
  // Remembers `reply` (sharing its bytes) as the answer to `request_id` in
  // the scope, replacing the scope's previous one; with handle == 0 the
  // request is no longer in flight. Nothing for request_id 0.
  void Remember(const std::string& client, uint64_t handle, uint64_t request_id,
                zmq::message_t* reply);
  // A closed or expired handle, a forgotten client: their scope goes.
  void ForgetHandle(uint64_t handle) { handles_.erase(handle); }
  void ForgetClient(const std::string& client) { clients_.erase(client); }
  void Clear();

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
  };

  std::unordered_map<uint64_t, HandleScope> handles_;
  std::unordered_map<std::string, ClientScope> clients_;
};

}  // namespace server_internal
}  // namespace demogym

#endif  // DEMOGYM_SERVER_REPLY_CACHE_H_
