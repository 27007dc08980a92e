// The pieces of a Client kept out of its header (clients/cpp/client.h): the
// ZeroMQ context and DEALER of one server, and what the client knows of
// that server. Shared by client.cc (one request at a time) and in_flight.cc
// (several requests in flight, docs/design.md §2.5.1).
#ifndef DEMOGYM_CLIENTS_CPP_CLIENT_PEER_H_
#define DEMOGYM_CLIENTS_CPP_CLIENT_PEER_H_

#include <memory>
#include <string>
#include <utility>
#include <vector>
#include <zmq.hpp>

#include "clients/cpp/client.h"
#include "core/curve_keys.h"

namespace demogym {

// The context and the DEALER socket, kept out of the header. The socket is
// closed and made again by each Lazy Pirate retry, with the same routing id
// so that the server still knows the client (and its handles).
class Client::Socket {
 public:
  Socket(const std::string& endpoint, std::string routing_id, const ClientConfig& config)
      : context_(1), endpoint_(endpoint), routing_id_(std::move(routing_id)) {
    if (!config.curve_server_key.empty()) {
      curve_server_key_ = config.curve_server_key;
      curve_secret_key_ = config.curve_secret_key;
      curve_public_key_ = CurvePublicKey(curve_secret_key_);
    }
    Open();
  }
  void Open() {
    socket_.reset();  // closes the old one first (linger 0: its queue is dropped)
    socket_ = std::make_unique<zmq::socket_t>(context_, zmq::socket_type::dealer);
    socket_->set(zmq::sockopt::linger, 0);
    socket_->set(zmq::sockopt::routing_id, routing_id_);
    if (!curve_server_key_.empty()) {
      socket_->set(zmq::sockopt::curve_serverkey, curve_server_key_);
      socket_->set(zmq::sockopt::curve_publickey, curve_public_key_);
      socket_->set(zmq::sockopt::curve_secretkey, curve_secret_key_);
    }
    socket_->connect(endpoint_);
    receive_timeout_ms_ = -1;  // ZeroMQ's default
  }
  zmq::socket_t& get() { return *socket_; }
  // Sets ZMQ_RCVTIMEO unless it has that value already.
  void SetReceiveTimeout(int ms) {
    if (ms == receive_timeout_ms_) return;
    socket_->set(zmq::sockopt::rcvtimeo, ms);
    receive_timeout_ms_ = ms;
  }

 private:
  zmq::context_t context_;
  std::string endpoint_;
  std::string routing_id_;
  std::string curve_server_key_;  // empty: no CURVE
  std::string curve_public_key_;
  std::string curve_secret_key_;
  std::unique_ptr<zmq::socket_t> socket_;
  int receive_timeout_ms_ = -1;
};

// One server of the client: its endpoint and socket; `dropped` once it gave
// no reply within the tries (skipped while another server answers).
struct Client::Peer {
  std::string endpoint;
  int index = 0;  // in Client::peers_
  std::unique_ptr<Socket> socket;
  bool dropped = false;
  zmq::message_t frame;  // the last frame received, reused
};

// What Client::ReceiveAny polls, kept across calls (its capacity reused).
struct Client::AsyncScratch {
  std::vector<zmq::pollitem_t> items;
  std::vector<int> servers;  // of items, in order
  std::vector<int> ready;    // servers a frame was received from
};

}  // namespace demogym

#endif  // DEMOGYM_CLIENTS_CPP_CLIENT_PEER_H_
