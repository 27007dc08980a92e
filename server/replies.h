// How replies leave the front end: a ReplySink (the ROUTER socket, or an
// in-memory list in direct mode) behind a Replier that serializes each reply,
// remembers it for retries (ReplyCache) and answers retries from there.
#ifndef DEMOGYM_SERVER_REPLIES_H_
#define DEMOGYM_SERVER_REPLIES_H_

#include <cstdint>
#include <string>
#include <vector>
#include <zmq.hpp>

#include "core/status.h"
#include "proto/demogym.pb.h"
#include "server/connections.h"
#include "server/log.h"
#include "server/op.h"
#include "server/reply_cache.h"
#include "server/server.h"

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

// Over a ROUTER socket (not owned): [identity, (empty), body]. The ROUTER
// drops the reply of a client that has gone.
class SocketReplySink final : public ReplySink {
 public:
  explicit SocketReplySink(zmq::socket_t* router) : router_(router) {}
  void Send(const std::string& route, bool delimiter, zmq::message_t* body) override;
  // Whether anything was sent since the last call: a send may process the
  // ROUTER's pending commands and so consume its ZMQ_FD's signal of a
  // waiting message (the front end then checks ZMQ_EVENTS before it sleeps).
  bool TakeSent() {
    const bool sent = sent_;
    sent_ = false;
    return sent;
  }

 private:
  zmq::socket_t* router_;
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
