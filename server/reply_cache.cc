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
                          zmq::message_t* reply, bool droppable) {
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
  // client scope: replace its reply, then keep the large ones within budget
  ClientScope& scope = clients_[client];
  Unaccount(&scope);
  scope.in_flight.erase(request_id);
  scope.request_id = request_id;
  scope.reply.copy(*reply);
  if (!droppable || scope.reply.size() < kEvictableBytes) return;
  scope.stamp = next_stamp_++;
  evictable_.emplace(scope.stamp, client);
  evictable_bytes_ += scope.reply.size();
  while (evictable_bytes_ > max_evictable_bytes_ && !evictable_.empty()) {
    ClientScope& oldest = clients_[evictable_.begin()->second];
    Unaccount(&oldest);
    oldest.request_id = 0;  // its retry is a miss: it runs again
    oldest.reply.rebuild();
  }
}

void ReplyCache::Unaccount(ClientScope* scope) {
  if (scope->stamp == 0) return;
  evictable_.erase(scope->stamp);
  evictable_bytes_ -= scope->reply.size();
  scope->stamp = 0;
}

void ReplyCache::ForgetClient(const std::string& client) {
  const auto it = clients_.find(client);
  if (it == clients_.end()) return;
  Unaccount(&it->second);
  clients_.erase(it);
}

void ReplyCache::Clear() {
  handles_.clear();
  clients_.clear();
  evictable_.clear();
  evictable_bytes_ = 0;
}

}  // namespace server_internal
}  // namespace demogym
