#include "clients/cpp/client.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <random>
#include <sstream>
#include <utility>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "clients/cpp/client_peer.h"
#include "clients/cpp/step_reply_reader.h"
#include "core/curve_keys.h"
#include "core/endpoint.h"
#include "proto/message_conversion.h"

namespace demogym {
namespace {

using Clock = std::chrono::steady_clock;

std::string FormatSeconds(double seconds) {
  std::ostringstream out;
  out << seconds;
  return out.str();
}

}  // namespace

namespace {

// A routing id unique to this Client: "dg" and 16 random hex digits.
std::string NewRoutingId() {
  std::random_device device;
  std::mt19937_64 bits((static_cast<uint64_t>(device()) << 32) ^ device() ^
                       static_cast<uint64_t>(Clock::now().time_since_epoch().count()));
  static const char kDigits[] = "0123456789abcdef";
  std::string id = "dg";
  uint64_t value = bits();
  for (int i = 0; i < 16; ++i, value >>= 4) id.push_back(kDigits[value & 15]);
  return id;
}

}  // namespace

namespace {

std::vector<std::string> SplitEndpoints(const std::string& endpoints) {
  std::vector<std::string> out;
  std::size_t begin = 0;
  while (begin <= endpoints.size()) {
    std::size_t end = endpoints.find(',', begin);
    if (end == std::string::npos) end = endpoints.size();
    out.push_back(endpoints.substr(begin, end - begin));
    begin = end + 1;
  }
  return out;
}

// The handle field of a Reset, Step or Close request; nullptr for the others.
uint64_t HandleOf(const v1::Request& request, bool* has) {
  *has = true;
  switch (request.body_case()) {
    case v1::Request::kReset:
      return request.reset().handle();
    case v1::Request::kStep:
      return request.step().handle();
    case v1::Request::kClose:
      return request.close().handle();
    default:
      *has = false;
      return 0;
  }
}

void SetHandle(v1::Request* request, uint64_t handle) {
  if (request->has_reset()) request->mutable_reset()->set_handle(handle);
  if (request->has_step()) request->mutable_step()->set_handle(handle);
  if (request->has_close()) request->mutable_close()->set_handle(handle);
}

}  // namespace

Client::Client(std::string endpoint, ClientConfig config)
    : endpoint_(std::move(endpoint)), config_(config), scratch_(std::make_unique<AsyncScratch>()) {
  if (!(config_.timeout_s > 0.0)) {
    throw InvalidArgument("client timeout must be > 0 s, got " + FormatSeconds(config_.timeout_s));
  }
  if (config_.max_tries < 1) {
    throw InvalidArgument("client max_tries must be >= 1, got " +
                          std::to_string(config_.max_tries));
  }
  if (config_.curve_server_key.empty() != config_.curve_secret_key.empty()) {
    throw InvalidArgument(
        "CURVE needs both the server's public key and this client's secret key "
        "(--curve-server-key FILE --curve-secret-key FILE)");
  }
  if (!config_.curve_server_key.empty()) {
    if (!CurveAvailable()) {
      throw FailedPrecondition("this libzmq has no CURVE support (it needs libsodium)");
    }
    if (!IsZ85Key(config_.curve_server_key) || !IsZ85Key(config_.curve_secret_key)) {
      throw InvalidArgument("CURVE keys are 40-character Z85 strings (files from demogym keygen)");
    }
  }
  // one DEALER per endpoint, all with this client's routing id
  const std::string routing_id = NewRoutingId();
  for (const std::string& one : SplitEndpoints(endpoint_)) {
    // a missing transport or a host that does not resolve is named now,
    // not after the tries time out
    CheckEndpoint(one, EndpointUse::kConnect, "endpoint");
    auto peer = std::make_unique<Peer>();
    peer->endpoint = one;
    peer->index = static_cast<int>(peers_.size());
    try {
      peer->socket = std::make_unique<Socket>(one, routing_id, config_);
    } catch (const zmq::error_t& e) {
      throw InvalidArgument("cannot connect to '" + one + "': " + e.what() +
                            "; use an endpoint like tcp://127.0.0.1:5555");
    }
    peers_.push_back(std::move(peer));
  }
  if (peers_.size() > (1u << (64 - kServerShift))) {
    throw InvalidArgument("too many endpoints: at most 65536");
  }
}

Client::~Client() = default;

const std::string& Client::endpoint(int server) const { return peers_.at(server)->endpoint; }

v1::Reply Client::Call(v1::Request request) { return Call(std::move(request), config_.timeout_s); }

v1::Reply Client::Call(v1::Request request, double timeout_s) {
  v1::Reply reply;
  CallInto(&request, &reply, timeout_s);
  return reply;
}

void Client::ThrowTimeout(const std::string& who, double timeout_s, int tries) const {
  throw TimeoutError("no reply from " + who + " within " + FormatSeconds(timeout_s) + " s, " +
                     std::to_string(tries) + (tries == 1 ? " try" : " tries") +
                     "; is demogym-server running? (raise the client timeout, "
                     "--timeout, if requests are slow)");
}

bool Client::TryAll(Peer& peer, uint64_t request_id, v1::Reply* reply, double timeout_s, int tries,
                    const WireDecoder* decode, bool* decoded) {
  // Lazy Pirate: try, and after a timeout reopen the socket and resend the
  // same bytes (same request_id: the server answers a retry from its reply
  // cache instead of running the request again)
  for (int attempt = 1;; ++attempt) {
    if (TryOnce(peer, send_buffer_, request_id, reply, timeout_s, decode, decoded)) {
      peer.dropped = false;
      return true;
    }
    if (attempt >= tries) return false;
    ReopenAndResend(peer.index);  // and the calls in flight on it (in_flight.cc)
  }
}

void Client::CallInto(v1::Request* request, v1::Reply* reply, double timeout_s, int max_tries) {
  CallWith(request, reply, timeout_s, max_tries, nullptr);
}

bool Client::CallDecoded(v1::Request* request, v1::Reply* reply, double timeout_s,
                         const WireDecoder& decode) {
  return CallWith(request, reply, timeout_s, 0, &decode);
}

bool Client::CallWith(v1::Request* request_ptr, v1::Reply* reply, double timeout_s, int max_tries,
                      const WireDecoder* decode) {
  v1::Request& request = *request_ptr;
  bool decoded = false;
  const uint64_t request_id = next_request_id_++;
  request.set_request_id(request_id);
  const int tries = max_tries > 0 ? max_tries : config_.max_tries;
  const int n = num_endpoints();
  bool pinned = false;
  const uint64_t handle = HandleOf(request, &pinned);
  if (pinned) {
    // a handle request goes to the server that made the handle
    const int server = ServerOfHandle(handle);
    if (server >= n) {
      throw NotFound("handle " + std::to_string(handle) + " was not made by this client");
    }
    // the server sees its own handle (server 0's handles are already its own)
    const uint64_t local = handle & ((uint64_t{1} << kServerShift) - 1);
    if (local != handle) SetHandle(&request, local);
    const bool serialized = request.SerializeToString(&send_buffer_);
    if (local != handle) SetHandle(&request, handle);
    if (!serialized) throw Internal("cannot serialize the request");
    if (!TryAll(*peers_[server], request_id, reply, timeout_s, tries, decode, &decoded)) {
      peers_[server]->dropped = true;
      ThrowTimeout(peers_[server]->endpoint, timeout_s, tries);
    }
    return decoded;
  }
  if (!request.SerializeToString(&send_buffer_)) {
    throw Internal("cannot serialize the request");
  }
  // the others round-robin over the servers still answering (all of them
  // when none is), the next one after a server that gives no reply
  std::vector<int> order;
  for (int pass = 0; pass < 2 && order.empty(); ++pass) {
    for (int i = 0; i < n; ++i) {
      const int server = (next_peer_ + i) % n;
      if (pass == 1 || !peers_[server]->dropped) order.push_back(server);
    }
  }
  for (int server : order) {
    if (TryAll(*peers_[server], request_id, reply, timeout_s, tries, decode, &decoded)) {
      next_peer_ = (server + 1) % n;
      if (!decoded && reply->has_make() && server > 0) {
        reply->mutable_make()->set_handle(reply->make().handle() |
                                          (static_cast<uint64_t>(server) << kServerShift));
      }
      return decoded;
    }
    peers_[server]->dropped = true;
  }
  ThrowTimeout(n == 1 ? endpoint_ : "any of " + endpoint_, timeout_s, tries);
}

bool Client::TryOnce(Peer& peer, const std::string& bytes, uint64_t request_id, v1::Reply* reply,
                     double timeout_s, const WireDecoder* decode, bool* decoded) {
  zmq::socket_t& socket = peer.socket->get();
  const Clock::time_point deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                        std::chrono::duration<double>(timeout_s));
  // waits until the socket is ready for `events` or the deadline passes
  const auto wait_for = [&](short events) {
    const auto remaining =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (remaining.count() < 0) return false;
    zmq::pollitem_t items[] = {{socket.handle(), 0, events, 0}};
    zmq::poll(items, 1, remaining + std::chrono::milliseconds(1));
    return (items[0].revents & events) != 0;
  };

