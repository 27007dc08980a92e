// The front end (docs/design.md §2): lifecycle, the poll loop, decoding and
// routing. The pieces it routes to: requests.h (the request handlers),
// handle_table.h (clients and handles), reply_cache.h and replies.h (the
// reply path and retries), curve_auth.h (who may connect), connections.h
// (which clients have gone).
#include "server/server.h"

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

#include "server/server_impl.h"
#include "server/wire_scan.h"

namespace demogym {

// ---------------------------------------------------------------- lifecycle

void Server::Impl::CheckLimits() const {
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
  if (!(config_.disconnect_grace_s >= 0.0) || !std::isfinite(config_.disconnect_grace_s)) {
    throw InvalidArgument("--disconnect-grace-s must be a finite number >= 0 (0: never)");
  }
  server_internal::CheckBudgets(config_);
}

void Server::Impl::Start() {
  // check the limits, then bind before any thread starts
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (started_) throw FailedPrecondition("the server has already been started");
    started_ = true;
  }
  CheckLimits();
  server_internal::CheckBindPolicy(config_);
  threads_ = config_.threads > 0
                 ? config_.threads
                 : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));

  router_ = std::make_unique<zmq::socket_t>(context_, zmq::socket_type::router);
  router_->set(zmq::sockopt::linger, 0);
  if (curve_) {
    curve_auth_ = std::make_unique<CurveAuth>(&context_, log_);
    curve_auth_->LoadKeys(config_.curve_secret_key_file, config_.allow_keys_file);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      curve_public_key_ = curve_auth_->public_key();
    }
    curve_auth_->Attach(router_.get());
  }
  // closed connections (gone clients) and, with CURVE, failed handshakes
  monitor_ = std::make_unique<ConnectionMonitor>(&context_, log_);
  monitor_->Attach(router_.get(), curve_);
  replier_.set_connections(&connections_);
  // a client that reopens its socket (Lazy Pirate retry) keeps its routing
  // id, and with it its handles: the new connection takes the id over
  router_->set(zmq::sockopt::router_handover, 1);
  // Replies (docs/design.md §11.9): a full pipe is EAGAIN, a gone peer
  // EHOSTUNREACH, never a silent drop; the sink keeps what does not fit and
  // hands libzmq at most --max-unread-reply-bytes per client.
  router_->set(zmq::sockopt::router_mandatory, 1);
  router_->set(zmq::sockopt::sndhwm, kRouterSndHwm);
  // Requests: libzmq reads at most this many messages ahead per connection
  // (besides the one it is reading), so a client that floods holds at most
  // (kRouterRcvHwm + 1) x ZMQ_MAXMSGSIZE here; the rest waits in its own
  // socket and the kernel's buffers.
  router_->set(zmq::sockopt::rcvhwm, kRouterRcvHwm);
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
  socket_sink_ = std::make_unique<SocketReplySink>(router_.get(), config_.max_unread_reply_bytes,
                                                   config_.max_unread_reply_bytes_total);
  replier_.set_sink(socket_sink_.get());
  StartThreads();
}

void Server::Impl::StartThreads() {
  // the workers, the batch thread, then the front end
  requests_.SetThreads(threads_);
  workers_.Start(threads_);
  const std::string batch_endpoint =
      "inproc://demogym-batch-" + std::to_string(reinterpret_cast<uintptr_t>(this));
  batch_socket_ = std::make_unique<zmq::socket_t>(context_, zmq::socket_type::pair);
  batch_socket_->set(zmq::sockopt::linger, 0);
  batch_socket_->set(zmq::sockopt::rcvhwm, 0);
  batch_socket_->bind(batch_endpoint);
  ConfigureBatch();
  batch_runner_ = std::make_unique<BatchRunner>(&context_, batch_endpoint, batch_);
  front_end_ = std::thread(&Impl::FrontEndLoop, this);
}

void Server::Impl::ConfigureBatch() {
  // what Demonstrate/Evaluate run with: the registries, threads_ and the
  // per-request budgets
  batch_.envs = &registry_;
  batch_.teachers = &teachers_;
  batch_.threads = threads_;
  batch_.max_episodes = config_.max_episodes;
  batch_.max_reply_bytes = config_.max_message_bytes;
  batch_.max_policy_weights = config_.max_policy_weights;
  batch_.max_request_steps = config_.max_request_steps;
}

