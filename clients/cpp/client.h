// C++ client of demogym-server (docs/design.md §2).
//
// `Client` owns one DEALER socket per server (one, or several behind one
// client: "A,B,C", docs/design.md §11.10) and turns each request into one
// round trip with a timeout, retried Lazy Pirate style. `RemoteEnv`
// and `RemoteVectorEnv` wrap a server-side handle with a Gymnasium-like
// interface. None of these classes is thread-safe; use one Client per thread.
//
//   demogym::Client client("tcp://127.0.0.1:5555");
//   demogym::RemoteEnv env(&client, "CartPoleSwingUp-v0");
//   demogym::RemoteEnv::ResetResult first = env.Reset(7);
//   demogym::RemoteEnv::StepResult next = env.Step(Eigen::VectorXd::Zero(1));
#ifndef DEMOGYM_CLIENTS_CPP_CLIENT_H_
#define DEMOGYM_CLIENTS_CPP_CLIENT_H_

#include <Eigen/Core>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/options.h"
#include "core/status.h"
#include "envs/common/env.h"
#include "proto/demogym.pb.h"

namespace demogym {

struct WireReply;  // clients/cpp/step_reply_reader.h
class RemoteEnvPool;
// Reads a Step or Reset reply straight from its bytes; false leaves it to
// the Protobuf parser. May throw (the call then throws it).
using WireDecoder = std::function<bool(const WireReply&)>;

// Thrown when the server does not answer within the client's timeout. It is
// a demogym::Error (code INTERNAL) so that one catch handles every failure.
class TimeoutError : public Error {
 public:
  explicit TimeoutError(const std::string& message) : Error(ErrorCode::kInternal, message) {}
};

// Requests are retried the Lazy Pirate way (ZeroMQ guide, ch. 4): when no
// reply comes within `timeout_s`, the socket is closed and reopened and the
// same request (same request_id) is sent again, up to `max_tries` times in
// all; then TimeoutError. The server answers a retry from its reply cache, so
// a retried Step is applied once. Long requests (Demonstrate, Evaluate) pass
// a longer timeout of their own.
struct ClientConfig {
  double timeout_s = 2.5;  // wait for the reply of one try (CLI --timeout)
  int max_tries = 3;       // tries of one request (CLI --tries)
  // CurveZMQ (a server started with --curve-secret-key): the server's public
  // key and this client's secret key, Z85 (40 characters) each; both or
  // neither. The client's public key, derived from the secret one, must be on
  // the server's --allow-keys list. CLI: --curve-server-key FILE
  // --curve-secret-key FILE (files from `demogym keygen`).
  std::string curve_server_key;
  std::string curve_secret_key;
};

// What `ListEnvs` returns.
struct EnvList {
  std::vector<EnvSpec> envs;
  v1::Limits limits;
};

// What `Make` returns: the server-side handle and the env's spec.
struct MadeHandle {
  uint64_t handle = 0;
  int num_envs = 0;
  EnvSpec spec;
};

// Stateless requests spread over the servers of a Client (CallSpread): request
// i (0 <= i < count) is built by request(i) when it is first sent, waits at
// most timeout_s(i) per try, and its reply goes to on_reply(i, reply, server)
// in order i = 0, 1, ... whichever server answered. Only for requests whose
// reply does not depend on the server or on what ran before (Demonstrate,
// Evaluate: seeded per episode, docs/design.md §2.6).
struct SpreadJob {
  int count = 0;
  std::function<v1::Request(int)> request;
  std::function<double(int)> timeout_s;
  int per_server = 1;  // requests in flight on one server at once
  std::function<void(int, const v1::Reply&, int)> on_reply;
};

// A Reset or Step request of a handle sent by Client::Send and not answered
// yet (docs/design.md §2.5.1): its id and bytes, kept for the retries, which
// re-send them as they are. Owned by the caller (one per slice of a vector
// env, reused from step to step); it must stay in place while in flight.
struct PendingCall {
  PendingCall() = default;
  PendingCall(const PendingCall&) = delete;
  PendingCall& operator=(const PendingCall&) = delete;
  bool in_flight() const { return request_id != 0; }

