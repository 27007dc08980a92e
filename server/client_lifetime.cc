// Server::Impl's clients over time (docs/design.md §11.8): idle handles
// expire, clients gone past --disconnect-grace-s are forgotten, and at
// --max-clients or --max-envs-total gone clients are evicted before a live
// client is refused.

#include <chrono>
#include <set>
#include <string>

#include "server/server_impl.h"

namespace demogym {

void Server::Impl::Housekeeping(Clock::time_point now) {
  // close idle handles (their envs are freed by their workers, a tombstone
  // remembers them for the "expired" message); forget idle clients without
  // handles
  for (Handle* h : table_.IdleHandles(now)) {
    const double idle = std::chrono::duration<double>(now - h->last_used).count();
    log_("handle " + std::to_string(h->id) + " of " + replier_.Name(h->owner) + " expired after " +
         server_internal::FormatNumber(idle) + " s idle (--idle-expiry-s " +
         server_internal::FormatNumber(config_.idle_expiry_s) + ")");
    table_.AddTombstone(*h);
    requests_.Release(h);  // its queue is empty: it is not busy
  }
  for (const std::string& client : table_.ForgetIdleClients(now)) {
    cache_.ForgetClient(client);
    connections_.Forget(client);
  }
  if (config_.disconnect_grace_s > 0) {
    for (const std::string& client : connections_.Gone(now, config_.disconnect_grace_s)) {
      ReleaseGone(client);
    }
  }
}

bool Server::Impl::ReleaseHandlesOf(const std::string& client, Expiry why, int* freed) {
  // busy handles and Makes in flight wait for the next round
  if (!table_.HasClient(client)) return true;
  const std::set<uint64_t> handles = table_.client(client).handles;
  for (const uint64_t id : handles) {
    Handle* h = table_.Find(id);
    if (h == nullptr || h->current != nullptr) continue;
    table_.AddTombstone(*h, why);
    requests_.Release(h);  // its queue is empty: it is not busy
    ++*freed;
  }
  if (!table_.ForgetClient(client)) return false;
  cache_.ForgetClient(client);
  return true;
}

void Server::Impl::ReleaseGone(const std::string& client) {
  // a client whose connection closed and that sent nothing for
  // --disconnect-grace-s: free its idle handles (a tombstone answers
  // "disconnected" if it comes back), then forget it
  const bool known = table_.HasClient(client);
  int freed = 0;
  if (!ReleaseHandlesOf(client, Expiry::kDisconnected, &freed)) return;
  if (known) {
    log_(replier_.Name(client) + " disconnected and sent nothing for " +
         server_internal::FormatNumber(config_.disconnect_grace_s) +
         " s (--disconnect-grace-s): freed " + std::to_string(freed) + " handle(s) and forgot it");
  }
  connections_.Forget(client);
}

void Server::Impl::MakeRoom(const std::string& client, int64_t n) {
  // At --max-clients or --max-envs-total a live client is refused only
  // after the clients that disconnected and are still within their grace
  // (docs/design.md §11.8) have been evicted, the longest gone first, as
  // if their grace had passed. Socket mode only (direct mode has no
  // connections).
  if (monitor_ == nullptr || table_.ShortageFor(client, n) == Shortage::kNone) return;
  const auto now = Clock::now();
  if (monitor_->MaySignal()) monitor_->Drain(&connections_, now);
  for (const std::string& gone : connections_.GoneOldestFirst()) {
    const Shortage shortage = table_.ShortageFor(client, n);
    if (shortage == Shortage::kNone) return;
    if (gone == client || !table_.HasClient(gone) || !table_.client(gone).holds_envs()) continue;
    const double gone_s = connections_.GoneFor(gone, now);
    const int64_t envs = table_.client(gone).envs;
    int freed = 0;
    const bool forgotten = ReleaseHandlesOf(gone, Expiry::kEvicted, &freed);
    if (freed == 0 && !forgotten) continue;  // all its handles busy: the next round
    log_("evicted " + replier_.Name(gone) + " (disconnected " +
         server_internal::FormatNumber(gone_s) + " s ago, within its --disconnect-grace-s " +
         server_internal::FormatNumber(config_.disconnect_grace_s) + " s): freed " +
         std::to_string(freed) + " handle(s) of " + std::to_string(envs) +
         " envs to make room for " + replier_.Name(client) + " at " +
         (shortage == Shortage::kClients
              ? "--max-clients " + std::to_string(config_.max_clients)
              : "--max-envs-total " + std::to_string(config_.max_envs_total)));
    if (forgotten) connections_.Forget(gone);
  }
}

}  // namespace demogym