void Server::Impl::StartDirect() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (started_) throw FailedPrecondition("the server has already been started");
    started_ = true;
  }
  threads_ = 1;  // worker 0 only: this thread
  requests_.SetThreads(1);
  workers_.StartInline();
  ConfigureBatch();
  direct_sink_ = std::make_unique<CollectingReplySink>();
  replier_.set_sink(direct_sink_.get());
}

std::vector<std::string> Server::Impl::HandleDirect(const std::string& client,
                                                    const std::string& frame) {
  if (direct_sink_ == nullptr) throw FailedPrecondition("HandleDirect needs StartDirect()");
  std::vector<zmq::message_t> frames;
  frames.emplace_back(client.data(), client.size());
  frames.emplace_back(frame.data(), frame.size());
  direct_sink_->Take();  // what a call that threw left behind
  OnMessage(&frames);
  DrainCompleted();
  return direct_sink_->Take();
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
  if (curve_auth_ != nullptr) curve_auth_->Join();
  if (monitor_ != nullptr) monitor_->Close();
  batch_runner_.reset();  // cancels a running job and joins
  workers_.Stop();
  table_.Clear();
  requests_.Clear();
  router_.reset();
  batch_socket_.reset();
  context_.close();
  stopped_cv_.notify_all();
}

void Server::Impl::Wait() {
  std::unique_lock<std::mutex> lock(mutex_);
  stopped_cv_.wait(lock, [this] { return stopped_ || front_end_done_; });
}

// ---------------------------------------------------------------- front end