  // send without blocking: a full queue to a dead peer is a timeout too
  while (!socket.send(zmq::buffer(bytes), zmq::send_flags::dontwait)) {
    if (!wait_for(ZMQ_POLLOUT)) return false;
  }

  // wait for the reply with our id; replies to earlier, timed-out requests
  // may still arrive and are dropped
  zmq::message_t& payload = peer.frame;
  while (true) {
    const auto remaining =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (remaining.count() < 0) return false;
    // a blocking receive with a timeout is cheaper than poll + receive
    const int64_t wait_ms = std::min<int64_t>(remaining.count() + 1, 1 << 30);
    peer.socket->SetReceiveTimeout(static_cast<int>(wait_ms));
    if (!socket.recv(payload)) continue;
    // the payload is the last frame (a REQ-style empty delimiter may precede;
    // the frames of a message arrive together)
    bool whole = true;
    while (whole && payload.more()) whole = socket.recv(payload).has_value();
    if (!whole) continue;
    const char* data = static_cast<const char*>(payload.data());
    WireReply wire;
    if (decode != nullptr && ReadWireReply(data, payload.size(), &wire)) {
      // a Step or Reset reply read straight from its bytes (no error in it)
      if (wire.request_id != request_id) {
        KeepEarlyReply(wire.request_id, data, payload.size());  // another call's
        continue;
      }
      if ((*decode)(wire)) {
        *decoded = true;
        return true;
      }
    }
    if (!reply->ParseFromArray(data, static_cast<int>(payload.size()))) {
      throw Internal("malformed reply from " + peer.endpoint +
                     "; is the endpoint a demogym-server?");
    }
    if (reply->request_id() != request_id) {
      KeepEarlyReply(reply->request_id(), data, payload.size());
      continue;
    }
    if (reply->has_error() && reply->error().code() != v1::Error::OK) {
      throw Error(ErrorCodeFromWire(reply->error().code()), reply->error().message());
    }
    return true;
  }
}

