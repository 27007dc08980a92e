#include "server/replies.h"

#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <utility>

#include "proto/message_conversion.h"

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

// ------------------------------------------------- the unread reply budget

namespace {

// What a message costs besides its bytes (libzmq's msg_t, content and
// pipe entry, our hold): so that many tiny replies count too.
constexpr int64_t kMessageOverheadBytes = 256;
// Small replies (refusals, pongs) a client past its budget may still get
// queued; past that its requests are dropped with a log line.
constexpr std::size_t kRefusalAllowanceBytes = std::size_t{1} << 20;

}  // namespace

// Wakes the front end (an eventfd) when libzmq released bytes of a
// routing id whose replies wait in the sink; counts the unread bytes of all.
struct UnreadSignal {
  UnreadSignal() : fd(eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC)) {
    if (fd < 0) throw Internal(std::string("eventfd failed: ") + std::strerror(errno));
  }
  ~UnreadSignal() { close(fd); }
  void Notify() {
    if (armed.exchange(true)) return;
    const uint64_t one = 1;
    [[maybe_unused]] const ssize_t n = write(fd, &one, sizeof(one));
  }
  void Clear() {
    if (!armed.exchange(false)) return;
    uint64_t value = 0;
    [[maybe_unused]] const ssize_t n = read(fd, &value, sizeof(value));
  }
  const int fd;
  std::atomic<bool> armed{false};
  std::atomic<int64_t> total{0};
};

struct UnreadCredit {
  explicit UnreadCredit(std::shared_ptr<UnreadSignal> s) : signal(std::move(s)) {}
  std::shared_ptr<UnreadSignal> signal;
  std::atomic<int64_t> bytes{0};
  std::atomic<bool> waiting{false};  // replies of this routing id wait in the sink
};

namespace {

// A reply handed to libzmq: libzmq frees it (on its I/O thread) once the
// bytes are written to the socket or the connection is gone, which gives
// the routing id its credit back.
struct Hold {
  zmq::message_t body;
  std::shared_ptr<UnreadCredit> credit;
  int64_t cost = 0;
};

void ReleaseHold(void*, void* hint) {
  auto* hold = static_cast<Hold*>(hint);
  UnreadCredit& credit = *hold->credit;
  credit.bytes.fetch_sub(hold->cost);
  credit.signal->total.fetch_sub(hold->cost);
  if (credit.waiting.load()) credit.signal->Notify();
  delete hold;
}

int64_t CostOf(const zmq::message_t& body) {
  return static_cast<int64_t>(body.size()) + kMessageOverheadBytes;
}

}  // namespace

SocketReplySink::SocketReplySink(zmq::socket_t* router, std::size_t max_unread_per_client,
                                 std::size_t max_unread_total)
    : router_(router),
      max_unread_(max_unread_per_client),
      max_unread_total_(max_unread_total),
      signal_(std::make_shared<UnreadSignal>()) {}

SocketReplySink::~SocketReplySink() = default;

int SocketReplySink::fd() const { return signal_->fd; }

SocketReplySink::Route& SocketReplySink::RouteFor(const std::string& route) {
  Route& r = routes_[route];
  if (r.credit == nullptr) r.credit = std::make_shared<UnreadCredit>(signal_);
  return r;
}

SocketReplySink::Handed SocketReplySink::TryHand(const std::string& route, Route* r, bool delimiter,
                                                 zmq::message_t* body) {
  const int64_t cost = CostOf(*body);
  const int64_t unread = r->credit->bytes.load();
  // one reply larger than the budget goes alone
  if (unread > 0 && unread + cost > static_cast<int64_t>(max_unread_)) return Handed::kFull;
  // ZMQ_ROUTER_MANDATORY: a full pipe is EAGAIN (nothing sent), a peer
  // that has gone EHOSTUNREACH, both on the identity frame
  zmq::message_t identity(route.data(), route.size());
  try {
    if (!router_->send(identity, zmq::send_flags::sndmore | zmq::send_flags::dontwait)) {
      return Handed::kFull;
    }
  } catch (const zmq::error_t& e) {
    if (e.num() == EHOSTUNREACH) return Handed::kGone;
    throw;
  }
  if (delimiter) router_->send(zmq::message_t(), zmq::send_flags::sndmore);
  auto* hold = new Hold;
  hold->body.move(*body);
  hold->credit = r->credit;
  hold->cost = cost;
  r->credit->bytes.fetch_add(cost);
  signal_->total.fetch_add(cost);
  zmq::message_t wire(hold->body.data(), hold->body.size(), ReleaseHold, hold);
  router_->send(wire, zmq::send_flags::none);
  sent_ = true;
  return Handed::kSent;
}

