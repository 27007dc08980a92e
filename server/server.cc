#include "server/server.h"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <deque>
#include <exception>
#include <iterator>
#include <mutex>
#include <numeric>
#include <set>
#include <sstream>
#include <thread>
#include <unordered_map>
#include <utility>
#include <vector>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "core/status.h"
#include "proto/curve_keys.h"
#include "proto/demogym.pb.h"
#include "proto/wire.h"
#include "server/batch.h"
#include "server/worker.h"

namespace demogym {
namespace {

using server_internal::BatchContext;
using server_internal::BatchJob;
using server_internal::BatchRunner;
using server_internal::Job;
using server_internal::JobKind;
using server_internal::RunJob;
using server_internal::Shard;
using server_internal::WorkerState;
using server_internal::WorkerThread;
using Clock = std::chrono::steady_clock;

constexpr char kServerName[] = "demogym-server 0.1.0";
constexpr uint32_t kProtocolVersion = 1;
// Requests waiting behind a busy handle (a client pipelining on one handle).
constexpr size_t kMaxQueuedPerHandle = 64;
// A client without handles is forgotten after this long without a request.
constexpr double kForgetIdleClientS = 60.0;
// Demonstrate/Evaluate requests waiting for the batch thread.
constexpr size_t kMaxQueuedBatchJobs = 16;
// Messages read from the ROUTER before the worker results are looked at.
constexpr int kMaxMessagesPerPoll = 64;

std::string Hex(const std::string& bytes) {
  static const char kDigits[] = "0123456789abcdef";
  std::string out;
  out.reserve(2 * bytes.size());
  for (unsigned char c : bytes) {
    out.push_back(kDigits[c >> 4]);
    out.push_back(kDigits[c & 15]);
  }
  return out;
}

// UTC wall clock with milliseconds, e.g. "2024-05-01T12:00:00.123Z"
std::string Timestamp() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  const auto ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buffer[40];
  const size_t n = std::strftime(buffer, sizeof(buffer), "%Y-%m-%dT%H:%M:%S", &tm);
  std::snprintf(buffer + n, sizeof(buffer) - n, ".%03dZ", static_cast<int>(ms));
  return buffer;
}

std::string FormatNumber(double x) {
  std::ostringstream out;
  out << x;
  return out.str();
}

const char* BodyName(v1::Request::BodyCase body) {
  switch (body) {
    case v1::Request::kPing:
      return "Ping";
    case v1::Request::kListEnvs:
      return "ListEnvs";
    case v1::Request::kMake:
      return "Make";
    case v1::Request::kReset:
      return "Reset";
    case v1::Request::kStep:
      return "Step";
    case v1::Request::kClose:
      return "Close";
    case v1::Request::kDemonstrate:
      return "Demonstrate";
    case v1::Request::kEvaluate:
      return "Evaluate";
    case v1::Request::BODY_NOT_SET:
      return "(no body)";
    default:
      break;
  }
  return "(unsupported body)";
}

// request_id of a serialized Request without parsing it (field 1 comes
// first in any standard serialization); 0 if it is not there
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

// True for endpoints only this machine can reach: ipc://, inproc:// and tcp://
// on a loopback address (127.x.x.x, localhost, ::1, the "lo" interface).
bool IsLoopbackEndpoint(const std::string& endpoint) {
  if (endpoint.rfind("ipc://", 0) == 0 || endpoint.rfind("inproc://", 0) == 0) return true;
  if (endpoint.rfind("tcp://", 0) != 0) return false;
  std::string host = endpoint.substr(6);
  const size_t colon = host.rfind(':');
  if (colon == std::string::npos) return false;
  host.resize(colon);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);
  }
  return host.rfind("127.", 0) == 0 || host == "localhost" || host == "::1" || host == "lo";
}

std::string FrameText(const zmq::message_t& frame) {
  return std::string(static_cast<const char*>(frame.data()), frame.size());
}

}  // namespace

class Server::Impl {
 public:
  Impl(ServerConfig config, const EnvRegistry& registry, const TeacherRegistry& teachers)
      : config_(std::move(config)), registry_(registry), teachers_(teachers) {}
  ~Impl() { Stop(); }