void Client::CallSpread(const SpreadJob& job) {
  // requests sent and not answered, per server, oldest first
  struct Sent {
    int index = 0;
    uint64_t id = 0;
    std::string bytes;
    double timeout_s = 0;
  };
  struct Lane {
    std::vector<Sent> sent;
    Clock::time_point since;  // the oldest request's clock: its send or the last reply
    int tries = 0;            // tries of the oldest request so far
  };
  const int n = num_endpoints();
  std::vector<Lane> lanes(n);
  std::map<int, Sent> requeued;                       // of dropped servers, to send again elsewhere
  std::map<int, std::pair<v1::Reply, int>> answered;  // (reply, server), ahead of their turn
  int next_new = 0, next_out = 0;
  const int window = 2 * std::max(1, job.per_server) * n;  // bounds `answered`
  const auto live = [&](int s) { return !peers_[s]->dropped || n == 1; };
  if (std::all_of(peers_.begin(), peers_.end(), [](const auto& p) { return p->dropped; })) {
    for (const auto& peer : peers_) peer->dropped = false;  // all dropped: try them again
  }

  // sends `sent` on server s without blocking (a full queue counts as a try)
  const auto send = [&](int s, const Sent& sent) {
    (void)peers_[s]->socket->get().send(zmq::buffer(sent.bytes), zmq::send_flags::dontwait);
  };
  while (next_out < job.count) {
    // fill every live server up to per_server
    for (int s = 0; s < n; ++s) {
      Lane& lane = lanes[s];
      while (live(s) && static_cast<int>(lane.sent.size()) < std::max(1, job.per_server)) {
        Sent sent;
        if (!requeued.empty()) {
          sent = std::move(requeued.begin()->second);
          requeued.erase(requeued.begin());
        } else if (next_new < job.count && next_new < next_out + window) {
          v1::Request request = job.request(next_new);
          sent.index = next_new++;
          sent.id = next_request_id_++;
          request.set_request_id(sent.id);
          if (!request.SerializeToString(&sent.bytes)) {
            throw Internal("cannot serialize the request");
          }
          sent.timeout_s = job.timeout_s(sent.index);
        } else {
          break;
        }
        if (lane.sent.empty()) {
          lane.since = Clock::now();
          lane.tries = 1;
        }
        send(s, sent);
        lane.sent.push_back(std::move(sent));
      }
    }
    // wait for a reply or the first deadline
    std::vector<zmq::pollitem_t> items;
    std::vector<int> servers;
    Clock::time_point first_deadline = Clock::time_point::max();
    for (int s = 0; s < n; ++s) {
      if (lanes[s].sent.empty()) continue;
      items.push_back({peers_[s]->socket->get().handle(), 0, ZMQ_POLLIN, 0});
      servers.push_back(s);
      first_deadline = std::min(
          first_deadline,
          lanes[s].since + std::chrono::duration_cast<Clock::duration>(
                               std::chrono::duration<double>(lanes[s].sent.front().timeout_s)));
    }
    if (items.empty())
      ThrowTimeout("any of " + endpoint_, job.timeout_s(next_out), config_.max_tries);
    const auto wait = std::max(
        std::chrono::milliseconds(0),
        std::chrono::duration_cast<std::chrono::milliseconds>(first_deadline - Clock::now()) +
            std::chrono::milliseconds(1));
    zmq::poll(items.data(), items.size(), wait);
    // take every reply that arrived
    for (std::size_t k = 0; k < items.size(); ++k) {
      if ((items[k].revents & ZMQ_POLLIN) == 0) continue;
      const int s = servers[k];
      Lane& lane = lanes[s];
      zmq::socket_t& socket = peers_[s]->socket->get();
      std::vector<zmq::message_t> frames;
      while (zmq::recv_multipart(socket, std::back_inserter(frames), zmq::recv_flags::dontwait)) {
        if (frames.empty()) continue;
        v1::Reply reply;
        const zmq::message_t& payload = frames.back();
        if (!reply.ParseFromArray(payload.data(), static_cast<int>(payload.size()))) {
          throw Internal("malformed reply from " + peers_[s]->endpoint +
                         "; is the endpoint a demogym-server?");
        }
        const auto it = std::find_if(lane.sent.begin(), lane.sent.end(),
                                     [&](const Sent& x) { return x.id == reply.request_id(); });
        if (it == lane.sent.end()) {
          // a call in flight (Client::Send) keeps its reply; else a late
          // reply to an earlier try
          KeepEarlyReply(reply.request_id(), static_cast<const char*>(payload.data()),
                         payload.size());
          frames.clear();
          continue;
        }
        frames.clear();
        if (reply.has_error() && reply.error().code() != v1::Error::OK) {
          throw Error(ErrorCodeFromWire(reply.error().code()), reply.error().message());
        }
        answered[it->index] = {std::move(reply), s};
        lane.sent.erase(it);
        lane.since = Clock::now();
        lane.tries = 1;
      }
    }
    // hand over in order
    for (auto it = answered.find(next_out); it != answered.end(); it = answered.find(next_out)) {
      job.on_reply(next_out, it->second.first, it->second.second);
      answered.erase(it);
      ++next_out;
    }
    // a server past its deadline: try again, or drop it and move its requests
    const Clock::time_point now = Clock::now();
    for (int s = 0; s < n; ++s) {
      Lane& lane = lanes[s];
      if (lane.sent.empty()) continue;
      const double timeout = lane.sent.front().timeout_s;
      if (now < lane.since + std::chrono::duration_cast<Clock::duration>(
                                 std::chrono::duration<double>(timeout))) {
        continue;
      }
      if (lane.tries < config_.max_tries) {
        peers_[s]->socket->Open();
        for (const Sent& sent : lane.sent) send(s, sent);
        lane.since = now;
        ++lane.tries;
        continue;
      }
      if (n == 1) ThrowTimeout(endpoint_, timeout, config_.max_tries);
      peers_[s]->dropped = true;
      for (Sent& sent : lane.sent) requeued[sent.index] = std::move(sent);
      lane.sent.clear();
    }
  }
}

