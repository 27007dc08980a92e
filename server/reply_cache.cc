#include "server/reply_cache.h"

namespace demogym {
namespace server_internal {

ReplyCache::Answer ReplyCache::Lookup(const std::string& client, uint64_t handle,
                                      uint64_t request_id) {
  Answer answer;
  if (request_id == 0) return answer;
  if (handle != 0) {
    const auto it = handles_.find(handle);
    if (it == handles_.end() || it->second.owner != client || it->second.request_id != request_id) {
      return answer;
    }
    answer.status = Status::kHit;
    answer.reply.copy(it->second.reply);
    return answer;
  }
  const auto it = clients_.find(client);
  if (it == clients_.end()) return answer;
  if (it->second.in_flight.count(request_id) > 0) {
    answer.status = Status::kInFlight;
  } else if (it->second.request_id == request_id) {
    answer.status = Status::kHit;
    answer.reply.copy(it->second.reply);
  }
  return answer;
}

void ReplyCache::MarkInFlight(const std::string& client, uint64_t request_id) {
  if (request_id != 0) clients_[client].in_flight.insert(request_id);
}

void ReplyCache::Remember(const std::string& client, uint64_t handle, uint64_t request_id,
                          zmq::message_t* reply) {
  // zmq_msg_copy shares the bytes (reference counted) instead of copying them
  if (request_id == 0) return;
  if (handle != 0) {
    const auto [it, made] = handles_.try_emplace(handle);
    HandleScope& scope = it->second;
    if (made) scope.owner = client;  // a handle's owner never changes
    scope.request_id = request_id;
    scope.reply.copy(*reply);
    return;
  }
  ClientScope& scope = clients_[client];
  scope.in_flight.erase(request_id);
  scope.request_id = request_id;
  scope.reply.copy(*reply);
}

void ReplyCache::Clear() {
  handles_.clear();
  clients_.clear();
}

}  // namespace server_internal
}  // namespace demogym