  uint64_t request_id = 0;  // 0: not in flight
  int server = 0;           // the server of its handle
  std::string bytes;        // the request as sent (its memory reused)
  // the current try: when it was sent, and how many tries so far
  std::chrono::steady_clock::time_point sent_at;
  int tries = 0;
  // its reply, when another wait of the same Client read it first
  std::string early_reply;
  bool has_early_reply = false;
};

// What Client::ReceiveAny read: the reply to calls[index]. Its bytes stay
// valid until the next receive of the Client.
struct AsyncReply {
  int index = -1;
  const char* data = nullptr;
  std::size_t size = 0;
  // false: `*wire` holds it (a plain Reset or Step reply, read straight from
  // its bytes); true: `*reply` holds it parsed (an error, or laid out
  // otherwise)
  bool parsed = false;
};

class Client {
 public:
  // Connects (lazily, as ZeroMQ does) to `endpoints`: one endpoint, e.g.
  // "tcp://127.0.0.1:5555", or several separated by commas, one DEALER each
  // (docs/design.md §11.10). With CURVE every server has the same key.
  // Each endpoint is checked first (core/endpoint.h): InvalidArgument for
  // one without a transport or whose host name does not resolve (looked up
  // once here; an IP address is not). Never waits for a server.
  explicit Client(std::string endpoints, ClientConfig config = ClientConfig());
  ~Client();
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  // One round trip. Sets a fresh request_id, waits at most the configured
  // timeout per try, max_tries tries (TimeoutError after that) and throws demogym::Error with the
  // server's code and message when the reply carries an error. With several
  // servers, Reset/Step/Close go to the server that made the handle; other
  // requests go round-robin to the servers still answering, and a server
  // that does not answer within the tries is dropped and the request sent
  // to the next one.
  v1::Reply Call(v1::Request request);
  // As Call with an explicit timeout for this call only.
  v1::Reply Call(v1::Request request, double timeout_s);
  // As Call, parsing into `*reply` (a message reused across calls keeps its
  // memory, which matters for big vector Step replies).
  // `max_tries` <= 0 uses the configured number.
  void CallInto(v1::Request* request, v1::Reply* reply, double timeout_s, int max_tries = 0);
  // As CallInto, but a reply to this request that ReadWireReply
  // (clients/cpp/step_reply_reader.h) accepts goes to `decode` first: when that
  // returns true, the call is done and returns true, `*reply` untouched;
  // otherwise the reply is parsed into `*reply` (false). Used by RemoteEnv
  // and RemoteVectorEnv for their Reset and Step replies.
  bool CallDecoded(v1::Request* request, v1::Reply* reply, double timeout_s,
                   const WireDecoder& decode);

  // Several requests in flight (docs/design.md §2.5.1). Send gives
  // `*request` (a Reset or Step of a handle) a fresh request id, serializes
  // it into call->bytes and puts it on its server's socket without waiting.
  // ReceiveAny waits for the reply of any of calls[0 .. count) in flight,
  // in whatever order they come, marks that call answered and returns it;
  // replies to other calls of this Client in flight are kept for them,
  // replies to requests nobody waits for are dropped. A call unanswered
  // after the timeout is retried the Lazy Pirate way: its server's socket
  // is reopened and every call in flight on it re-sent with the same id and
  // bytes (the server answers a repeat from its per-handle reply cache, so
  // a Step runs once); after max_tries tries of one call, TimeoutError
  // naming the server. Error replies are returned parsed, not thrown.
  void Send(v1::Request* request, PendingCall* call);
  AsyncReply ReceiveAny(PendingCall* const* calls, int count, WireReply* wire, v1::Reply* reply);
  // Forgets a call in flight (its reply will be dropped); for destructors.
  void Abandon(PendingCall* call);

  // Server identification ("demogym-server <version>").
  std::string Ping();
  EnvList ListEnvs();
  MadeHandle Make(const std::string& env_id, const Options& options, int num_envs, uint64_t seed);
  // Releases a handle. `timeout_s` <= 0 uses the configured timeout,
  // `max_tries` <= 0 the configured tries.
  void CloseHandle(uint64_t handle, double timeout_s = 0.0, int max_tries = 0);