  void Start();
  void StartDirect();
  std::vector<std::string> HandleDirect(const std::string& client, const std::string& frame);
  void Stop();
  void Wait();
  std::string endpoint() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return endpoint_;
  }
  const ServerConfig& config() const { return config_; }
  std::string curve_public_key() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return curve_public_key_;
  }

 private:
  // One request being served: its envelope and the decoded message.
  // Where a request's reply is remembered for duplicates (same request_id).
  enum class CacheIn { kNone, kClient, kHandle };

  struct Op {
    std::string client;      // identity bytes
    bool delimiter = false;  // REQ envelope: echo the empty frame
    bool decoded = false;
    CacheIn cache = CacheIn::kNone;
    uint64_t cache_handle = 0;  // with CacheIn::kHandle
    v1::Request request;
    // Make in progress
    uint64_t new_handle = 0;
    int num_envs = 0;
    Options options;
    Options teacher_options;
    EnvSpec spec;
    std::vector<std::unique_ptr<Job>> jobs;
    int pending = 0;
  };

  // A handle: the envs of one Make, split into shards over the workers.
  struct Handle {
    uint64_t id = 0;
    std::string owner;
    EnvSpec spec;
    int num_envs = 0;
    int obs_dim = 0;
    int act_dim = 0;
    std::vector<Job> jobs;  // one per shard (worker, shard, begin, count)
    bool reset_done = false;
    bool episode_over = false;    // single-env handles: the env's episode ended
    Clock::time_point last_used;  // the last request on it (idle expiry)
    // the request being served (jobs in flight) and those waiting behind it
    std::unique_ptr<Op> current;
    int pending = 0;
    std::deque<std::unique_ptr<Op>> queue;
    // replies reused across requests (no allocation on the step path)
    v1::Reply step_reply;
    v1::Reply reset_reply;
    std::vector<v1::Info*> step_infos;  // the infos of step_reply
    std::vector<v1::Info*> reset_infos;
    // the last Reset/Step reply (bytes shared with the sent message, not
    // copied) and its request_id: a retried request is answered from it
    uint64_t last_request_id = 0;
    zmq::message_t last_reply;
  };

  struct Client {
    std::set<uint64_t> handles;
    int64_t envs = 0;  // in its handles and in Makes in flight
    int pending_makes = 0;
    Clock::time_point last_seen;
    // the last reply of a handle-less request (Make, Close, Demonstrate,
    // Evaluate) and the request_ids of those still being served
    uint64_t last_request_id = 0;
    zmq::message_t last_reply;
    std::set<uint64_t> in_flight;
    bool holds_envs() const { return !handles.empty() || pending_makes > 0; }
  };

  struct Expired {
    std::string owner;
  };

  // CURVE: the ZAP handler's thread admits the allowed client keys; the
  // ROUTER's monitor reports failed handshakes to the front end for the log
  void SetUpCurve();
  void ZapLoop(std::unique_ptr<zmq::socket_t> socket);
  void OnMonitorEvents();

  // front end
  void FrontEndLoop();
  void OnMessage(std::vector<zmq::message_t>* frames);
  void ProcessOp(std::unique_ptr<Op> op);
  void Dispatch(Job* job);
  // remote shards first so that they run while this thread runs its own
  template <typename Jobs>
  void DispatchAll(Jobs* jobs) {
    for (auto& job : *jobs) {
      if (JobPtr(job)->worker != 0) Dispatch(JobPtr(job));
    }
    for (auto& job : *jobs) {
      if (JobPtr(job)->worker == 0) Dispatch(JobPtr(job));
    }
  }
  static Job* JobPtr(Job& job) { return &job; }
  static Job* JobPtr(const std::unique_ptr<Job>& job) { return job.get(); }
  void DrainCompleted();
  void OnJobDone(Job* job);
  void SubmitBatch(std::unique_ptr<Op> op);
  void OnBatchDone(std::unique_ptr<BatchJob> job);
  void SpecToWire(const EnvSpec& spec, v1::EnvSpec* out) const;
  void Housekeeping(Clock::time_point now);

  // requests
  void HandlePing(const Op& op);
  void HandleListEnvs(const Op& op);
  void BeginMake(std::unique_ptr<Op>* op);
  void FinishMake(Op* raw);
  Handle& LookupHandle(const std::string& client, uint64_t id);
  void BeginReset(Handle* h, std::unique_ptr<Op>* op);
  void BeginStep(Handle* h, std::unique_ptr<Op>* op);
  void FinishHandleOp(Handle* h);
  void DrainQueue(uint64_t id);
  void CloseHandle(Handle* h, std::unique_ptr<Op>* op);
  std::deque<std::unique_ptr<Op>> ReleaseHandle(Handle* h);
  void SendDetachedClose(int worker, Shard* shard);

  // replies and logging
  void SendReply(const Op& op, const v1::Reply& reply);
  // keeps a copy (shared bytes) of the reply to `op` in its cache
  void Remember(const Op& op, zmq::message_t* body);
  // answers a duplicate request from a cache; true if it was one
  bool AnswerDuplicate(const Op& op);
  void SendFrames(const std::string& client, bool delimiter, zmq::message_t* body);
  void ReplyError(const Op& op, ErrorCode code, const std::string& message);
  void Log(const std::string& line) const;

  const ServerConfig config_;
  const EnvRegistry& registry_;
  const TeacherRegistry& teachers_;
  int threads_ = 1;

  mutable std::mutex mutex_;
  std::condition_variable stopped_cv_;
  bool started_ = false;
  bool stopped_ = false;
  bool front_end_done_ = false;
  std::string endpoint_;

  zmq::context_t context_;
  std::unique_ptr<zmq::socket_t> router_;
  // worker k >= 1 runs on its own thread behind worker_sockets_[k]; worker 0
  // is the front end thread itself (no hop for the envs placed there)
  std::vector<std::unique_ptr<zmq::socket_t>> worker_sockets_;
  std::vector<std::unique_ptr<WorkerThread>> worker_threads_;
  // Demonstrate/Evaluate run on the batch thread; finished jobs come back here
  std::unique_ptr<zmq::socket_t> batch_socket_;
  std::unique_ptr<BatchRunner> batch_runner_;
  WorkerState inline_state_;
  std::vector<int64_t> worker_load_;  // envs per worker
  std::thread front_end_;
  // StartDirect(): replies are collected here instead of sent
  bool direct_ = false;
  BatchContext direct_batch_;
  std::vector<std::string> direct_replies_;
  std::string curve_public_key_;
  std::set<std::string> allowed_keys_;
  std::thread zap_thread_;
  std::unique_ptr<zmq::socket_t> monitor_;

  // front end tables (front end thread only)
  std::unordered_map<std::string, Client> clients_;
  std::unordered_map<uint64_t, std::unique_ptr<Handle>> handles_;
  std::unordered_map<Op*, std::unique_ptr<Op>> pending_makes_;
  std::unordered_map<Job*, std::unique_ptr<Job>> detached_jobs_;
  std::unordered_map<uint64_t, Expired> expired_;
  std::deque<uint64_t> expired_order_;
  std::deque<Job*> completed_;  // jobs run inline, not yet finished
  uint64_t next_handle_ = 1;
};

// ---------------------------------------------------------------- lifecycle

void Server::Impl::Start() {
  // check the limits, then bind before any thread starts
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (started_) throw FailedPrecondition("the server has already been started");
    started_ = true;
  }
  if (config_.threads < 0) throw InvalidArgument("--threads must be >= 0 (0: one per core)");
  if (config_.max_message_bytes < 1) throw InvalidArgument("--max-message-bytes must be >= 1");
  if (config_.max_envs_per_client < 1) {
    throw InvalidArgument("--max-envs-per-client must be >= 1");
  }
  if (config_.max_batch < 1) throw InvalidArgument("--max-batch must be >= 1");
  if (config_.max_clients < 1) throw InvalidArgument("--max-clients must be >= 1");
  if (!(config_.idle_expiry_s >= 0.0) || !std::isfinite(config_.idle_expiry_s)) {
    throw InvalidArgument("--idle-expiry-s must be a finite number >= 0 (0: never)");
  }
  const bool curve = !config_.curve_secret_key_file.empty();
  if (curve != !config_.allow_keys_file.empty()) {
    throw InvalidArgument(
        "--curve-secret-key FILE and --allow-keys FILE go together: the server's secret key "
        "and the list of client public keys it admits");
  }
  if (!curve && !config_.insecure && !IsLoopbackEndpoint(config_.bind)) {
    throw InvalidArgument(
        "refusing to bind " + config_.bind +
        " without CURVE: anyone who can reach it could use the server. Turn on CURVE with "
        "--curve-secret-key FILE --allow-keys FILE (keys from `demogym keygen --out PREFIX`), "
        "bind a loopback address such as tcp://127.0.0.1:5555, or pass --insecure to serve "
        "it unauthenticated anyway");
  }
  threads_ = config_.threads > 0
                 ? config_.threads
                 : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));

  router_ = std::make_unique<zmq::socket_t>(context_, zmq::socket_type::router);
  router_->set(zmq::sockopt::linger, 0);
  if (curve) SetUpCurve();
  // a client that reopens its socket (Lazy Pirate retry) keeps its routing
  // id, and with it its handles: the new connection takes the id over
  router_->set(zmq::sockopt::router_handover, 1);
  // Oversized requests: libzmq's ZMQ_MAXMSGSIZE drops the connection without
  // a word, so the hard cap sits well above --max-message-bytes and only
  // guards memory; anything between the two is read and answered with
  // RESOURCE_EXHAUSTED naming the limit.
  const uint64_t hard_cap = 2 * static_cast<uint64_t>(config_.max_message_bytes) + (1u << 20);
  router_->set(zmq::sockopt::maxmsgsize,
               static_cast<int64_t>(std::min<uint64_t>(hard_cap, INT64_MAX)));
  try {
    router_->bind(config_.bind);
  } catch (const zmq::error_t& e) {
    router_.reset();
    const std::string what = "could not bind " + config_.bind + ": " + e.what();
    if (e.num() == EADDRINUSE) {
      throw FailedPrecondition(what +
                               "; another server may be running there, pick another "
                               "--bind");
    }
    throw InvalidArgument(what +
                          "; --bind takes a ZeroMQ endpoint such as "
                          "tcp://127.0.0.1:5555");
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    endpoint_ = router_->get(zmq::sockopt::last_endpoint);
  }

  // workers 1.. get a thread and an inproc PAIR each
  worker_load_.assign(threads_, 0);
  worker_sockets_.resize(threads_);
  for (int k = 1; k < threads_; ++k) {
    const std::string endpoint = "inproc://demogym-worker-" +
                                 std::to_string(reinterpret_cast<uintptr_t>(this)) + "-" +
                                 std::to_string(k);
    auto socket = std::make_unique<zmq::socket_t>(context_, zmq::socket_type::pair);
    socket->set(zmq::sockopt::linger, 0);
    socket->set(zmq::sockopt::sndhwm, 0);
    socket->set(zmq::sockopt::rcvhwm, 0);
    socket->bind(endpoint);
    worker_sockets_[k] = std::move(socket);
    worker_threads_.push_back(std::make_unique<WorkerThread>(&context_, endpoint));
  }
  const std::string batch_endpoint =
      "inproc://demogym-batch-" + std::to_string(reinterpret_cast<uintptr_t>(this));
  batch_socket_ = std::make_unique<zmq::socket_t>(context_, zmq::socket_type::pair);
  batch_socket_->set(zmq::sockopt::linger, 0);
  batch_socket_->set(zmq::sockopt::rcvhwm, 0);
  batch_socket_->bind(batch_endpoint);
  BatchContext batch;
  batch.envs = &registry_;
  batch.teachers = &teachers_;
  batch.threads = threads_;
  batch.max_episodes = config_.max_episodes;
  batch.max_reply_bytes = config_.max_message_bytes;
  batch_runner_ = std::make_unique<BatchRunner>(&context_, batch_endpoint, batch);
  front_end_ = std::thread(&Impl::FrontEndLoop, this);
}

