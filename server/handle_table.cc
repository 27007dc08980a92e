#include "server/handle_table.h"

#include <algorithm>
#include <utility>

#include "core/status.h"
#include "server/log.h"

namespace demogym {
namespace server_internal {
namespace {

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

}  // namespace

bool HandleTable::Touch(const std::string& client, Clock::time_point now) {
  auto [it, inserted] = clients_.try_emplace(client);
  it->second.last_seen = now;
  return inserted;
}

void HandleTable::CheckRoomFor(const std::string& id, int64_t n) const {
  if (n > config_.max_batch) {
    throw ResourceExhausted("num_envs = " + std::to_string(n) +
                            " exceeds the server's batch limit of " +
                            std::to_string(config_.max_batch) +
                            " envs per handle (--max-batch); make several handles or "
                            "restart the server with a larger --max-batch");
  }
  static const Client kUnknown;
  const auto it = clients_.find(id);
  const Client& client = it != clients_.end() ? it->second : kUnknown;
  if (!client.holds_envs()) {
    const auto holding = std::count_if(clients_.begin(), clients_.end(),
                                       [](const auto& c) { return c.second.holds_envs(); });
    if (holding >= config_.max_clients) {
      throw ResourceExhausted("the server already serves " + std::to_string(holding) +
                              " clients holding envs, its limit (--max-clients " +
                              std::to_string(config_.max_clients) +
                              "); retry after another client closes its handles");
    }
  }
  if (client.envs + n > config_.max_envs_per_client) {
    throw ResourceExhausted("making " + std::to_string(n) + " envs would give this client " +
                            std::to_string(client.envs + n) +
                            " envs, above the server's limit of " +
                            std::to_string(config_.max_envs_per_client) +
                            " (--max-envs-per-client); Close handles you no longer need");
  }
  // the whole server's envs, Makes in flight included (docs/design.md §11)
  int64_t total = 0;
  for (const auto& c : clients_) total += c.second.envs;
  if (total + n > config_.max_envs_total) {
    throw ResourceExhausted("making " + std::to_string(n) + " envs would give the server " +
                            std::to_string(total + n) + " envs over all clients, above its " +
                            "limit of " + std::to_string(config_.max_envs_total) +
                            " (--max-envs-total); retry after handles are closed, or restart "
                            "the server with a larger --max-envs-total");
  }
}

Shortage HandleTable::ShortageFor(const std::string& id, int64_t n) const {
  const auto it = clients_.find(id);
  const bool holds = it != clients_.end() && it->second.holds_envs();
  int64_t holding = 0;
  int64_t total = 0;
  for (const auto& c : clients_) {
    holding += c.second.holds_envs() ? 1 : 0;
    total += c.second.envs;
  }
  if (!holds && holding >= config_.max_clients) return Shortage::kClients;
  if (total + n > config_.max_envs_total) return Shortage::kEnvsTotal;
  return Shortage::kNone;
}

void HandleTable::BeginMake(const std::string& id, int64_t n) {
  Client& c = clients_[id];
  c.envs += n;
  ++c.pending_makes;
}

void HandleTable::EndMake(const std::string& id, int64_t n, bool made) {
  Client& c = clients_[id];
  --c.pending_makes;
  if (!made) c.envs -= n;
}

Handle* HandleTable::Add(std::unique_ptr<Handle> handle) {
  Handle* h = handle.get();
  clients_[h->owner].handles.insert(h->id);
  handles_.emplace(h->id, std::move(handle));
  return h;
}

Handle& HandleTable::Lookup(const std::string& client, uint64_t id) {
  const auto it = handles_.find(id);
  if (it == handles_.end()) {
    const auto expired = expired_.find(id);
    if (expired != expired_.end() && expired->second.owner == client) {
      if (expired->second.why == Expiry::kEvicted) {
        throw NotFound("handle " + std::to_string(id) +
                       " was freed: its client disconnected and the server, at its limit of "
                       "clients or envs (--max-clients, --max-envs-total), gave the room to "
                       "another client; Make a new one");
      }
      if (expired->second.why == Expiry::kDisconnected) {
        throw NotFound("handle " + std::to_string(id) +
                       " expired: its client disconnected and sent nothing for " +
                       FormatNumber(config_.disconnect_grace_s) +
                       " s (--disconnect-grace-s); Make a new one");
      }
      throw NotFound("handle " + std::to_string(id) + " expired after " +
                     FormatNumber(config_.idle_expiry_s) +
                     " s idle (--idle-expiry-s); Make a new one");
    }
    throw NotFound("handle " + std::to_string(id) +
                   " not found: it was never made or has been closed; Make a new one");
  }
  if (it->second->owner != client) {
    throw NotFound("handle " + std::to_string(id) +
                   " is not one of yours: handles belong to the client that made them "
                   "(its ZeroMQ routing id and, with CURVE, its key)");
  }
  return *it->second;
}

Handle* HandleTable::Find(uint64_t id) {
  const auto it = handles_.find(id);
  return it == handles_.end() ? nullptr : it->second.get();
}

std::deque<std::unique_ptr<Op>> HandleTable::Remove(Handle* h) {
  Client& client = clients_[h->owner];
  client.handles.erase(h->id);
  client.envs -= h->num_envs;
  std::deque<std::unique_ptr<Op>> waiting = std::move(h->queue);
  handles_.erase(h->id);
  return waiting;
}

std::vector<Handle*> HandleTable::IdleHandles(Clock::time_point now) const {
  std::vector<Handle*> idle;
  if (config_.idle_expiry_s <= 0) return idle;
  for (const auto& [id, h] : handles_) {
    if (Seconds(now - h->last_used) > config_.idle_expiry_s && h->current == nullptr) {
      idle.push_back(h.get());
    }
  }
  // oldest first, so that the tombstones forgotten first are the oldest
  std::sort(idle.begin(), idle.end(), [](const Handle* x, const Handle* y) {
    return x->last_used != y->last_used ? x->last_used < y->last_used : x->id < y->id;
  });
  return idle;
}

void HandleTable::AddTombstone(const Handle& h, Expiry why) {
  expired_[h.id] = Tombstone{h.owner, why};
  expired_order_.push_back(h.id);
  while (expired_order_.size() > config_.expired_tombstones) {
    expired_.erase(expired_order_.front());
    expired_order_.pop_front();
  }
}

std::vector<std::string> HandleTable::ForgetIdleClients(Clock::time_point now) {
  std::vector<std::string> forgotten;
  for (auto it = clients_.begin(); it != clients_.end();) {
    if (!it->second.holds_envs() && Seconds(now - it->second.last_seen) > kForgetIdleClientS) {
      forgotten.push_back(it->first);
      it = clients_.erase(it);
    } else {
      ++it;
    }
  }
  return forgotten;
}

bool HandleTable::ForgetClient(const std::string& client) {
  const auto it = clients_.find(client);
  if (it == clients_.end()) return true;
  if (it->second.holds_envs()) return false;
  clients_.erase(it);
  return true;
}

void HandleTable::Clear() { handles_.clear(); }

}  // namespace server_internal
}  // namespace demogym
