#include "server/connections.h"

#include <poll.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <iterator>
#include <utility>
#include <zmq_addon.hpp>

#include "core/status.h"

namespace demogym {
namespace server_internal {

// ---------------------------------------------------------------- table

void ConnectionTable::OnMessage(const std::string& key, const std::string& route, int fd,
                                Clock::time_point now) {
  // move the client to `fd`; whoever was recorded there lost it
  Peer& peer = peers_[key];
  if (peer.fd != fd) {
    if (peer.fd >= 0) {
      const auto old = by_fd_.find(peer.fd);
      if (old != by_fd_.end() && old->second == key) by_fd_.erase(old);
    }
    const auto [it, inserted] = by_fd_.try_emplace(fd, key);
    if (!inserted && it->second != key) {
      const std::string previous = it->second;
      it->second = key;
      MarkGone(previous, now);
    }
    peer.fd = fd;
  }
  peer.gone = false;
  peer.route = route;
  route_holder_[route] = key;
}

void ConnectionTable::OnDisconnected(int fd, Clock::time_point now) {
  const auto it = by_fd_.find(fd);
  if (it == by_fd_.end()) return;  // a connection that sent nothing, or a replaced one
  const std::string key = it->second;
  by_fd_.erase(it);
  MarkGone(key, now);
}

void ConnectionTable::MarkGone(const std::string& key, Clock::time_point now) {
  Peer& peer = peers_[key];
  if (!peer.gone) {
    peer.gone = true;
    peer.gone_since = now;
  }
  peer.fd = -1;
}

bool ConnectionTable::HoldsRoute(const std::string& key, const std::string& route) const {
  const auto it = route_holder_.find(route);
  return it == route_holder_.end() || it->second == key;
}

std::vector<std::string> ConnectionTable::Gone(Clock::time_point now, double grace_s) const {
  std::vector<std::string> gone;
  for (const auto& [key, peer] : peers_) {
    if (peer.gone && std::chrono::duration<double>(now - peer.gone_since).count() > grace_s) {
      gone.push_back(key);
    }
  }
  std::sort(gone.begin(), gone.end());
  return gone;
}

std::vector<std::string> ConnectionTable::GoneOldestFirst() const {
  std::vector<std::pair<Clock::time_point, std::string>> gone;
  for (const auto& [key, peer] : peers_) {
    if (peer.gone) gone.emplace_back(peer.gone_since, key);
  }
  std::sort(gone.begin(), gone.end());
  std::vector<std::string> keys;
  keys.reserve(gone.size());
  for (auto& entry : gone) keys.push_back(std::move(entry.second));
  return keys;
}

double ConnectionTable::GoneFor(const std::string& key, Clock::time_point now) const {
  const auto it = peers_.find(key);
  if (it == peers_.end() || !it->second.gone) return 0.0;
  return std::chrono::duration<double>(now - it->second.gone_since).count();
}

bool ConnectionTable::IsGone(const std::string& key) const {
  const auto it = peers_.find(key);
  return it != peers_.end() && it->second.gone;
}

void ConnectionTable::Forget(const std::string& key) {
  const auto it = peers_.find(key);
  if (it == peers_.end()) return;
  const auto fd = by_fd_.find(it->second.fd);
  if (fd != by_fd_.end() && fd->second == key) by_fd_.erase(fd);
  const auto holder = route_holder_.find(it->second.route);
  if (holder != route_holder_.end() && holder->second == key) route_holder_.erase(holder);
  peers_.erase(it);
}

// ---------------------------------------------------------------- monitor

void ConnectionMonitor::Attach(zmq::socket_t* router, bool curve) {
  const std::string endpoint =
      "inproc://demogym-monitor-" + std::to_string(reinterpret_cast<uintptr_t>(this));
  int events = ZMQ_EVENT_DISCONNECTED;
  if (curve) {
    events |= ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL | ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL |
              ZMQ_EVENT_HANDSHAKE_FAILED_AUTH;
  }
  if (zmq_socket_monitor(router->handle(), endpoint.c_str(), events) != 0) {
    throw Internal(std::string("cannot monitor the ROUTER: ") + zmq_strerror(zmq_errno()));
  }
  socket_ = std::make_unique<zmq::socket_t>(*context_, zmq::socket_type::pair);
  socket_->set(zmq::sockopt::linger, 0);
  socket_->set(zmq::sockopt::rcvhwm, 0);
  socket_->connect(endpoint);
  fd_ = socket_->get(zmq::sockopt::fd);
}

bool ConnectionMonitor::MaySignal() const {
  if (fd_ < 0) return true;
  pollfd item{fd_, POLLIN, 0};
  return ::poll(&item, 1, 0) != 0;
}

void ConnectionMonitor::Drain(ConnectionTable* table, Clock::time_point now) {
  // frame 1: uint16 event, uint32 value (the fd, or an error); frame 2: the
  // peer's address
  if (socket_ == nullptr) return;
  std::vector<zmq::message_t> frames;
  while (zmq::recv_multipart(*socket_, std::back_inserter(frames), zmq::recv_flags::dontwait)) {
    if (frames.size() >= 2 && frames[0].size() >= 6) {
      uint16_t event = 0;
      uint32_t value = 0;
      std::memcpy(&event, frames[0].data(), sizeof(event));
      std::memcpy(&value, static_cast<const char*>(frames[0].data()) + 2, sizeof(value));
      const std::string address = frames[1].to_string();
      if (event == ZMQ_EVENT_DISCONNECTED) {
        if (table != nullptr) table->OnDisconnected(static_cast<int>(value), now);
      } else if (event == ZMQ_EVENT_HANDSHAKE_FAILED_AUTH) {
        log_("refused a connection on " + address + ": the ZAP handler refused its key (status " +
             std::to_string(value) + ")");
      } else {
        char code[16];
        std::snprintf(code, sizeof(code), "0x%x", value);
        log_("refused a connection on " + address + ": the CURVE handshake failed (" +
             (event == ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL ? "protocol error " : "error ") + code +
             "): a client without CURVE or with the wrong server key; clients need "
             "--curve-server-key and --curve-secret-key");
      }
    }
    frames.clear();
  }
}

}  // namespace server_internal
}  // namespace demogym