void Server::Impl::StartDirect() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (started_) throw FailedPrecondition("the server has already been started");
    started_ = true;
  }
  direct_ = true;
  threads_ = 1;  // worker 0 only: this thread
  worker_load_.assign(1, 0);
  worker_sockets_.resize(1);
  direct_batch_.envs = &registry_;
  direct_batch_.teachers = &teachers_;
  direct_batch_.threads = 1;
  direct_batch_.max_episodes = config_.max_episodes;
  direct_batch_.max_reply_bytes = config_.max_message_bytes;
}

std::vector<std::string> Server::Impl::HandleDirect(const std::string& client,
                                                    const std::string& frame) {
  if (!direct_) throw FailedPrecondition("HandleDirect needs StartDirect()");
  std::vector<zmq::message_t> frames;
  frames.emplace_back(client.data(), client.size());
  frames.emplace_back(frame.data(), frame.size());
  direct_replies_.clear();
  OnMessage(&frames);
  DrainCompleted();
  return std::move(direct_replies_);
}

void Server::Impl::SetUpCurve() {
  // keys first (clear errors), then the ZAP handler, which must be bound
  // before the ROUTER accepts its first connection
  if (!CurveAvailable()) {
    throw FailedPrecondition("this libzmq has no CURVE support (it needs libsodium)");
  }
  const std::string secret =
      ReadCurveKeyFile(config_.curve_secret_key_file, "server secret key (--curve-secret-key)");
  const std::set<std::string> allowed = ReadAllowList(config_.allow_keys_file);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    curve_public_key_ = CurvePublicKey(secret);
    allowed_keys_ = allowed;
  }
  auto zap = std::make_unique<zmq::socket_t>(context_, zmq::socket_type::rep);
  zap->set(zmq::sockopt::linger, 0);
  try {
    zap->bind("inproc://zeromq.zap.01");
  } catch (const zmq::error_t& e) {
    throw FailedPrecondition(std::string("cannot bind the ZAP handler: ") + e.what());
  }
  zap_thread_ = std::thread(&Impl::ZapLoop, this, std::move(zap));
  router_->set(zmq::sockopt::curve_server, true);
  router_->set(zmq::sockopt::curve_secretkey, secret);
  router_->set(zmq::sockopt::zap_domain, "demogym");

  const std::string monitor_endpoint =
      "inproc://demogym-monitor-" + std::to_string(reinterpret_cast<uintptr_t>(this));
  if (zmq_socket_monitor(router_->handle(), monitor_endpoint.c_str(),
                         ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL |
                             ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL |
                             ZMQ_EVENT_HANDSHAKE_FAILED_AUTH) != 0) {
    throw Internal(std::string("cannot monitor the ROUTER: ") + zmq_strerror(zmq_errno()));
  }
  monitor_ = std::make_unique<zmq::socket_t>(context_, zmq::socket_type::pair);
  monitor_->set(zmq::sockopt::linger, 0);
  monitor_->connect(monitor_endpoint);
  Log("CURVE on: server public key " + curve_public_key_ + ", " + std::to_string(allowed.size()) +
      " allowed client key(s) from " + config_.allow_keys_file);
}

void Server::Impl::ZapLoop(std::unique_ptr<zmq::socket_t> socket) {
  // ZAP 1.0 (RFC 27): version, request id, domain, address, routing id,
  // mechanism, credentials -> version, request id, status, text, user, metadata
  std::vector<zmq::message_t> frames;
  for (;;) {
    frames.clear();
    try {
      if (!zmq::recv_multipart(*socket, std::back_inserter(frames))) continue;
    } catch (const zmq::error_t& e) {
      if (e.num() == EINTR) continue;
      if (e.num() != ETERM) Log(std::string("ZAP handler stops: ") + e.what());
      break;
    }
    std::string status = "400";
    std::string text = "not allowed";
    std::string user;
    const std::string address = frames.size() > 3 ? FrameText(frames[3]) : "?";
    const std::string mechanism = frames.size() > 5 ? FrameText(frames[5]) : "?";
    if (frames.size() >= 7 && FrameText(frames[0]) == "1.0" && mechanism == "CURVE" &&
        frames[6].size() == 32) {
      char key[41] = {};
      zmq_z85_encode(key, static_cast<const uint8_t*>(frames[6].data()), 32);
      if (allowed_keys_.count(key) > 0) {
        status = "200";
        text = "OK";
        user = key;
      } else {
        Log("refused a CURVE client from " + address + ": its public key " + key +
            " is not on the allow list (--allow-keys " + config_.allow_keys_file + ")");
      }
    } else {
      Log("refused a client from " + address + ": mechanism " + mechanism +
          " (this server only admits CURVE clients with an allowed key)");
    }
    try {
      const std::string request_id = frames.size() > 1 ? FrameText(frames[1]) : "";
      std::vector<zmq::const_buffer> reply = {zmq::str_buffer("1.0"), zmq::buffer(request_id),
                                              zmq::buffer(status),    zmq::buffer(text),
                                              zmq::buffer(user),      zmq::const_buffer()};
      zmq::send_multipart(*socket, reply);
    } catch (const zmq::error_t& e) {
      if (e.num() == ETERM) break;
      Log(std::string("ZAP handler could not answer: ") + e.what());
    }
  }
  socket.reset();
}

