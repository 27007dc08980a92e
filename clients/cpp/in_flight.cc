// Several requests of one Client in flight at once (docs/design.md §2.5.1):
// Client::Send, ReceiveAny and their retries. Everything runs on the
// caller's thread; the only hand-offs are the ones of ZeroMQ itself (the
// DEALER's queue to its I/O thread and back). Nothing here allocates once a
// call's bytes and the poll list have their capacity, except ZeroMQ's own
// messages (as for Call) and a reply kept for another waiting call.
#include <algorithm>
#include <chrono>
#include <string>
#include <zmq.hpp>

#include "clients/cpp/client.h"
#include "clients/cpp/client_peer.h"
#include "clients/cpp/step_reply_reader.h"

namespace demogym {
namespace {

using Clock = std::chrono::steady_clock;

uint64_t HandleOfHandleRequest(const v1::Request& request) {
  switch (request.body_case()) {
    case v1::Request::kReset:
      return request.reset().handle();
    case v1::Request::kStep:
      return request.step().handle();
    default:
      throw InvalidArgument("only Reset and Step requests may be sent without waiting");
  }
}

void SetHandleOf(v1::Request* request, uint64_t handle) {
  if (request->has_reset()) request->mutable_reset()->set_handle(handle);
  if (request->has_step()) request->mutable_step()->set_handle(handle);
}

}  // namespace

int Client::SerializePinned(v1::Request* request, uint64_t handle, std::string* bytes) {
  const int server = ServerOfHandle(handle);
  if (server >= num_endpoints()) {
    throw NotFound("handle " + std::to_string(handle) + " was not made by this client");
  }
  // the server sees its own handle (server 0's handles are already its own)
  const uint64_t local = handle & ((uint64_t{1} << kServerShift) - 1);
  if (local != handle) SetHandleOf(request, local);
  const bool serialized = request->SerializeToString(bytes);
  if (local != handle) SetHandleOf(request, handle);
  if (!serialized) throw Internal("cannot serialize the request");
  return server;
}

void Client::Send(v1::Request* request, PendingCall* call) {
  if (call->in_flight()) {
    throw FailedPrecondition("this call is already in flight (request_id " +
                             std::to_string(call->request_id) + "); wait for its reply first");
  }
  const uint64_t handle = HandleOfHandleRequest(*request);
  const uint64_t request_id = next_request_id_++;
  request->set_request_id(request_id);
  call->server = SerializePinned(request, handle, &call->bytes);
  call->request_id = request_id;
  call->tries = 1;
  call->sent_at = Clock::now();
  call->has_early_reply = false;
  in_flight_.push_back(call);
  // without blocking: a full queue (a dead server) is answered by the retries
  (void)peers_[call->server]->socket->get().send(zmq::buffer(call->bytes),
                                                 zmq::send_flags::dontwait);
}

void Client::ForgetCall(PendingCall* call) {
  call->request_id = 0;
  const auto it = std::find(in_flight_.begin(), in_flight_.end(), call);
  if (it == in_flight_.end()) return;
  *it = in_flight_.back();
  in_flight_.pop_back();
}

void Client::Abandon(PendingCall* call) { ForgetCall(call); }

void Client::KeepEarlyReply(uint64_t request_id, const char* data, std::size_t size) {
  for (PendingCall* call : in_flight_) {
    if (call->request_id == request_id) {
      call->early_reply.assign(data, size);
      call->has_early_reply = true;
      return;
    }
  }
}

void Client::ReopenAndResend(int server) {
  // Lazy Pirate: a new socket with the same routing id (the server hands
  // the connection over), then every call in flight on it again, as sent
  Peer& peer = *peers_[server];
  peer.socket->Open();
  const Clock::time_point now = Clock::now();
  for (PendingCall* call : in_flight_) {
    if (call->server != server || call->has_early_reply) continue;
    call->sent_at = now;
    (void)peer.socket->get().send(zmq::buffer(call->bytes), zmq::send_flags::dontwait);
  }
}

AsyncReply Client::ReceiveAny(PendingCall* const* calls, int count, WireReply* wire,
                              v1::Reply* reply) {
  const auto timeout =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(config_.timeout_s));
  // answers `calls[k]` with the frame at `data`: read straight from its
  // bytes when it is a plain Reset/Step reply, else parsed
  const auto answer = [&](int k, const char* data, std::size_t size, bool is_wire) {
    AsyncReply out;
    out.index = k;
    out.data = data;
    out.size = size;
    out.parsed = !is_wire;
    calls[k]->has_early_reply = false;
    ForgetCall(calls[k]);
    return out;
  };
  for (;;) {
    // a reply another wait read first
    int servers_waited = 0;
    int one_server = -1;
    Clock::time_point first_deadline = Clock::time_point::max();
    for (int k = 0; k < count; ++k) {
      PendingCall* call = calls[k];
      if (!call->in_flight()) continue;
      if (call->has_early_reply) {
        const std::string& bytes = call->early_reply;
        const bool is_wire = ReadWireReply(bytes.data(), bytes.size(), wire);
        if (!is_wire && !reply->ParseFromArray(bytes.data(), static_cast<int>(bytes.size()))) {
          throw Internal("malformed reply from " + peers_[call->server]->endpoint);
        }
        return answer(k, bytes.data(), bytes.size(), is_wire);
      }
      if (call->server != one_server) {
        ++servers_waited;
        one_server = call->server;
      }
      first_deadline = std::min(first_deadline, call->sent_at + timeout);
    }
    if (servers_waited == 0) {
      throw FailedPrecondition("no request of these is in flight; send one before waiting");
    }
    // wait for a frame: a blocking receive with a timeout on one server
    // (cheaper than poll + receive), a poll over several
    const auto remaining =
        std::chrono::duration_cast<std::chrono::milliseconds>(first_deadline - Clock::now());
    const int wait_ms =
        static_cast<int>(std::clamp<int64_t>(remaining.count() + 1, 0, int64_t{1} << 30));
    AsyncScratch& scratch = *scratch_;
    std::vector<int>& ready = scratch.ready;
    ready.clear();
    if (servers_waited == 1) {
      ready.push_back(one_server);
      peers_[one_server]->socket->SetReceiveTimeout(wait_ms);
    } else {
      scratch.items.clear();
      scratch.servers.clear();
      for (int k = 0; k < count; ++k) {
        const int s = calls[k]->server;
        if (!calls[k]->in_flight() ||
            std::find(scratch.servers.begin(), scratch.servers.end(), s) != scratch.servers.end()) {
          continue;
        }
        scratch.servers.push_back(s);
        scratch.items.push_back({peers_[s]->socket->get().handle(), 0, ZMQ_POLLIN, 0});
      }
      zmq::poll(scratch.items.data(), scratch.items.size(), std::chrono::milliseconds(wait_ms));
      for (std::size_t i = 0; i < scratch.items.size(); ++i) {
        if ((scratch.items[i].revents & ZMQ_POLLIN) != 0) ready.push_back(scratch.servers[i]);
      }
    }
    // one frame of each ready server, until one answers a call of these
    for (const int s : ready) {
      Peer& peer = *peers_[s];
      zmq::socket_t& socket = peer.socket->get();
      const bool got = servers_waited == 1
                           ? socket.recv(peer.frame).has_value()
                           : socket.recv(peer.frame, zmq::recv_flags::dontwait).has_value();
      if (!got) continue;
      // the payload is the last frame (a REQ-style delimiter may precede)
      bool whole = true;
      while (whole && peer.frame.more()) whole = socket.recv(peer.frame).has_value();
      if (!whole) continue;
      const char* data = static_cast<const char*>(peer.frame.data());
      const std::size_t size = peer.frame.size();
      const bool is_wire = ReadWireReply(data, size, wire);
      if (!is_wire && !reply->ParseFromArray(data, static_cast<int>(size))) {
        throw Internal("malformed reply from " + peer.endpoint +
                       "; is the endpoint a demogym-server?");
      }
      const uint64_t id = is_wire ? wire->request_id : reply->request_id();
      for (int k = 0; k < count; ++k) {
        if (calls[k]->request_id == id && calls[k]->server == s) {
          return answer(k, data, size, is_wire);
        }
      }
      KeepEarlyReply(id, data, size);  // another wait's; else a late repeat
    }
    // a call past its try's deadline: the next try, or the timeout error
    const Clock::time_point now = Clock::now();
    for (int k = 0; k < count; ++k) {
      PendingCall* call = calls[k];
      if (!call->in_flight() || call->has_early_reply || now < call->sent_at + timeout) continue;
      if (call->tries >= config_.max_tries) {
        peers_[call->server]->dropped = true;
        ThrowTimeout(peers_[call->server]->endpoint, config_.timeout_s, config_.max_tries);
      }
      ++call->tries;
      ReopenAndResend(call->server);
    }
  }
}

}  // namespace demogym