  // Runs `job` over every server still answering, at most job.per_server
  // requests in flight on each. A server that gives no reply within the
  // tries (its oldest request's timeout, counted from its last reply) is
  // dropped and its requests go to the others; TimeoutError when none is
  // left. One server and per_server 1: one Call after the other.
  void CallSpread(const SpreadJob& job);

  // The endpoints as given ("A,B,C"), and one by one.
  const std::string& endpoint() const { return endpoint_; }
  int num_endpoints() const { return static_cast<int>(peers_.size()); }
  const std::string& endpoint(int server) const;
  // The server (0-based) that made a handle returned by Make: its top 16 bits.
  static int ServerOfHandle(uint64_t handle) { return static_cast<int>(handle >> kServerShift); }
  double timeout_s() const { return config_.timeout_s; }

 private:
  class Socket;
  struct Peer;
  struct AsyncScratch;  // ReceiveAny's poll list (clients/cpp/client_peer.h)
  // Make's handles carry the server in bits 48..63 (0 with one server, so
  // the server's own handle); Reset/Step/Close strip it.
  static constexpr int kServerShift = 48;
  // One try on `peer`: sends `bytes` and waits for the reply to
  // `request_id`; false after `timeout_s` without it.
  // `decode` (may be null) as in CallDecoded, `*decoded` set when it read
  // the reply.
  bool TryOnce(Peer& peer, const std::string& bytes, uint64_t request_id, v1::Reply* reply,
               double timeout_s, const WireDecoder* decode, bool* decoded);
  // Every try of one request on `peer` (reopening its socket in between);
  // false when none was answered.
  bool TryAll(Peer& peer, uint64_t request_id, v1::Reply* reply, double timeout_s, int tries,
              const WireDecoder* decode, bool* decoded);
  // CallInto and CallDecoded (`decode` null for CallInto); true when
  // `decode` read the reply.
  bool CallWith(v1::Request* request, v1::Reply* reply, double timeout_s, int max_tries,
                const WireDecoder* decode);
  [[noreturn]] void ThrowTimeout(const std::string& who, double timeout_s, int tries) const;
  // in_flight.cc: the serialized request with its handle made the server's
  // own; returns the server. Throws NotFound for a handle of no server.
  int SerializePinned(v1::Request* request, uint64_t handle, std::string* bytes);
  // keeps `data` for the call in flight with this id, if there is one
  void KeepEarlyReply(uint64_t request_id, const char* data, std::size_t size);
  // reopens `peer`'s socket and re-sends every call in flight on it
  void ReopenAndResend(int server);
  void ForgetCall(PendingCall* call);

  std::string endpoint_;
  ClientConfig config_;
  std::vector<std::unique_ptr<Peer>> peers_;
  int next_peer_ = 0;  // round-robin of the requests not bound to a handle
  uint64_t next_request_id_ = 1;
  std::string send_buffer_;
  std::vector<PendingCall*> in_flight_;  // every call sent and not answered
  std::unique_ptr<AsyncScratch> scratch_;
};

// A single env behind one server handle.
class RemoteEnv {
 public:
  struct ResetResult {
    Eigen::VectorXd obs;
    StepInfo info;
  };
  struct StepResult {
    Eigen::VectorXd obs;
    double reward = 0.0;
    bool terminated = false;
    bool truncated = false;
    StepInfo info;
  };

  // Makes `env_id` on the server. `client` must outlive this object.
  RemoteEnv(Client* client, const std::string& env_id, const Options& options = Options(),
            uint64_t seed = 0);
  // Closes the handle (errors are ignored).
  ~RemoteEnv();
  RemoteEnv(const RemoteEnv&) = delete;
  RemoteEnv& operator=(const RemoteEnv&) = delete;

  // Starts an episode. Without a seed the env continues its own seed
  // stream; `initial_state` (length state_dim) overrides the start
  // distribution.
  ResetResult Reset(std::optional<uint64_t> seed = std::nullopt,
                    const std::optional<Eigen::VectorXd>& initial_state = std::nullopt);
  StepResult Step(const Eigen::Ref<const Eigen::VectorXd>& action);
  // Releases the server handle. Idempotent.
  void Close();

  const EnvSpec& spec() const { return spec_; }
  uint64_t handle() const { return handle_; }
  int obs_dim() const { return spec_.observation_space.dim(); }
  int act_dim() const { return spec_.action_space.dim(); }