void Server::Impl::OnMonitorEvents() {
  // frame 1: uint16 event, uint32 value; frame 2: the peer's address
  std::vector<zmq::message_t> frames;
  while (zmq::recv_multipart(*monitor_, std::back_inserter(frames), zmq::recv_flags::dontwait)) {
    if (frames.size() >= 2 && frames[0].size() >= 6) {
      uint16_t event = 0;
      uint32_t value = 0;
      std::memcpy(&event, frames[0].data(), sizeof(event));
      std::memcpy(&value, static_cast<const char*>(frames[0].data()) + 2, sizeof(value));
      const std::string address = FrameText(frames[1]);
      if (event == ZMQ_EVENT_HANDSHAKE_FAILED_AUTH) {
        Log("refused a connection on " + address + ": the ZAP handler refused its key (status " +
            std::to_string(value) + ")");
      } else {
        char code[16];
        std::snprintf(code, sizeof(code), "0x%x", value);
        Log("refused a connection on " + address + ": the CURVE handshake failed (" +
            (event == ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL ? "protocol error " : "error ") + code +
            "): a client without CURVE or with the wrong server key; clients need "
            "--curve-server-key and --curve-secret-key");
      }
    }
    frames.clear();
  }
}

void Server::Impl::Stop() {
  // wake every blocking call with ETERM, join, then free what is left
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopped_) return;
    stopped_ = true;
  }
  context_.shutdown();
  if (front_end_.joinable()) front_end_.join();
  if (zap_thread_.joinable()) zap_thread_.join();
  monitor_.reset();
  batch_runner_.reset();  // cancels a running job and joins
  worker_threads_.clear();
  handles_.clear();
  pending_makes_.clear();
  detached_jobs_.clear();
  completed_.clear();
  inline_state_.shards.clear();
  router_.reset();
  worker_sockets_.clear();
  batch_socket_.reset();
  context_.close();
  stopped_cv_.notify_all();
}

void Server::Impl::Wait() {
  std::unique_lock<std::mutex> lock(mutex_);
  stopped_cv_.wait(lock, [this] { return stopped_ || front_end_done_; });
}

void Server::Impl::Log(const std::string& line) const {
  if (!config_.log) return;
  const std::string text = Timestamp() + " demogym-server: " + line + "\n";
  std::fwrite(text.data(), 1, text.size(), stderr);
}

// ---------------------------------------------------------------- front end

void Server::Impl::FrontEndLoop() {
  // poll the ROUTER and the workers; run housekeeping about once a second
  std::vector<zmq::pollitem_t> items;
  items.push_back({router_->handle(), 0, ZMQ_POLLIN, 0});
  for (int k = 1; k < threads_; ++k) {
    items.push_back({worker_sockets_[k]->handle(), 0, ZMQ_POLLIN, 0});
  }
  const size_t batch_item = items.size();
  items.push_back({batch_socket_->handle(), 0, ZMQ_POLLIN, 0});
  const size_t monitor_item = items.size();
  if (monitor_ != nullptr) items.push_back({monitor_->handle(), 0, ZMQ_POLLIN, 0});
  const double period_s =
      config_.idle_expiry_s > 0 ? std::clamp(config_.idle_expiry_s / 4, 0.01, 1.0) : 1.0;
  const auto period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(period_s));
  auto next_housekeeping = Clock::now() + period;
  std::vector<zmq::message_t> frames;
  for (;;) {
    try {
      const auto wait =
          std::chrono::duration_cast<std::chrono::milliseconds>(next_housekeeping - Clock::now());
      zmq::poll(items, std::max(wait, std::chrono::milliseconds(0)));
      for (int k = 1; k < threads_; ++k) {
        if ((items[k].revents & ZMQ_POLLIN) == 0) continue;
        Job* job = nullptr;
        while (worker_sockets_[k]->recv(zmq::mutable_buffer(&job, sizeof(job)),
                                        zmq::recv_flags::dontwait)) {
          job->handoff.load(std::memory_order_acquire);
          OnJobDone(job);
          DrainCompleted();
        }
      }
      if (items[batch_item].revents & ZMQ_POLLIN) {
        BatchJob* job = nullptr;
        while (batch_socket_->recv(zmq::mutable_buffer(&job, sizeof(job)),
                                   zmq::recv_flags::dontwait)) {
          OnBatchDone(std::unique_ptr<BatchJob>(job));
        }
      }
      if (monitor_ != nullptr && (items[monitor_item].revents & ZMQ_POLLIN)) OnMonitorEvents();
      if (items[0].revents & ZMQ_POLLIN) {
        for (int n = 0; n < kMaxMessagesPerPoll; ++n) {
          frames.clear();
          if (!zmq::recv_multipart(*router_, std::back_inserter(frames),
                                   zmq::recv_flags::dontwait)) {
            break;
          }
          OnMessage(&frames);
          DrainCompleted();
        }
      }
      const auto now = Clock::now();
      if (now >= next_housekeeping) {
        Housekeeping(now);
        DrainCompleted();
        next_housekeeping = now + period;
      }
    } catch (const zmq::error_t& e) {
      if (e.num() == EINTR) continue;
      if (e.num() != ETERM) Log(std::string("front end stops: ") + e.what());
      break;
    } catch (const std::exception& e) {
      // a request cannot get here (ProcessOp answers its own errors)
      Log(std::string("internal error in the front end, continuing: ") + e.what());
    }
  }
  router_.reset();
  worker_sockets_.clear();
  batch_socket_.reset();
  monitor_.reset();
  std::lock_guard<std::mutex> lock(mutex_);
  front_end_done_ = true;
  stopped_cv_.notify_all();
}

