// Server::Impl, the server's state and its front end (docs/design.md §2.9):
// defined once here for server/server.cc (lifecycle, the poll loop, routing)
// and server/client_lifetime.cc (idle handles, gone clients, eviction).
// Internal to server/; no other floor includes it.
#ifndef DEMOGYM_SERVER_SERVER_IMPL_H_
#define DEMOGYM_SERVER_SERVER_IMPL_H_

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <iterator>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <utility>
#include <vector>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "core/status.h"
#include "proto/demogym.pb.h"
#include "server/batch.h"
#include "server/connections.h"
#include "server/curve_auth.h"
#include "server/handle_table.h"
#include "server/log.h"
#include "server/replies.h"
#include "server/reply_cache.h"
#include "server/request_in_progress.h"
#include "server/requests.h"
#include "server/server.h"
#include "server/worker.h"

namespace demogym {
namespace {

using server_internal::BatchContext;
using server_internal::BatchJob;
using server_internal::BatchPlan;
using server_internal::BatchRunner;
using server_internal::Clock;
using server_internal::CollectingReplySink;
using server_internal::ConnectionMonitor;
using server_internal::ConnectionTable;
using server_internal::CurveAuth;
using server_internal::Expiry;
using server_internal::Handle;
using server_internal::HandleTable;
using server_internal::Job;
using server_internal::Logger;
using server_internal::Op;
using server_internal::PeekRequestId;
using server_internal::Replier;
using server_internal::ReplyCache;
using server_internal::ReplySink;
using server_internal::Requests;
using server_internal::Shortage;
using server_internal::SocketReplySink;
using server_internal::Workers;

// Requests waiting behind a busy handle (a client pipelining on one handle).
constexpr size_t kMaxQueuedPerHandle = 64;
// Demonstrate/Evaluate requests waiting for the batch thread.
constexpr size_t kMaxQueuedBatchJobs = 16;
// Messages read from the ROUTER before the worker results are looked at.
constexpr int kMaxMessagesPerPoll = 64;
// The ROUTER's per-connection high-water marks [messages]: replies beyond
// the send one wait in the SocketReplySink (ZMQ_ROUTER_MANDATORY), requests
// beyond the receive one wait in the client's socket (docs/design.md §11.9).
constexpr int kRouterSndHwm = 1000;
constexpr int kRouterRcvHwm = 2;
// How often replies waiting for a full pipe are tried again.
constexpr std::chrono::milliseconds kRetryWaitingReplies{5};
// Bytes of a request beyond what its known fields need (unknown fields of a
// newer client, a non-canonical encoding) accepted on arrival.
constexpr std::size_t kUnknownBytesAllowance = 4096;
// The longest the front end spins on a short Reset/Step's shards before it
// sleeps in poll (docs/design.md §2.9).
constexpr std::chrono::microseconds kSpinOnShards{200};

}  // namespace

class Server::Impl : private Requests::Host {
 public:
  Impl(ServerConfig config, const EnvRegistry& registry, const TeacherRegistry& teachers)
      : config_(std::move(config)),
        registry_(registry),
        teachers_(teachers),
        log_(config_.log),
        curve_(!config_.curve_secret_key_file.empty()),
        table_(config_),
        cache_(config_.max_cached_reply_bytes),
        replier_(config_, &cache_, log_),
        requests_(config_, registry_, teachers_, &table_, &cache_, &replier_, this, log_) {
    server_internal::InstallProtobufLogHandler(log_);
  }
  ~Impl() override { Stop(); }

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
  void* zmq_context() { return context_.handle(); }
  std::string curve_public_key() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return curve_public_key_;
  }

 private:
  void CheckLimits() const;
  void StartThreads();
  void ConfigureBatch();
  void FrontEndLoop();
  void OnMessage(std::vector<zmq::message_t>* frames);
  void ProcessOp(std::unique_ptr<Op> op) override;
  void RouteHandleOp(std::unique_ptr<Op>* op);
  void Dispatch(Job* job) override { workers_.Dispatch(job); }
  void RunHere(Job* job, Clock::duration budget) override { workers_.RunHere(job, budget); }
  bool FrontEndIdle() override;
  void MakeRoom(const std::string& client, int64_t n) override;
  void DrainCompleted();
  void DrainBatchDone();
  void SubmitBatch(std::unique_ptr<Op> op);
  void OnBatchDone(std::unique_ptr<BatchJob> job);
  void Housekeeping(Clock::time_point now);
  // frees the idle handles of gone `client` (tombstones say `why`), adding
  // them to *freed, and forgets it if it then holds no envs (true then)
  bool ReleaseHandlesOf(const std::string& client, Expiry why, int* freed);
  void ReleaseGone(const std::string& client);

  const ServerConfig config_;
  const EnvRegistry& registry_;
  const TeacherRegistry& teachers_;
  const Logger log_;
  const bool curve_;  // owner keys name the client's public key (server/request_in_progress.h)
  int threads_ = 1;

  mutable std::mutex mutex_;
  std::condition_variable stopped_cv_;
  bool started_ = false;
  bool stopped_ = false;
  bool front_end_done_ = false;
  std::string endpoint_;
  std::string curve_public_key_;

  zmq::context_t context_;
  std::unique_ptr<zmq::socket_t> router_;
  std::unique_ptr<CurveAuth> curve_auth_;  // with CURVE only
  std::unique_ptr<ConnectionMonitor> monitor_;
  // the worker threads (docs/design.md §2.9); the front end steps envs only
  // for a short Step (Workers::RunHere)
  Workers workers_;
  // Demonstrate/Evaluate run on the batch thread (none in direct mode: there
  // they run at once); finished jobs come back on batch_socket_
  BatchContext batch_;
  std::unique_ptr<zmq::socket_t> batch_socket_;
  std::unique_ptr<BatchRunner> batch_runner_;
  // the predicted reply bytes of the jobs accepted and not yet answered
  // (--max-reply-bytes-in-flight; front end thread only)
  std::size_t reply_bytes_in_flight_ = 0;
  std::thread front_end_;

  // the front end's state (front end thread only)
  HandleTable table_;
  ReplyCache cache_;
  ConnectionTable connections_;
  Replier replier_;
  Requests requests_;
  // the ROUTER, or the replies HandleDirect returns (StartDirect)
  std::unique_ptr<SocketReplySink> socket_sink_;
  std::unique_ptr<CollectingReplySink> direct_sink_;
};

}  // namespace demogym

#endif  // DEMOGYM_SERVER_SERVER_IMPL_H_