void Server::Impl::FrontEndLoop() {
  // Poll raw fds only (docs/design.md §2.9): the ROUTER's and the batch and
  // monitor PAIRs' ZMQ_FDs and the workers' eventfd. A ZMQ_FD signals
  // pending commands only: each socket is read until EAGAIN when it
  // signals (and at the start and every housekeeping), which re-arms it,
  // and since a send on the ROUTER may consume its signal, the ROUTER's
  // ZMQ_EVENTS is checked before sleeping after a send or a partial drain.
  // Housekeeping runs about once a second.
  const int batch_fd = batch_socket_->get(zmq::sockopt::fd);
  const int router_fd = router_->get(zmq::sockopt::fd);
  bool check_router = true;
  std::vector<zmq::pollitem_t> items = {{nullptr, router_fd, ZMQ_POLLIN, 0},
                                        {nullptr, workers_.completion_fd(), ZMQ_POLLIN, 0},
                                        {nullptr, batch_fd, ZMQ_POLLIN, 0},
                                        {nullptr, monitor_->fd(), ZMQ_POLLIN, 0},
                                        {nullptr, socket_sink_->fd(), ZMQ_POLLIN, 0}};
  // a quarter of the shortest expiry, within [0.01 s, 1 s]
  double period_s = 1.0;
  for (const double s : {config_.idle_expiry_s, config_.disconnect_grace_s}) {
    if (s > 0) period_s = std::min(period_s, std::max(s / 4, 0.01));
  }
  const auto period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(period_s));
  auto next_housekeeping = Clock::now() + period;
  std::vector<zmq::message_t> frames;
  // reads and serves at most kMaxMessagesPerPoll requests; true when the
  // ROUTER reached EAGAIN (which re-arms its fd)
  const auto drain_router = [&] {
    bool again = false;
    for (int n = 0; n < kMaxMessagesPerPoll; ++n) {
      frames.clear();
      if (!zmq::recv_multipart(*router_, std::back_inserter(frames), zmq::recv_flags::dontwait)) {
        again = true;
        break;
      }
      OnMessage(&frames);
      DrainCompleted();
    }
    socket_sink_->TakeSent();  // sent before the EAGAIN that re-armed the fd
    return again;
  };
  Clock::time_point spin_deadline;  // of the spin on a short Reset/Step's shards
  bool drain_pairs = true;
  for (;;) {
    try {
      if (drain_pairs) {
        DrainBatchDone();
        monitor_->Drain(&connections_, Clock::now());
        drain_pairs = false;
      }
      // a short Reset/Step was dispatched: its shards end within
      // microseconds, so spin rather than sleep. A request that comes
      // meanwhile (another handle's Step, docs/design.md §2.5.1) is read and
      // dispatched at once, and the spin goes on to its deadline.
      if (requests_.TakeAwaitingShards() && workers_.CoreToSpinOn()) {
        spin_deadline = Clock::now() + kSpinOnShards;
      }
      if (spin_deadline != Clock::time_point() && workers_.Outstanding()) {
        const Workers::SpinEnd end = workers_.AwaitCompletion(spin_deadline, router_fd);
        if (end == Workers::SpinEnd::kDone) {
          spin_deadline = Clock::time_point();
          DrainCompleted();
          continue;
        }
        if (end == Workers::SpinEnd::kRequest) {
          // more than a drain's worth waits: back to the poll loop
          check_router = !drain_router();
          if (check_router) spin_deadline = Clock::time_point();
          continue;
        }
      }
      spin_deadline = Clock::time_point();
      if (socket_sink_->TakeSent()) check_router = true;
      const bool router_ready =
          check_router && (router_->get(zmq::sockopt::events) & ZMQ_POLLIN) != 0;
      check_router = false;
      // replies waiting for a full pipe: a pipe that drains signals
      // nothing, so look again every few ms (docs/design.md §11.9)
      const auto wait = std::min<std::chrono::milliseconds>(
          std::chrono::duration_cast<std::chrono::milliseconds>(next_housekeeping - Clock::now()),
          socket_sink_->HasWaiting() ? kRetryWaitingReplies : std::chrono::milliseconds::max());
      const bool may_sleep = !router_ready && workers_.PrepareToSleep();
      zmq::poll(items, may_sleep ? std::max(wait, std::chrono::milliseconds(0))
                                 : std::chrono::milliseconds(0));
      workers_.Woke((items[1].revents & ZMQ_POLLIN) != 0);
      DrainCompleted();
      if (items[2].revents & ZMQ_POLLIN) DrainBatchDone();
      if (items[3].revents & ZMQ_POLLIN) monitor_->Drain(&connections_, Clock::now());
      if ((items[4].revents & ZMQ_POLLIN) != 0 || socket_sink_->HasWaiting()) {
        socket_sink_->RetryAll();
      }
      if (router_ready || (items[0].revents & ZMQ_POLLIN) != 0) {
        check_router = !drain_router();  // unless it reached EAGAIN
      }
      const auto now = Clock::now();
      if (now >= next_housekeeping) {
        Housekeeping(now);
        DrainCompleted();
        socket_sink_->Sweep();
        drain_pairs = true;
        check_router = true;
        next_housekeeping = now + period;
      }
    } catch (const zmq::error_t& e) {
      if (e.num() == EINTR) continue;
      if (e.num() != ETERM) log_(std::string("front end stops: ") + e.what());
      break;
    } catch (const std::exception& e) {
      // a request cannot get here (ProcessOp answers its own errors)
      log_(std::string("internal error in the front end, continuing: ") + e.what());
    }
  }
  router_.reset();
  batch_socket_.reset();
  monitor_->Close();
  std::lock_guard<std::mutex> lock(mutex_);
  front_end_done_ = true;
  stopped_cv_.notify_all();
}

bool Server::Impl::FrontEndIdle() {
  if (workers_.Outstanding()) return false;
  return router_ == nullptr || (router_->get(zmq::sockopt::events) & ZMQ_POLLIN) == 0;
}