void Server::Impl::OnMessage(std::vector<zmq::message_t>* frames) {
  // envelope: [identity, (empty delimiter from REQ), payload]
  if (frames->empty()) return;
  auto op = std::make_unique<Op>();
  op->client.assign(static_cast<const char*>((*frames)[0].data()), (*frames)[0].size());
  size_t first = 1;
  if (frames->size() >= 3 && (*frames)[1].size() == 0) {
    op->delimiter = true;
    first = 2;
  }

  // remember the client
  const auto now = Clock::now();
  auto [client, inserted] = clients_.try_emplace(op->client);
  client->second.last_seen = now;
  if (inserted) Log("new client " + Hex(op->client));

  // exactly one payload frame within the size limit that decodes
  const size_t payloads = frames->size() - first;
  if (payloads != 1) {
    ReplyError(*op, ErrorCode::kInvalidArgument,
               "expected one frame holding a serialized demogym.v1.Request after the "
               "envelope, got " +
                   std::to_string(payloads) + " frames");
    return;
  }
  const zmq::message_t& payload = (*frames)[first];
  if (payload.size() > config_.max_message_bytes) {
    op->request.set_request_id(PeekRequestId(payload));
    ReplyError(*op, ErrorCode::kResourceExhausted,
               "request of " + std::to_string(payload.size()) +
                   " bytes exceeds the server's message size limit of " +
                   std::to_string(config_.max_message_bytes) +
                   " bytes (--max-message-bytes); send fewer envs per request or restart the "
                   "server with a larger --max-message-bytes");
    return;
  }
  if (payload.size() == 0) {
    ReplyError(*op, ErrorCode::kInvalidArgument,
               "empty request frame; expected a serialized demogym.v1.Request "
               "(protocol version 1)");
    return;
  }
  if (!op->request.ParseFromArray(payload.data(), static_cast<int>(payload.size()))) {
    op->request.Clear();
    ReplyError(*op, ErrorCode::kInvalidArgument,
               "could not decode a demogym.v1.Request from the " + std::to_string(payload.size()) +
                   "-byte frame (garbage or a truncated message); send one serialized "
                   "Request per frame (protocol version 1)");
    return;
  }
  op->decoded = true;
  ProcessOp(std::move(op));
}

void Server::Impl::ProcessOp(std::unique_ptr<Op> op) {
  // answers every error itself; only a ZeroMQ failure escapes
  try {
    if (AnswerDuplicate(*op)) return;
    switch (op->request.body_case()) {
      case v1::Request::kPing:
        HandlePing(*op);
        return;
      case v1::Request::kListEnvs:
        HandleListEnvs(*op);
        return;
      case v1::Request::kMake:
        op->cache = CacheIn::kClient;
        BeginMake(&op);
        return;
      case v1::Request::kReset:
      case v1::Request::kStep:
      case v1::Request::kClose: {
        const v1::Request& r = op->request;
        const uint64_t id = r.has_reset()  ? r.reset().handle()
                            : r.has_step() ? r.step().handle()
                                           : r.close().handle();
        Handle& h = LookupHandle(op->client, id);
        h.last_used = Clock::now();
        if (h.current != nullptr) {
          // one request per handle at a time; later ones wait in order
          if (h.queue.size() >= kMaxQueuedPerHandle) {
            throw ResourceExhausted("more than " + std::to_string(kMaxQueuedPerHandle) +
                                    " requests are waiting on handle " + std::to_string(id) +
                                    "; wait for replies before sending more");
          }
          h.queue.push_back(std::move(op));
          return;
        }
        if (r.request_id() != 0 && r.request_id() == h.last_request_id) {
          // a retry of the last request on this handle: the same reply again
          Log("request_id " + std::to_string(r.request_id()) + " on handle " + std::to_string(id) +
              " from client " + Hex(op->client) + " is a retry; answered from the reply cache");
          zmq::message_t copy;
          copy.copy(h.last_reply);
          SendFrames(op->client, op->delimiter, &copy);
          return;
        }
        op->cache = r.has_close() ? CacheIn::kClient : CacheIn::kHandle;
        op->cache_handle = id;
        if (r.has_reset()) {
          BeginReset(&h, &op);
        } else if (r.has_step()) {
          BeginStep(&h, &op);
        } else {
          CloseHandle(&h, &op);
        }
        return;
      }
      case v1::Request::kDemonstrate:
      case v1::Request::kEvaluate:
        op->cache = CacheIn::kClient;
        SubmitBatch(std::move(op));
        return;
      case v1::Request::BODY_NOT_SET:
        throw InvalidArgument(
            "request has no body; set one of ping, list_envs, make, reset, "
            "step, close, demonstrate, evaluate (protocol version 1)");
    }
    throw InvalidArgument("request body (field " +
                          std::to_string(static_cast<int>(op->request.body_case())) +
                          ") is not served by this server; it serves ping, list_envs, make, "
                          "reset, step, close, demonstrate and evaluate");
  } catch (const zmq::error_t&) {
    throw;
  } catch (const Error& e) {
    if (op != nullptr) ReplyError(*op, e.code(), e.what());
  } catch (const std::exception& e) {
    if (op != nullptr) {
      ReplyError(*op, ErrorCode::kInternal, std::string("internal error: ") + e.what());
    }
  }
}

void Server::Impl::Dispatch(Job* job) {
  // worker 0 runs on this thread; its results are finished in DrainCompleted
  if (job->worker == 0) {
    RunJob(job, &inline_state_);
    completed_.push_back(job);
    return;
  }
  job->handoff.store(1, std::memory_order_release);
  worker_sockets_[job->worker]->send(zmq::const_buffer(&job, sizeof(job)), zmq::send_flags::none);
}

void Server::Impl::DrainCompleted() {
  while (!completed_.empty()) {
    Job* job = completed_.front();
    completed_.pop_front();
    OnJobDone(job);
  }
}

void Server::Impl::OnJobDone(Job* job) {
  switch (job->kind) {
    case JobKind::kClose:
      if (job->code != ErrorCode::kOk) Log("closing a shard failed: " + job->message);
      detached_jobs_.erase(job);
      return;
    case JobKind::kMake: {
      Op* op = static_cast<Op*>(job->owner);
      if (--op->pending == 0) FinishMake(op);
      return;
    }
    case JobKind::kReset:
    case JobKind::kStep: {
      Handle* h = static_cast<Handle*>(job->owner);
      if (--h->pending == 0) FinishHandleOp(h);
      return;
    }
  }
}

void Server::Impl::SubmitBatch(std::unique_ptr<Op> op) {
  auto job = std::make_unique<BatchJob>();
  job->client = op->client;
  job->delimiter = op->delimiter;
  job->request = op->request;
  const uint64_t request_id = op->request.request_id();
  if (direct_) {
    RunBatchJob(job.get(), direct_batch_);
    OnBatchDone(std::move(job));
    return;
  }
  if (batch_runner_->Submit(std::move(job), kMaxQueuedBatchJobs)) {
    if (request_id != 0) clients_[op->client].in_flight.insert(request_id);
  } else {
    ReplyError(*op, ErrorCode::kResourceExhausted,
               std::to_string(kMaxQueuedBatchJobs) +
                   " Demonstrate/Evaluate jobs are already waiting; retry when one has "
                   "finished");
  }
}

void Server::Impl::OnBatchDone(std::unique_ptr<BatchJob> job) {
  if (job->code != ErrorCode::kOk) {
    Log(std::string("error ") + ErrorCodeName(job->code) + " on " +
        BodyName(job->request.body_case()) + " (request_id " +
        std::to_string(job->request.request_id()) + ") from client " + Hex(job->client) + ": " +
        job->message);
  }
  // the reply bytes move into the message (no copy of a large reply)
  auto* bytes = new std::string(std::move(job->reply));
  zmq::message_t body(
      bytes->data(), bytes->size(),
      [](void*, void* hint) { delete static_cast<std::string*>(hint); }, bytes);
  const uint64_t request_id = job->request.request_id();
  const auto client = clients_.find(job->client);
  if (request_id != 0 && client != clients_.end()) {
    client->second.in_flight.erase(request_id);
    client->second.last_request_id = request_id;
    client->second.last_reply.copy(body);
  }
  SendFrames(job->client, job->delimiter, &body);
}

