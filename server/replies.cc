#include "server/replies.h"

#include <utility>

#include "proto/wire.h"

namespace demogym {
namespace server_internal {

uint64_t PeekRequestId(const zmq::message_t& payload) {
  const auto* p = static_cast<const unsigned char*>(payload.data());
  const size_t size = payload.size();
  if (size < 2 || p[0] != 0x08) return 0;
  uint64_t value = 0;
  for (size_t i = 1; i < size && i <= 10; ++i) {
    value |= static_cast<uint64_t>(p[i] & 0x7f) << (7 * (i - 1));
    if ((p[i] & 0x80) == 0) return value;
  }
  return 0;
}

void SocketReplySink::Send(const std::string& route, bool delimiter, zmq::message_t* body) {
  zmq::message_t identity(route.data(), route.size());
  router_->send(identity, zmq::send_flags::sndmore);
  if (delimiter) router_->send(zmq::message_t(), zmq::send_flags::sndmore);
  router_->send(*body, zmq::send_flags::none);
  sent_ = true;
}

void CollectingReplySink::Send(const std::string&, bool, zmq::message_t* body) {
  replies_.emplace_back(static_cast<const char*>(body->data()), body->size());
}

std::vector<std::string> CollectingReplySink::Take() {
  std::vector<std::string> replies;
  replies.swap(replies_);
  return replies;
}

void Replier::Send(const Op& op, const v1::Reply& reply) {
  zmq::message_t body(reply.ByteSizeLong());
  reply.SerializeWithCachedSizesToArray(static_cast<uint8_t*>(body.data()));
  SendSerialized(op, &body);
}

void Replier::SendSerialized(const Op& op, zmq::message_t* body) {
  if (op.cached) cache_->Remember(op.client, op.cache_handle, op.request.request_id(), body);
  if (op.decoded && config_.drop_reply_for_testing && config_.drop_reply_for_testing(op.request)) {
    log_("test hook: dropped the reply to request_id " + std::to_string(op.request.request_id()));
    return;
  }
  SendBody(op.client, op.delimiter, body);
}

void Replier::SendBody(const std::string& client, bool delimiter, zmq::message_t* body) {
  const std::string route = RouteOf(curve_, client);
  if (connections_ != nullptr && !connections_->HoldsRoute(client, route)) {
    log_("dropped a reply to " + Name(client) +
         ": another key sent the latest message with its routing id");
    return;
  }
  sink_->Send(route, delimiter, body);
}

void Replier::SendError(const Op& op, ErrorCode code, const std::string& message) {
  log_(std::string("error ") + ErrorCodeName(code) + " on " +
       (op.decoded ? BodyName(op.request.body_case()) : "undecoded request") + " (request_id " +
       std::to_string(op.request.request_id()) + ") from " + Name(op.client) + ": " + message);
  v1::Reply reply;
  reply.set_request_id(op.request.request_id());
  reply.mutable_error()->set_code(ErrorCodeToWire(code));
  reply.mutable_error()->set_message(message);
  Send(op, reply);
}

bool Replier::AnswerRetry(const Op& op, uint64_t handle) {
  const uint64_t request_id = op.request.request_id();
  ReplyCache::Answer answer = cache_->Lookup(op.client, handle, request_id);
  switch (answer.status) {
    case ReplyCache::Status::kMiss:
      return false;
    case ReplyCache::Status::kInFlight:
      // still being served: its reply goes to this client when it is ready
      log_("request_id " + std::to_string(request_id) + " from " + Name(op.client) +
           " is a retry of a request still being served; its reply will answer both");
      return true;
    case ReplyCache::Status::kHit:
      break;
  }
  log_("request_id " + std::to_string(request_id) +
       (handle != 0 ? " on handle " + std::to_string(handle) : std::string()) + " from " +
       Name(op.client) + " is a retry; answered from the reply cache");
  SendBody(op.client, op.delimiter, &answer.reply);
  return true;
}

}  // namespace server_internal
}  // namespace demogym