 private:
  Client* client_;
  EnvSpec spec_;
  uint64_t handle_ = 0;
  bool open_ = false;
  v1::Request step_request_;  // reused by Step (keeps its actions' memory)
  v1::Reply step_reply_;      // reused by Reset and Step
};

// num_envs envs of one id behind server handles; the server autoresets
// them in Gymnasium's NEXT_STEP mode: the step after an env terminated or
// truncated resets it (info.autoreset) and ignores its action.
//
// With batch_size = M < num_envs (M divides num_envs, M >= 2) the envs are
// num_envs / M slices of M envs, one server handle each (docs/design.md
// §2.5.1): slice k holds envs [k·M, (k+1)·M) and is made with seed
// seed + k·M, so env i has the seed stream of seed + i as in one handle.
// StepAsync sends one Step per slice without waiting and StepWait gathers
// the replies in whatever order they come, so the server steps the slices
// while the caller works; the results are the same bytes as one handle's.
//
//   demogym::RemoteVectorEnv envs(&client, "CartPoleSwingUp-v0", 256, {}, 0, 128);
//   envs.Reset({0});
//   envs.StepAsync(actions);                 // 2 Steps in flight
//   /* ... the caller's own work ... */
//   const auto& result = envs.StepWait();    // all 256 envs, env order
class RemoteVectorEnv {
 public:
  struct ResetResult {
    Eigen::MatrixXd obs;  // num_envs x obs_dim
    std::vector<StepInfo> infos;
  };
  struct StepResult {
    Eigen::MatrixXd obs;  // num_envs x obs_dim
    Eigen::VectorXd rewards;
    std::vector<bool> terminated;
    std::vector<bool> truncated;
    std::vector<StepInfo> infos;
  };

  // Makes `num_envs` envs; env i starts its seed stream at seed + i.
  // `batch_size` 0 means num_envs (one handle); otherwise it must divide
  // num_envs and be >= 2 (a one-env handle does not autoreset).
  RemoteVectorEnv(Client* client, const std::string& env_id, int num_envs,
                  const Options& options = Options(), uint64_t seed = 0, int batch_size = 0);
  ~RemoteVectorEnv();
  RemoteVectorEnv(const RemoteVectorEnv&) = delete;
  RemoteVectorEnv& operator=(const RemoteVectorEnv&) = delete;

  // `seeds`: empty (continue each env's stream), one (env i gets seed + i)
  // or num_envs. `initial_states`: empty, one for all, or num_envs. Every
  // slice is reset at once.
  ResetResult Reset(const std::vector<uint64_t>& seeds = {},
                    const std::vector<Eigen::VectorXd>& initial_states = {});
  // `actions` is num_envs x act_dim. One handle: one Step message for all
  // envs; slices: StepAsync + StepWait.
  StepResult Step(const Eigen::Ref<const Eigen::MatrixXd>& actions);
  // Sends every slice's Step (actions num_envs x act_dim) and returns
  // without waiting. FailedPrecondition while a step is in flight.
  void StepAsync(const Eigen::Ref<const Eigen::MatrixXd>& actions);
  // Waits for every slice StepAsync sent; all envs in env order. The result
  // is this env's own buffer, valid until its next step (copy to keep it).
  // When a slice's reply is an error, the other slices are still gathered
  // and the first error is thrown. FailedPrecondition without StepAsync.
  const StepResult& StepWait();
  void Close();

  const EnvSpec& spec() const { return spec_; }
  uint64_t handle() const { return handle_; }  // slice 0's handle
  int num_envs() const { return num_envs_; }
  int batch_size() const { return batch_size_; }
  int num_slices() const { return static_cast<int>(slices_.size()); }
  int obs_dim() const { return spec_.observation_space.dim(); }
  int act_dim() const { return spec_.action_space.dim(); }

 private:
  friend class RemoteEnvPool;
  struct Slice;  // clients/cpp/remote_slices.cc