void Server::Impl::SpecToWire(const EnvSpec& spec, v1::EnvSpec* out) const {
  EnvSpecToWire(spec, out);
  out->clear_teachers();
  for (const std::string& t : teachers_.TeachersFor(spec.id)) out->add_teachers(t);
}

void Server::Impl::Housekeeping(Clock::time_point now) {
  // close idle handles (their envs are freed by their workers, a tombstone
  // remembers them for the "expired" message); forget idle clients without
  // handles
  if (config_.idle_expiry_s > 0) {
    std::vector<uint64_t> idle_ids;
    for (const auto& [id, h] : handles_) {
      const double idle = std::chrono::duration<double>(now - h->last_used).count();
      if (idle > config_.idle_expiry_s && h->current == nullptr) idle_ids.push_back(id);
    }
    // oldest first, so that the tombstones forgotten first are the oldest
    std::sort(idle_ids.begin(), idle_ids.end(), [this](uint64_t a, uint64_t b) {
      const Handle& x = *handles_.at(a);
      const Handle& y = *handles_.at(b);
      return x.last_used != y.last_used ? x.last_used < y.last_used : a < b;
    });
    for (uint64_t id : idle_ids) {
      Handle* h = handles_.at(id).get();
      const double idle = std::chrono::duration<double>(now - h->last_used).count();
      Log("handle " + std::to_string(id) + " of client " + Hex(h->owner) + " expired after " +
          FormatNumber(idle) + " s idle (--idle-expiry-s " + FormatNumber(config_.idle_expiry_s) +
          ")");
      expired_[id] = Expired{h->owner};
      expired_order_.push_back(id);
      while (expired_order_.size() > config_.expired_tombstones) {
        expired_.erase(expired_order_.front());
        expired_order_.pop_front();
      }
      ReleaseHandle(h);  // its queue is empty: it is not busy
    }
  }
  for (auto it = clients_.begin(); it != clients_.end();) {
    const double idle = std::chrono::duration<double>(now - it->second.last_seen).count();
    if (!it->second.holds_envs() && idle > kForgetIdleClientS) {
      it = clients_.erase(it);
    } else {
      ++it;
    }
  }
}

// ---------------------------------------------------------------- requests

void Server::Impl::HandlePing(const Op& op) {
  v1::Reply reply;
  reply.set_request_id(op.request.request_id());
  reply.mutable_pong()->set_server(kServerName);
  reply.mutable_pong()->set_protocol_version(kProtocolVersion);
  SendReply(op, reply);
}

void Server::Impl::HandleListEnvs(const Op& op) {
  v1::Reply reply;
  reply.set_request_id(op.request.request_id());
  v1::ListEnvsReply* out = reply.mutable_list_envs();
  for (const EnvSpec& spec : registry_.specs()) SpecToWire(spec, out->add_envs());
  v1::Limits* limits = out->mutable_limits();
  limits->set_max_message_bytes(config_.max_message_bytes);
  limits->set_max_envs_per_client(static_cast<uint32_t>(config_.max_envs_per_client));
  limits->set_max_batch(static_cast<uint32_t>(config_.max_batch));
  limits->set_max_clients(static_cast<uint32_t>(config_.max_clients));
  limits->set_threads(static_cast<uint32_t>(threads_));
  limits->set_idle_expiry_s(config_.idle_expiry_s);
  limits->set_max_episodes(static_cast<uint32_t>(config_.max_episodes));
  SendReply(op, reply);
}

void Server::Impl::BeginMake(std::unique_ptr<Op>* op_ptr) {
  // check everything, make the first env here (it validates the options),
  // then have the workers make their shards; the handle is registered only
  // once every shard exists
  Op& op = **op_ptr;
  const v1::Make& make = op.request.make();
  if (registry_.FindSpec(make.env_id()) == nullptr) {
    registry_.Make(make.env_id(), Options());  // throws NotFound listing the ids
    throw NotFound("unknown env id '" + make.env_id() + "'");
  }
  const int64_t n = make.num_envs() == 0 ? 1 : make.num_envs();
  if (n > config_.max_batch) {
    throw ResourceExhausted("num_envs = " + std::to_string(n) +
                            " exceeds the server's batch limit of " +
                            std::to_string(config_.max_batch) +
                            " envs per handle (--max-batch); make several handles or "
                            "restart the server with a larger --max-batch");
  }
  Client& client = clients_[op.client];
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
  op.options = OptionsFromWire(make.options());
  std::unique_ptr<Env> first = registry_.Make(make.env_id(), op.options);
  op.teacher_options = OptionsFromWire(make.teacher_options());
  if (!make.label_with_teacher().empty()) {
    teachers_.Make(make.label_with_teacher(), *first, op.teacher_options);  // validates
  } else if (!op.teacher_options.empty()) {
    throw InvalidArgument("teacher_options given without label_with_teacher");
  }
  op.spec = first->spec();
  op.num_envs = static_cast<int>(n);

  // contiguous shards on the least loaded workers
  const int shards = static_cast<int>(std::min<int64_t>(n, threads_));
  std::vector<int> order(threads_);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [this](int a, int b) { return worker_load_[a] < worker_load_[b]; });
  for (int s = 0; s < shards; ++s) {
    auto job = std::make_unique<Job>();
    job->kind = JobKind::kMake;
    job->worker = order[s];
    job->owner = &op;
    job->registry = &registry_;
    job->env_id = &make.env_id();
    job->options = &op.options;
    job->teachers = &teachers_;
    job->teacher_id = &make.label_with_teacher();
    job->teacher_options = &op.teacher_options;
    job->seed = make.seed();
    job->begin = static_cast<int>(s * n / shards);
    job->count = static_cast<int>((s + 1) * n / shards) - job->begin;
    if (s == 0) job->first_env = std::move(first);
    worker_load_[job->worker] += job->count;
    op.jobs.push_back(std::move(job));
  }
  client.envs += n;
  ++client.pending_makes;
  if (op.request.request_id() != 0) client.in_flight.insert(op.request.request_id());
  op.new_handle = next_handle_++;
  op.pending = shards;
  Op* raw = op_ptr->get();
  pending_makes_.emplace(raw, std::move(*op_ptr));
  DispatchAll(&op.jobs);
}