void Server::Impl::OnMessage(std::vector<zmq::message_t>* frames) {
  // envelope: [routing id, (empty delimiter from REQ), payload]
  if (frames->empty()) return;
  auto op = std::make_unique<Op>();
  op->route = (*frames)[0].to_string();
  size_t first = 1;
  if (frames->size() >= 3 && (*frames)[1].size() == 0) {
    op->delimiter = true;
    first = 2;
  }
  // the owner: with CURVE the key ZAP admitted the connection with
  zmq::message_t& last = frames->back();
  std::string user;
  if (curve_) {
    try {
      user = last.gets("User-Id");
    } catch (const zmq::error_t&) {
      user.clear();  // not from a socket (direct mode): no key
    }
  }
  op->client = server_internal::OwnerKey(curve_, user, op->route);
  // the connection it came on, after the closes that came before it
  const auto now = Clock::now();
  if (monitor_ != nullptr) {
    // -1 for a message of an inproc:// connection (no fd; cppzmq's get() would throw)
    op->fd = zmq_msg_get(last.handle(), ZMQ_SRCFD);
    if (monitor_->MaySignal()) monitor_->Drain(&connections_, now);
    if (op->fd >= 0) connections_.OnMessage(op->client, op->route, op->fd, now);
  }
  if (table_.Touch(op->client, now)) log_("new " + replier_.Name(op->client));
  // a client that sends has read (some of) its replies: hand libzmq more
  // of them; one that is far past its budget gets no more replies queued
  if (socket_sink_ != nullptr) {
    socket_sink_->Retry(op->route);
    if (!socket_sink_->MayQueue(op->route)) {
      log_("dropped a request (request_id " +
           std::to_string(frames->size() > first ? PeekRequestId(frames->back()) : 0) + ") from " +
           replier_.Name(op->client) +
           " unanswered: " + std::to_string(socket_sink_->HeldBytes(op->route)) +
           " bytes of replies to it are unread, past --max-unread-reply-bytes and the "
           "refusals allowed beyond it");
      return;
    }
  }

  // exactly one payload frame within the size limit that decodes
  const size_t payloads = frames->size() - first;
  if (payloads != 1) {
    replier_.SendError(*op, ErrorCode::kInvalidArgument,
                       "expected one frame holding a serialized demogym.v1.Request after the "
                       "envelope, got " +
                           std::to_string(payloads) + " frames");
    return;
  }
  const zmq::message_t& payload = (*frames)[first];
  if (payload.size() > config_.max_message_bytes) {
    op->request.set_request_id(PeekRequestId(payload));
    replier_.SendError(*op, ErrorCode::kResourceExhausted,
                       "request of " + std::to_string(payload.size()) +
                           " bytes exceeds the server's message size limit of " +
                           std::to_string(config_.max_message_bytes) +
                           " bytes (--max-message-bytes); send fewer envs per request or "
                           "restart the server with a larger --max-message-bytes");
    return;
  }
  if (payload.size() == 0) {
    replier_.SendError(*op, ErrorCode::kInvalidArgument,
                       "empty request frame; expected a serialized demogym.v1.Request "
                       "(protocol version 1)");
    return;
  }
  // checked on arrival, before it is parsed (docs/design.md §11.9): no more
  // bytes than its known fields need, beyond a small allowance ...
  const std::optional<std::size_t> unknown = server_internal::UnknownWireBytes(
      static_cast<const uint8_t*>(payload.data()), payload.size(), v1::Request::descriptor());
  if (unknown && *unknown > kUnknownBytesAllowance) {
    op->request.set_request_id(PeekRequestId(payload));
    replier_.SendError(*op, ErrorCode::kInvalidArgument,
                       "request of " + std::to_string(payload.size()) + " bytes carries " +
                           std::to_string(*unknown) +
                           " bytes in fields the server does not know (unknown fields), more "
                           "than the allowance of " +
                           std::to_string(kUnknownBytesAllowance) +
                           " bytes; refused on arrival. Send only the fields of "
                           "demogym.v1.Request (protocol version 1)");
    return;
  }
  if (!op->request.ParseFromArray(payload.data(), static_cast<int>(payload.size()))) {
    op->request.Clear();
    replier_.SendError(*op, ErrorCode::kInvalidArgument,
                       "could not decode a demogym.v1.Request from the " +
                           std::to_string(payload.size()) +
                           "-byte frame (garbage or a truncated message); send one serialized "
                           "Request per frame (protocol version 1)");
    return;
  }
  op->decoded = true;
  op->wire_bytes = payload.size();
  // ... and no new work for a client whose unread replies are past its
  // budget (a Ping is still answered)
  if (socket_sink_ != nullptr && !op->request.has_ping()) {
    const std::string why = socket_sink_->Refusal(op->route, 0);
    if (!why.empty()) {
      replier_.SendError(*op, ErrorCode::kResourceExhausted, why);
      return;
    }
  }
  ProcessOp(std::move(op));
}

