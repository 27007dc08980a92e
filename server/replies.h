// How replies leave the front end: a ReplySink (the ROUTER socket, or an
// in-memory list in direct mode) behind a Replier that serializes each reply,
// remembers it for retries (ReplyCache) and answers retries from there.
#ifndef DEMOGYM_SERVER_REPLIES_H_
#define DEMOGYM_SERVER_REPLIES_H_

#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <set>
#include <string>
#include <unordered_map>
#include <vector>
#include <zmq.hpp>

#include "core/status.h"
#include "proto/demogym.pb.h"
#include "server/config.h"
#include "server/connections.h"
#include "server/log.h"
#include "server/reply_cache.h"
#include "server/request_in_progress.h"

namespace demogym {
namespace server_internal {

// Where serialized replies go.
// The request_id of a serialized Request without parsing it (field 1 comes
// first in any standard serialization); 0 if it is not there.
uint64_t PeekRequestId(const zmq::message_t& payload);

class ReplySink {
 public:
  virtual ~ReplySink() = default;
  // Sends `body` (one frame) to routing id `route`, after an empty
  // delimiter frame for a REQ client; may take the bytes out of `body`.
  virtual void Send(const std::string& route, bool delimiter, zmq::message_t* body) = 0;
};

// The unread reply bytes of one routing id (docs/design.md §11.9): the
// bytes handed to libzmq and not yet released by it (written to the
// kernel's socket or dropped with the connection), shared with libzmq's I/O
// threads, which release them.
struct UnreadCredit;
struct UnreadSignal;

// Over a ROUTER socket (not owned, with ZMQ_ROUTER_MANDATORY): [identity,
// (empty), body]. Per routing id it hands libzmq at most
// --max-unread-reply-bytes of replies the client has not read (one reply
// larger than that goes alone); the rest wait here in order and go out as
// libzmq releases earlier ones (fd() signals that) or the client sends
// anything (Retry). Never drops a reply, but to a client that has gone
// (EHOSTUNREACH: its retry is answered from the reply cache).
class SocketReplySink final : public ReplySink {
 public:
  SocketReplySink(zmq::socket_t* router, std::size_t max_unread_per_client,
                  std::size_t max_unread_total);
  ~SocketReplySink() override;
  void Send(const std::string& route, bool delimiter, zmq::message_t* body) override;
  // Whether anything was sent since the last call: a send may process the
  // ROUTER's pending commands and so consume its ZMQ_FD's signal of a
  // waiting message (the front end then checks ZMQ_EVENTS before it sleeps).
  bool TakeSent() {
    const bool sent = sent_;
    sent_ = false;
    return sent;
  }
  // Readable when libzmq released bytes of a routing id with replies
  // waiting here; the front end then calls RetryAll.
  int fd() const;
  // Hands libzmq the waiting replies of `route` that fit its budget now.
  void Retry(const std::string& route);
  // The same for every routing id with replies waiting (clears fd()).
  void RetryAll();
  // Whether replies wait here (the front end then retries every few ms: a
  // pipe that was full (EAGAIN) signals nothing when it drains).
  bool HasWaiting() const { return !waiting_routes_.empty(); }
  // Bytes a Demonstrate/Evaluate of `route` was promised (its predicted
  // reply) count against its budget from acceptance until its reply is
  // sent (negative `bytes` to release).
  void Promise(const std::string& route, int64_t bytes);
  // Empty if `route` may be given new work whose reply is about `more`
  // bytes (0: not known yet), else why not (the message of a
  // RESOURCE_EXHAUSTED naming the flag): its unread, waiting and promised
  // reply bytes would pass --max-unread-reply-bytes (a client holding
  // nothing may always ask once), or those of all clients together
  // --max-unread-reply-bytes-total.
  std::string Refusal(const std::string& route, std::size_t more) const;
  // Whether a reply to `route` may still be queued: a client past its
  // budget gets small replies (refusals, pongs) up to an allowance of 1 MiB
  // more; past that its requests are dropped unanswered (with a log line).
  bool MayQueue(const std::string& route) const;
  // The reply bytes held for `route` (unread in libzmq, waiting here,
  // promised) and for all routing ids together.
  std::size_t HeldBytes(const std::string& route) const;
  std::size_t TotalBytes() const;
  // Forgets the routing ids that hold nothing (housekeeping).
  void Sweep();