void Server::Impl::FinishMake(Op* raw) {
  // register the handle, or undo the Make if any shard failed
  std::unique_ptr<Op> op = std::move(pending_makes_.at(raw));
  pending_makes_.erase(raw);
  Client& client = clients_[op->client];
  --client.pending_makes;
  const Job* failed = nullptr;
  for (const auto& job : op->jobs) {
    if (job->code != ErrorCode::kOk && failed == nullptr) failed = job.get();
  }
  if (failed != nullptr) {
    for (const auto& job : op->jobs) {
      worker_load_[job->worker] -= job->count;
      if (job->shard != nullptr) SendDetachedClose(job->worker, job->shard);
    }
    client.envs -= op->num_envs;
    ReplyError(*op, failed->code, failed->message);
    return;
  }

  auto h = std::make_unique<Handle>();
  h->id = op->new_handle;
  h->owner = op->client;
  h->last_used = Clock::now();
  h->spec = op->spec;
  h->num_envs = op->num_envs;
  h->obs_dim = h->spec.observation_space.dim();
  h->act_dim = h->spec.action_space.dim();
  h->jobs = std::vector<Job>(op->jobs.size());
  for (size_t s = 0; s < op->jobs.size(); ++s) {
    Job& job = h->jobs[s];
    job.worker = op->jobs[s]->worker;
    job.owner = h.get();
    job.shard = op->jobs[s]->shard;
    job.begin = op->jobs[s]->begin;
    job.count = op->jobs[s]->count;
  }
  client.handles.insert(h->id);

  v1::Reply reply;
  reply.set_request_id(op->request.request_id());
  v1::MakeReply* out = reply.mutable_make();
  out->set_handle(h->id);
  out->set_num_envs(static_cast<uint32_t>(h->num_envs));
  SpecToWire(h->spec, out->mutable_spec());
  handles_.emplace(h->id, std::move(h));
  SendReply(*op, reply);
}

Server::Impl::Handle& Server::Impl::LookupHandle(const std::string& client, uint64_t id) {
  const auto it = handles_.find(id);
  if (it == handles_.end()) {
    const auto expired = expired_.find(id);
    if (expired != expired_.end() && expired->second.owner == client) {
      throw NotFound("handle " + std::to_string(id) + " expired after " +
                     FormatNumber(config_.idle_expiry_s) +
                     " s idle (--idle-expiry-s); Make a new one");
    }
    throw NotFound("handle " + std::to_string(id) +
                   " not found: it was never made or has been closed; Make a new one");
  }
  if (it->second->owner != client) {
    throw NotFound("handle " + std::to_string(id) +
                   " is not one of yours: handles belong to the client connection "
                   "(ZeroMQ identity) that made them");
  }
  return *it->second;
}

void Server::Impl::BeginReset(Handle* h, std::unique_ptr<Op>* op) {
  // validate seeds and start states, then reset every shard
  const v1::Reset& reset = (*op)->request.reset();
  const int n = h->num_envs;
  const std::string what =
      "Reset of handle " + std::to_string(h->id) + " (" + std::to_string(n) + " envs)";
  if (!reset.options().empty()) {
    throw InvalidArgument(what +
                          ": per-reset options are not supported yet; pass options "
                          "to Make");
  }
  if (reset.seeds_size() > 1 && reset.seeds_size() != n) {
    throw InvalidArgument(what +
                          " takes 0 seeds (each env continues its seed stream), 1 "
                          "(env i gets seed + i) or one per env, got " +
                          std::to_string(reset.seeds_size()));
  }
  if (reset.initial_states_size() > 1 && reset.initial_states_size() != n) {
    throw InvalidArgument(what +
                          " takes 0 initial states (start distribution), 1 (every "
                          "env) or one per env, got " +
                          std::to_string(reset.initial_states_size()));
  }
  for (int k = 0; k < reset.initial_states_size(); ++k) {
    const auto& values = reset.initial_states(k).values();
    if (values.size() != h->spec.state_dim) {
      std::string names;
      for (const std::string& name : h->spec.state_names) {
        names += (names.empty() ? "" : ", ") + name;
      }
      throw InvalidArgument(what + ": initial_states[" + std::to_string(k) + "] has " +
                            std::to_string(values.size()) + " values; " + h->spec.id +
                            " states have state_dim = " + std::to_string(h->spec.state_dim) + " (" +
                            names + ")");
    }
    for (int c = 0; c < values.size(); ++c) {
      if (!std::isfinite(values[c])) {
        throw InvalidArgument(what + ": initial_states[" + std::to_string(k) + "][" +
                              std::to_string(c) + "] is not finite");
      }
    }
  }

  v1::ResetReply* out = h->reset_reply.mutable_reset();
  if (out->obs_size() != n * h->obs_dim) out->mutable_obs()->Resize(n * h->obs_dim, 0.0);
  if (out->infos_size() != n) {
    h->reset_infos.clear();
    for (int i = 0; i < n; ++i) h->reset_infos.push_back(out->add_infos());
  }
  double* obs = out->mutable_obs()->mutable_data();
  v1::Info** infos = h->reset_infos.data();
  for (Job& job : h->jobs) {
    job.kind = JobKind::kReset;
    job.reset = &reset;
    job.obs = obs + job.begin * h->obs_dim;
    job.infos = infos + job.begin;
  }
  h->current = std::move(*op);
  h->pending = static_cast<int>(h->jobs.size());
  DispatchAll(&h->jobs);
}

void Server::Impl::BeginStep(Handle* h, std::unique_ptr<Op>* op) {
  // validate the whole batch before any env is touched
  const v1::Step& step = (*op)->request.step();
  const int n = h->num_envs;
  const auto what = [h] { return "Step on handle " + std::to_string(h->id); };
  if (!h->reset_done) throw FailedPrecondition(what() + ": call Reset first");
  const int expected = n * h->act_dim;
  if (step.actions_size() != expected) {
    throw InvalidArgument(what() + " expects num_envs x act_dim = " + std::to_string(n) + " x " +
                          std::to_string(h->act_dim) + " = " + std::to_string(expected) +
                          " actions, got " + std::to_string(step.actions_size()));
  }
  const double* actions = step.actions().data();
  for (int k = 0; k < expected; ++k) {
    if (!std::isfinite(actions[k])) {
      const int c = k % h->act_dim;
      const auto& names = h->spec.action_space.names;
      throw InvalidArgument(
          what() + ": action of env " + std::to_string(k / h->act_dim) + ", component " +
          std::to_string(c) + (c < static_cast<int>(names.size()) ? " (" + names[c] + ")" : "") +
          " is " + (std::isnan(actions[k]) ? "NaN" : "infinite") + "; actions must be finite");
    }
  }
  if (n == 1 && h->episode_over) {
    throw FailedPrecondition(what() + ": episode is over; call Reset");
  }

  v1::StepReply* out = h->step_reply.mutable_step();
  if (out->rewards_size() != n) {
    out->mutable_obs()->Resize(n * h->obs_dim, 0.0);
    out->mutable_rewards()->Resize(n, 0.0);
    out->mutable_terminated()->Resize(n, false);
    out->mutable_truncated()->Resize(n, false);
    h->step_infos.clear();
    for (int i = 0; i < n; ++i) h->step_infos.push_back(out->add_infos());
  }
  double* obs = out->mutable_obs()->mutable_data();
  double* rewards = out->mutable_rewards()->mutable_data();
  bool* terminated = out->mutable_terminated()->mutable_data();
  bool* truncated = out->mutable_truncated()->mutable_data();
  v1::Info** infos = h->step_infos.data();
  for (Job& job : h->jobs) {
    job.kind = JobKind::kStep;
    job.actions = actions + job.begin * h->act_dim;
    job.autoreset = n > 1;
    job.obs = obs + job.begin * h->obs_dim;
    job.rewards = rewards + job.begin;
    job.terminated = terminated + job.begin;
    job.truncated = truncated + job.begin;
    job.infos = infos + job.begin;
  }
  h->current = std::move(*op);
  h->pending = static_cast<int>(h->jobs.size());
  DispatchAll(&h->jobs);
}