void Server::Impl::ProcessOp(std::unique_ptr<Op> op) {
  // answers every error itself; only a ZeroMQ failure escapes
  try {
    if (replier_.AnswerRetry(*op, 0)) return;
    switch (op->request.body_case()) {
      case v1::Request::kPing:
        requests_.Ping(*op);
        return;
      case v1::Request::kListEnvs:
        requests_.ListEnvs(*op);
        return;
      case v1::Request::kMake:
        op->cached = true;
        requests_.BeginMake(&op);
        return;
      case v1::Request::kReset:
      case v1::Request::kStep:
      case v1::Request::kClose:
        RouteHandleOp(&op);
        return;
      case v1::Request::kDemonstrate:
      case v1::Request::kEvaluate:
        op->cached = true;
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
    if (op != nullptr) replier_.SendError(*op, e.code(), e.what());
  } catch (const std::exception& e) {
    if (op != nullptr) {
      replier_.SendError(*op, ErrorCode::kInternal, std::string("internal error: ") + e.what());
    }
  }
}

void Server::Impl::RouteHandleOp(std::unique_ptr<Op>* op) {
  // Reset, Step, Close: one request per handle at a time, later ones wait in
  // order; a retry of the handle's last request is answered again
  const v1::Request& r = (*op)->request;
  const uint64_t id = r.has_reset()  ? r.reset().handle()
                      : r.has_step() ? r.step().handle()
                                     : r.close().handle();
  Handle& h = table_.Lookup((*op)->client, id);
  h.last_used = Clock::now();
  // a Step's size follows from its handle: refused on arrival, not when it
  // reaches the front of the handle's queue (docs/design.md §11.9)
  if (r.has_step()) {
    const int64_t expected = static_cast<int64_t>(h.num_envs) * h.act_dim;
    if (r.step().actions_size() != expected) {
      throw InvalidArgument("Step on handle " + std::to_string(id) +
                            " expects num_envs x act_dim = " + std::to_string(h.num_envs) + " x " +
                            std::to_string(h.act_dim) + " = " + std::to_string(expected) +
                            " actions, got " + std::to_string(r.step().actions_size()) +
                            "; refused on arrival");
    }
  }
  if (h.current != nullptr) {
    if (h.queue.size() >= kMaxQueuedPerHandle) {
      throw ResourceExhausted("more than " + std::to_string(kMaxQueuedPerHandle) +
                              " requests are waiting on handle " + std::to_string(id) +
                              "; wait for replies before sending more");
    }
    const std::shared_ptr<std::size_t>& queued = table_.client((*op)->client).queued_request_bytes;
    const std::size_t bytes = (*op)->wire_bytes;
    if (*queued + bytes > config_.max_queued_request_bytes) {
      throw ResourceExhausted(
          "this client has " + std::to_string(*queued) +
          " bytes of requests waiting behind its busy handles and this one of " +
          std::to_string(bytes) + " bytes would pass the server's limit of " +
          std::to_string(config_.max_queued_request_bytes) +
          " bytes per client (--max-queued-request-bytes); wait for replies before sending "
          "more, or restart the server with a larger --max-queued-request-bytes");
    }
    (*op)->held.Hold(queued, bytes);
    h.queue.push_back(std::move(*op));
    return;
  }
  if (replier_.AnswerRetry(**op, id)) return;
  // a Close is remembered with the client: the handle's scope goes with it
  (*op)->cached = true;
  (*op)->cache_handle = r.has_close() ? 0 : id;
  if (r.has_reset()) {
    requests_.BeginReset(&h, op);
  } else if (r.has_step()) {
    requests_.BeginStep(&h, op);
  } else {
    requests_.Close(&h, op);
  }
}

void Server::Impl::DrainCompleted() {
  // the jobs worker 0 ran inline, finished in order
  while (Job* job = workers_.TakeCompleted()) requests_.OnJobDone(job);
}

void Server::Impl::DrainBatchDone() {
  // until EAGAIN (which re-arms the PAIR's ZMQ_FD)
  BatchJob* job = nullptr;
  while (batch_socket_->recv(zmq::mutable_buffer(&job, sizeof(job)), zmq::recv_flags::dontwait)) {
    OnBatchDone(std::unique_ptr<BatchJob>(job));
  }
}

void Server::Impl::SubmitBatch(std::unique_ptr<Op> op) {
  // plan it (the per-request budgets; a bad request is answered here), count
  // its reply in flight (the whole server's budget), then run or queue it
  auto job = std::make_unique<BatchJob>();
  job->client = op->client;
  job->delimiter = op->delimiter;
  job->request = op->request;
  try {
    job->plan = std::make_unique<BatchPlan>(server_internal::PlanBatchJob(job->request, batch_));
    job->reply_bytes = static_cast<std::size_t>(std::ceil(job->plan->reply_bytes));
    server_internal::CheckReplyBytesInFlight(job->request, job->reply_bytes, reply_bytes_in_flight_,
                                             config_.max_reply_bytes_in_flight);
    if (socket_sink_ != nullptr) {
      const std::string why = socket_sink_->Refusal(op->route, job->reply_bytes);
      if (!why.empty()) throw ResourceExhausted(why);
    }
  } catch (const Error& e) {
    replier_.SendError(*op, e.code(), e.what());  // `op` is ours: ProcessOp cannot answer it
    return;
  } catch (const std::exception& e) {
    replier_.SendError(*op, ErrorCode::kInternal,
                       std::string("internal error planning a batch job: ") + e.what());
    return;
  }
  reply_bytes_in_flight_ += job->reply_bytes;
  if (socket_sink_ != nullptr) {
    socket_sink_->Promise(op->route, static_cast<int64_t>(job->reply_bytes));
  }
  if (batch_runner_ == nullptr) {
    // direct mode: no batch thread, the job runs here and now
    RunBatchJob(job.get(), batch_);
    OnBatchDone(std::move(job));
    return;
  }
  const std::size_t reply_bytes = job->reply_bytes;
  if (batch_runner_->Submit(std::move(job), kMaxQueuedBatchJobs)) {
    cache_.MarkInFlight(op->client, op->request.request_id());
  } else {
    reply_bytes_in_flight_ -= reply_bytes;
    if (socket_sink_ != nullptr) {
      socket_sink_->Promise(op->route, -static_cast<int64_t>(reply_bytes));
    }
    replier_.SendError(*op, ErrorCode::kResourceExhausted,
                       std::to_string(kMaxQueuedBatchJobs) +
                           " Demonstrate/Evaluate jobs are already waiting; retry when one "
                           "has finished");
  }
}

void Server::Impl::OnBatchDone(std::unique_ptr<BatchJob> job) {
  reply_bytes_in_flight_ -= job->reply_bytes;
  // the promise ends as its reply is handed on (it counts as unread then)
  if (socket_sink_ != nullptr) {
    socket_sink_->Promise(server_internal::RouteOf(curve_, job->client),
                          -static_cast<int64_t>(job->reply_bytes));
  }
  if (job->code != ErrorCode::kOk) {
    log_(std::string("error ") + ErrorCodeName(job->code) + " on " +
         server_internal::BodyName(job->request.body_case()) + " (request_id " +
         std::to_string(job->request.request_id()) + ") from " + replier_.Name(job->client) + ": " +
         job->message);
  }
  // the reply bytes move into the message (no copy of a large reply)
  auto* bytes = new std::string(std::move(job->reply));
  zmq::message_t body(
      bytes->data(), bytes->size(),
      [](void*, void* hint) { delete static_cast<std::string*>(hint); }, bytes);
  // a client forgotten meanwhile (idle) has no cache to remember it in
  if (table_.HasClient(job->client)) {
    cache_.Remember(job->client, 0, job->request.request_id(), &body, /*droppable=*/true);
  }
  replier_.SendBody(job->client, job->delimiter, &body);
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
void* Server::zmq_context() { return impl_->zmq_context(); }

}  // namespace demogym