void SocketReplySink::Send(const std::string& route, bool delimiter, zmq::message_t* body) {
  Route& r = RouteFor(route);
  if (r.waiting.empty()) {
    switch (TryHand(route, &r, delimiter, body)) {
      case Handed::kSent:
        return;
      case Handed::kGone:
        // as a ROUTER without ZMQ_ROUTER_MANDATORY: the client's retry is
        // answered from the reply cache
        Prune(route);
        return;
      case Handed::kFull:
        break;
    }
  }
  Waiting w;
  w.delimiter = delimiter;
  w.body.move(*body);
  r.waiting_bytes += w.body.size();
  waiting_total_ += w.body.size();
  r.waiting.push_back(std::move(w));
  r.credit->waiting.store(true);
  waiting_routes_.insert(route);
}

void SocketReplySink::Retry(const std::string& route) {
  const auto it = routes_.find(route);
  if (it == routes_.end() || it->second.waiting.empty()) return;
  Route& r = it->second;
  while (!r.waiting.empty()) {
    Waiting& w = r.waiting.front();
    const std::size_t size = w.body.size();
    const Handed handed = TryHand(route, &r, w.delimiter, &w.body);
    if (handed == Handed::kFull) return;
    if (handed == Handed::kGone) {
      waiting_total_ -= r.waiting_bytes;
      r.waiting_bytes = 0;
      r.waiting.clear();
      break;
    }
    r.waiting_bytes -= size;
    waiting_total_ -= size;
    r.waiting.pop_front();
  }
  r.credit->waiting.store(false);
  waiting_routes_.erase(route);
  Prune(route);
}

void SocketReplySink::RetryAll() {
  signal_->Clear();
  const std::vector<std::string> routes(waiting_routes_.begin(), waiting_routes_.end());
  for (const std::string& route : routes) Retry(route);
}

void SocketReplySink::Prune(const std::string& route) {
  // a routing id with nothing held is forgotten (the table stays bounded)
  const auto it = routes_.find(route);
  if (it == routes_.end()) return;
  const Route& r = it->second;
  if (r.waiting.empty() && r.promised == 0 && r.credit->bytes.load() == 0) routes_.erase(it);
}

void SocketReplySink::Sweep() {
  for (auto it = routes_.begin(); it != routes_.end();) {
    const Route& r = it->second;
    if (r.waiting.empty() && r.promised == 0 && r.credit->bytes.load() == 0) {
      it = routes_.erase(it);
    } else {
      ++it;
    }
  }
}

void SocketReplySink::Promise(const std::string& route, int64_t bytes) {
  Route& r = RouteFor(route);
  r.promised += bytes;
  promised_total_ += bytes;
  if (bytes < 0) Prune(route);
}

std::size_t SocketReplySink::HeldBytes(const std::string& route) const {
  const auto it = routes_.find(route);
  if (it == routes_.end()) return 0;
  const Route& r = it->second;
  return static_cast<std::size_t>(std::max<int64_t>(0, r.credit->bytes.load())) + r.waiting_bytes +
         static_cast<std::size_t>(std::max<int64_t>(0, r.promised));
}

std::size_t SocketReplySink::TotalBytes() const {
  return static_cast<std::size_t>(std::max<int64_t>(0, signal_->total.load())) + waiting_total_ +
         static_cast<std::size_t>(std::max<int64_t>(0, promised_total_));
}

std::string SocketReplySink::Refusal(const std::string& route, std::size_t more) const {
  const std::size_t held = HeldBytes(route);
  if (held > 0 && held + more > max_unread_) {
    return "this client has " + std::to_string(held) +
           " bytes of replies it has not read yet (or that are being built for it)" +
           (more > 0 ? " and this request's reply of about " + std::to_string(more) + " bytes"
                     : std::string()) +
           " would pass the server's limit of " + std::to_string(max_unread_) +
           " bytes per client (--max-unread-reply-bytes); read the replies of earlier requests "
           "before sending more (its envs keep their state), ask for fewer episodes per "
           "request, or restart the server with a larger --max-unread-reply-bytes";
  }
  const std::size_t total = TotalBytes();
  if (total + more > max_unread_total_) {
    return "the replies all clients have not read yet (or that are being built) hold " +
           std::to_string(total) + " bytes" +
           (more > 0 ? " and this request's reply of about " + std::to_string(more) + " bytes"
                     : std::string()) +
           " would pass the server's limit of " + std::to_string(max_unread_total_) +
           " bytes (--max-unread-reply-bytes-total); retry when clients have read their replies, "
           "or restart the server with a larger --max-unread-reply-bytes-total";
  }
  return std::string();
}

bool SocketReplySink::MayQueue(const std::string& route) const {
  const std::size_t held = HeldBytes(route);
  if (held == 0) return true;
  return held <= max_unread_ + kRefusalAllowanceBytes &&
         TotalBytes() <= max_unread_total_ + 16 * kRefusalAllowanceBytes;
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