void Server::Impl::FinishHandleOp(Handle* h) {
  // reply, then serve whatever waited behind this request
  std::unique_ptr<Op> op = std::move(h->current);
  const bool is_reset = op->request.has_reset();
  const Job* failed = nullptr;
  for (const Job& job : h->jobs) {
    if (job.code != ErrorCode::kOk && failed == nullptr) failed = &job;
  }
  h->episode_over = h->jobs.front().episode_over;
  if (failed != nullptr) {
    ReplyError(*op, failed->code, failed->message);
  } else if (is_reset) {
    h->reset_done = true;
    h->reset_reply.set_request_id(op->request.request_id());
    SendReply(*op, h->reset_reply);
  } else {
    h->step_reply.set_request_id(op->request.request_id());
    SendReply(*op, h->step_reply);
  }
  DrainQueue(h->id);
}

void Server::Impl::DrainQueue(uint64_t id) {
  for (;;) {
    const auto it = handles_.find(id);
    if (it == handles_.end()) return;
    Handle& h = *it->second;
    if (h.current != nullptr || h.queue.empty()) return;
    std::unique_ptr<Op> op = std::move(h.queue.front());
    h.queue.pop_front();
    ProcessOp(std::move(op));
  }
}

void Server::Impl::CloseHandle(Handle* h, std::unique_ptr<Op>* op) {
  std::deque<std::unique_ptr<Op>> waiting = ReleaseHandle(h);
  v1::Reply reply;
  reply.set_request_id((*op)->request.request_id());
  reply.mutable_close();
  SendReply(**op, reply);
  // requests queued behind the Close now find no handle
  for (auto& next : waiting) ProcessOp(std::move(next));
}

std::deque<std::unique_ptr<Server::Impl::Op>> Server::Impl::ReleaseHandle(Handle* h) {
  // the envs are freed by their workers; the handle is gone at once
  for (const Job& job : h->jobs) {
    worker_load_[job.worker] -= job.count;
    SendDetachedClose(job.worker, job.shard);
  }
  Client& client = clients_[h->owner];
  client.handles.erase(h->id);
  client.envs -= h->num_envs;
  std::deque<std::unique_ptr<Op>> waiting = std::move(h->queue);
  handles_.erase(h->id);
  return waiting;
}

void Server::Impl::SendDetachedClose(int worker, Shard* shard) {
  auto job = std::make_unique<Job>();
  job->kind = JobKind::kClose;
  job->worker = worker;
  job->shard = shard;
  Job* raw = job.get();
  detached_jobs_.emplace(raw, std::move(job));
  Dispatch(raw);
}

// ---------------------------------------------------------------- replies

void Server::Impl::SendReply(const Op& op, const v1::Reply& reply) {
  zmq::message_t body(reply.ByteSizeLong());
  reply.SerializeWithCachedSizesToArray(static_cast<uint8_t*>(body.data()));
  Remember(op, &body);
  if (op.decoded && config_.drop_reply_for_testing && config_.drop_reply_for_testing(op.request)) {
    Log("test hook: dropped the reply to request_id " + std::to_string(op.request.request_id()));
    return;
  }
  SendFrames(op.client, op.delimiter, &body);
}

void Server::Impl::SendFrames(const std::string& client, bool delimiter, zmq::message_t* body) {
  if (direct_) {
    direct_replies_.emplace_back(static_cast<const char*>(body->data()), body->size());
    return;
  }
  zmq::message_t identity(client.data(), client.size());
  // a vanished client's reply is dropped by the ROUTER
  router_->send(identity, zmq::send_flags::sndmore);
  if (delimiter) router_->send(zmq::message_t(), zmq::send_flags::sndmore);
  router_->send(*body, zmq::send_flags::none);
}

void Server::Impl::Remember(const Op& op, zmq::message_t* body) {
  // zmq_msg_copy shares the bytes (reference counted) instead of copying them
  const uint64_t request_id = op.request.request_id();
  if (request_id == 0 || op.cache == CacheIn::kNone) return;
  if (op.cache == CacheIn::kHandle) {
    const auto it = handles_.find(op.cache_handle);
    if (it == handles_.end()) return;
    it->second->last_request_id = request_id;
    it->second->last_reply.copy(*body);
    return;
  }
  const auto it = clients_.find(op.client);
  if (it == clients_.end()) return;
  it->second.in_flight.erase(request_id);
  it->second.last_request_id = request_id;
  it->second.last_reply.copy(*body);
}

bool Server::Impl::AnswerDuplicate(const Op& op) {
  // handle-less requests; Reset/Step are checked against their handle's cache
  const uint64_t request_id = op.request.request_id();
  if (request_id == 0) return false;
  const auto it = clients_.find(op.client);
  if (it == clients_.end()) return false;
  Client& client = it->second;
  if (client.in_flight.count(request_id) > 0) {
    // still being served: its reply goes to this client when it is ready
    Log("request_id " + std::to_string(request_id) + " from client " + Hex(op.client) +
        " is a retry of a request still being served; its reply will answer both");
    return true;
  }
  if (client.last_request_id != request_id) return false;
  Log("request_id " + std::to_string(request_id) + " from client " + Hex(op.client) +
      " is a retry; answered from the reply cache");
  zmq::message_t copy;
  copy.copy(client.last_reply);
  SendFrames(op.client, op.delimiter, &copy);
  return true;
}

void Server::Impl::ReplyError(const Op& op, ErrorCode code, const std::string& message) {
  Log(std::string("error ") + ErrorCodeName(code) + " on " +
      (op.decoded ? BodyName(op.request.body_case()) : "undecoded request") + " (request_id " +
      std::to_string(op.request.request_id()) + ") from client " + Hex(op.client) + ": " + message);
  v1::Reply reply;
  reply.set_request_id(op.request.request_id());
  reply.mutable_error()->set_code(ErrorCodeToWire(code));
  reply.mutable_error()->set_message(message);
  SendReply(op, reply);
}

// ---------------------------------------------------------------- Server

Server::Server(ServerConfig config, const EnvRegistry& registry, const TeacherRegistry& teachers)
    : impl_(std::make_unique<Impl>(std::move(config), registry, teachers)) {}

Server::~Server() = default;

void Server::Start() { impl_->Start(); }
void Server::StartDirect() { impl_->StartDirect(); }
std::vector<std::string> Server::HandleDirect(const std::string& client, const std::string& frame) {
  return impl_->HandleDirect(client, frame);
}
std::string Server::endpoint() const { return impl_->endpoint(); }
void Server::Stop() { impl_->Stop(); }
void Server::Wait() { impl_->Wait(); }
const ServerConfig& Server::config() const { return impl_->config(); }
std::string Server::curve_public_key() const { return impl_->curve_public_key(); }

}  // namespace demogym