  // remote_slices.cc: the slices' Make, Reset, Send and gathering
  void MakeSlices(const std::string& env_id, const Options& options, uint64_t seed);
  ResetResult ResetSlices(const std::vector<uint64_t>& seeds,
                          const std::vector<Eigen::VectorXd>& initial_states);
  // packs actions row `row_of_env(i)` of env i for every env of slice k and
  // sends its Step
  void SendSlice(int k, const Eigen::Ref<const Eigen::MatrixXd>& actions, const int* rows);
  // waits for one reply of the slices in flight, decodes it into `*out`
  // at row `first_row` of the slice's envs (kAtSliceRows: at the slice's own
  // env rows); returns the slice, and any error of its reply in `*error`
  static constexpr int kAtSliceRows = -1;
  int ReceiveSlice(StepResult* out, int first_row, std::exception_ptr* error);
  [[noreturn]] void ThrowBroken() const;

  Client* client_;
  EnvSpec spec_;
  uint64_t handle_ = 0;
  int num_envs_ = 0;
  int batch_size_ = 0;
  bool open_ = false;
  v1::Request step_request_;  // reused by Step (keeps its actions' memory)
  v1::Reply step_reply_;      // reused by Reset and Step
  // Info vectors made before each Step's large allocations
  // (clients/cpp/remote_env.cc FillSpares)
  std::vector<Eigen::VectorXd> spares_;
  // slices (batch_size < num_envs): one handle each, their calls in flight
  std::vector<std::unique_ptr<Slice>> slices_;
  std::vector<PendingCall*> calls_;  // slices_[k]'s call, for ReceiveAny
  int slices_in_flight_ = 0;
  bool stepping_ = false;  // StepAsync sent, StepWait not done
  std::string broken_;     // why the env cannot be used any more
  StepResult gathered_;    // StepWait's result, reused
};

// EnvPool's asynchronous shape over a sliced RemoteVectorEnv (docs/design.md
// §2.5.1): Send(actions, env_ids) steps the slices whose envs env_ids
// holds, Recv() returns the first slice that finished: batch_size envs with
// their global ids. Step = Send + Recv. Double buffering with two halves:
//
//   demogym::RemoteEnvPool pool(&client, "CartPoleSwingUp-v0", 256, 128);
//   pool.Reset({0});
//   pool.Send(first_actions, all_256_ids);       // both halves in flight
//   for (;;) {
//     const auto& half = pool.Recv();            // whichever half is done
//     pool.Send(policy(half.obs), half.env_ids);  // overlaps the other half
//   }
class RemoteEnvPool {
 public:
  // batch_size rows: row j is env env_ids[j]
  struct Batch : RemoteVectorEnv::StepResult {
    std::vector<int> env_ids;  // global env indices, ascending
  };

  // `batch_size` divides num_envs and is >= 2 (or equals num_envs).
  RemoteEnvPool(Client* client, const std::string& env_id, int num_envs, int batch_size,
                const Options& options = Options(), uint64_t seed = 0);

  // All num_envs envs, in env order (as RemoteVectorEnv::Reset). No slice
  // may be in flight.
  RemoteVectorEnv::ResetResult Reset(const std::vector<uint64_t>& seeds = {},
                                     const std::vector<Eigen::VectorXd>& initial_states = {});
  // Row j of `actions` is env env_ids[j]'s action. env_ids must cover
  // whole slices (every env of a slice, or none; any order) and no slice
  // of them may be in flight: InvalidArgument / FailedPrecondition naming
  // the slice otherwise.
  void Send(const Eigen::Ref<const Eigen::MatrixXd>& actions, const std::vector<int>& env_ids);
  // The first slice in flight whose reply comes. The result is the pool's
  // own buffer, valid until the next Recv (copy to keep it). A slice whose
  // reply is an error throws it (the slice is then no longer in flight).
  // FailedPrecondition when nothing is in flight.
  const Batch& Recv();
  void Close() { envs_.Close(); }

  const EnvSpec& spec() const { return envs_.spec(); }
  int num_envs() const { return envs_.num_envs(); }
  int batch_size() const { return envs_.batch_size(); }
  int obs_dim() const { return envs_.obs_dim(); }
  int act_dim() const { return envs_.act_dim(); }

 private:
  RemoteVectorEnv envs_;
  Batch received_;
  std::vector<int> rows_;  // Send: the actions row of each env (-1: none)
};

}  // namespace demogym

#endif  // DEMOGYM_CLIENTS_CPP_CLIENT_H_