std::string Client::Ping() {
  v1::Request request;
  request.mutable_ping();
  v1::Reply reply = Call(std::move(request));
  ExpectBody(reply, v1::Reply::kPong, "Ping");
  return reply.pong().server();
}

EnvList Client::ListEnvs() {
  v1::Request request;
  request.mutable_list_envs();
  v1::Reply reply = Call(std::move(request));
  ExpectBody(reply, v1::Reply::kListEnvs, "ListEnvs");
  EnvList out;
  for (const v1::EnvSpec& spec : reply.list_envs().envs()) {
    out.envs.push_back(EnvSpecFromWire(spec));
  }
  out.limits = reply.list_envs().limits();
  return out;
}

MadeHandle Client::Make(const std::string& env_id, const Options& options, int num_envs,
                        uint64_t seed) {
  if (num_envs < 1) {
    throw InvalidArgument("num_envs must be >= 1, got " + std::to_string(num_envs));
  }
  v1::Request request;
  v1::Make* make = request.mutable_make();
  make->set_env_id(env_id);
  OptionsToWire(options, make->mutable_options());
  make->set_num_envs(static_cast<uint32_t>(num_envs));
  make->set_seed(seed);
  v1::Reply reply = Call(std::move(request));
  ExpectBody(reply, v1::Reply::kMake, "Make");
  MadeHandle out;
  out.handle = reply.make().handle();
  out.num_envs = reply.make().num_envs() == 0 ? 1 : static_cast<int>(reply.make().num_envs());
  out.spec = EnvSpecFromWire(reply.make().spec());
  return out;
}

void Client::CloseHandle(uint64_t handle, double timeout_s, int max_tries) {
  v1::Request request;
  request.mutable_close()->set_handle(handle);
  v1::Reply reply;
  CallInto(&request, &reply, timeout_s > 0.0 ? timeout_s : config_.timeout_s, max_tries);
  ExpectBody(reply, v1::Reply::kClose, "Close");
}

}  // namespace demogym
