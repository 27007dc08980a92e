// Which connection each client is on and which clients have gone
// (docs/design.md §11.8): the ROUTER's socket monitor (both modes: closed
// connections; with CURVE also failed handshakes, which it logs) and the
// table that maps its events to clients. libzmq 4.3 without the draft API has
// no ZMQ_ROUTER_NOTIFY, so a message's connection is its ZMQ_SRCFD and a
// closed connection is the monitor's ZMQ_EVENT_DISCONNECTED with that fd.
// Front end thread only.
#ifndef DEMOGYM_SERVER_CONNECTIONS_H_
#define DEMOGYM_SERVER_CONNECTIONS_H_

#include <chrono>
#include <cstddef>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>
#include <zmq.hpp>

#include "server/log.h"

namespace demogym {
namespace server_internal {

using Clock = std::chrono::steady_clock;

// The clients' connections. A client (an OwnerKey, server/request_in_progress.h) is on the
// connection (fd) its latest message came on; it is gone from the moment
// that connection closes until its next message. A reconnect (Lazy Pirate
// retry, ROUTER handover) brings a new fd, so the old fd's close does not
// touch the reconnected client.
class ConnectionTable {
 public:
  // A message of `key` with routing id `route` came on connection `fd` at
  // `now`: the client is there, not gone. Another client recorded on `fd`
  // lost that connection (its close was not seen yet) and is gone from now.
  void OnMessage(const std::string& key, const std::string& route, int fd, Clock::time_point now);
  // Connection `fd` closed at `now`: the client whose current connection it
  // is (if any) is gone from now.
  void OnDisconnected(int fd, Clock::time_point now);
  // False when the latest message with routing id `route` came from another
  // key: the ROUTER then sends to `route` over that key's connection, so a
  // reply of `key` must not go there (with CURVE; without, the key is the
  // routing id).
  bool HoldsRoute(const std::string& key, const std::string& route) const;
  // The clients gone for longer than `grace_s` at `now`, sorted.
  std::vector<std::string> Gone(Clock::time_point now, double grace_s) const;
  bool IsGone(const std::string& key) const;
  // Every client gone at all, the longest gone first (ties: by key).
  std::vector<std::string> GoneOldestFirst() const;
  // How long `key` has been gone at `now` (0 if it is not).
  double GoneFor(const std::string& key, Clock::time_point now) const;
  // Forgets `key` (it was forgotten by the handle table).
  void Forget(const std::string& key);
  std::size_t size() const { return peers_.size(); }

 private:
  struct Peer {
    int fd = -1;  // its current connection, -1 once it closed
    bool gone = false;
    Clock::time_point gone_since;
    std::string route;
  };
  void MarkGone(const std::string& key, Clock::time_point now);

  std::unordered_map<std::string, Peer> peers_;
  std::unordered_map<int, std::string> by_fd_;                 // fd -> its client
  std::unordered_map<std::string, std::string> route_holder_;  // route -> key of its latest message
};

// The ROUTER's socket monitor. Use: Attach before the ROUTER binds; poll
// fd() (its PAIR's ZMQ_FD, as a raw fd) and Drain when it is readable, and
// Drain before using a message's fd when MaySignal(); Close before the
// context is closed. A ZMQ_FD signals pending commands only, so every Drain
// reads until EAGAIN, which re-arms it.
class ConnectionMonitor {
 public:
  ConnectionMonitor(zmq::context_t* context, Logger log) : context_(context), log_(log) {}

  // Monitors `router`'s closed connections and, with `curve`, its failed
  // handshakes (a client without CURVE or with the wrong server key).
  void Attach(zmq::socket_t* router, bool curve);
  // The monitor's PAIR socket (null before Attach and after Close).
  zmq::socket_t* socket() const { return socket_.get(); }
  // Its ZMQ_FD; -1 before Attach.
  int fd() const { return fd_; }
  // Whether an event may be waiting: one poll(2) of fd(), cheaper than the
  // two system calls of a failing receive. True before Attach.
  bool MaySignal() const;
  // Reads the waiting events without blocking: logs failed handshakes and
  // tells `table` (if not null) which connections closed at `now`.
  void Drain(ConnectionTable* table, Clock::time_point now);
  void Close() {
    socket_.reset();
    fd_ = -1;
  }

 private:
  zmq::context_t* context_;
  const Logger log_;
  std::unique_ptr<zmq::socket_t> socket_;
  int fd_ = -1;
};

}  // namespace server_internal
}  // namespace demogym

#endif  // DEMOGYM_SERVER_CONNECTIONS_H_