 private:
  struct Waiting {
    bool delimiter = false;
    zmq::message_t body;
  };
  struct Route {
    std::shared_ptr<UnreadCredit> credit;
    std::deque<Waiting> waiting;
    std::size_t waiting_bytes = 0;
    int64_t promised = 0;
  };
  Route& RouteFor(const std::string& route);
  // hands `body` to libzmq if its budget and pipe allow; false: keep it
  enum class Handed { kSent, kFull, kGone };
  Handed TryHand(const std::string& route, Route* r, bool delimiter, zmq::message_t* body);
  void Prune(const std::string& route);

  zmq::socket_t* router_;
  const std::size_t max_unread_;
  const std::size_t max_unread_total_;
  std::shared_ptr<UnreadSignal> signal_;
  std::unordered_map<std::string, Route> routes_;
  std::set<std::string> waiting_routes_;
  std::size_t waiting_total_ = 0;
  int64_t promised_total_ = 0;
  bool sent_ = false;
};

// Keeps the reply bodies in order (direct mode: Server::HandleDirect).
class CollectingReplySink final : public ReplySink {
 public:
  void Send(const std::string& route, bool delimiter, zmq::message_t* body) override;
  // The replies since the last call.
  std::vector<std::string> Take();

 private:
  std::vector<std::string> replies_;
};

// The reply path of every request. Front end thread only.
class Replier {
 public:
  // `config` (CURVE or not, the drop_reply_for_testing hook) and `cache`
  // must outlive it.
  Replier(const ServerConfig& config, ReplyCache* cache, Logger log)
      : config_(config), curve_(!config.curve_secret_key_file.empty()), cache_(cache), log_(log) {}

  // Must be called before the first reply; `sink` must outlive its use.
  void set_sink(ReplySink* sink) { sink_ = sink; }
  // With a socket: replies go only to a routing id whose latest message came
  // from the reply's owner (`connections` must outlive its use).
  void set_connections(const ConnectionTable* connections) { connections_ = connections; }
  // Serializes `reply`, remembers it in the scope of `op` (Op::cached) and
  // sends it, unless ServerConfig::drop_reply_for_testing drops it.
  void Send(const Op& op, const v1::Reply& reply);
  // The same for a reply already serialized into `body`.
  void SendSerialized(const Op& op, zmq::message_t* body);
  // Logs and sends an error reply to `op`.
  void SendError(const Op& op, ErrorCode code, const std::string& message);
  // Answers a retry of `op` from the cache, in the client's scope
  // (handle == 0) or in the handle's; true if `op` was one (a retry of a
  // request in flight gets no reply of its own: the first one's answers it).
  bool AnswerRetry(const Op& op, uint64_t handle);
  // Sends an already serialized reply to the owner key `client`'s routing id,
  // unless another key holds that routing id now (set_connections): then
  // it is dropped and the owner's retry gets it from the cache.
  void SendBody(const std::string& client, bool delimiter, zmq::message_t* body);
  // "client <hex> [key <key>]" for the log.
  std::string Name(const std::string& client) const { return ClientName(curve_, client); }

 private:
  const ServerConfig& config_;
  const bool curve_;
  ReplyCache* cache_;
  const Logger log_;
  ReplySink* sink_ = nullptr;
  const ConnectionTable* connections_ = nullptr;
};

}  // namespace server_internal
}  // namespace demogym

#endif  // DEMOGYM_SERVER_REPLIES_H_
