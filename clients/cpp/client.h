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
#include <cstdint>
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

  std::string endpoint_;
  ClientConfig config_;
  std::vector<std::unique_ptr<Peer>> peers_;
  int next_peer_ = 0;  // round-robin of the requests not bound to a handle
  uint64_t next_request_id_ = 1;
  std::string send_buffer_;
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

// num_envs envs of one id behind one server handle; each Reset/Step is one
// message for all envs. The server autoresets in Gymnasium's NEXT_STEP mode:
// the step after an env terminated or truncated resets it (info.autoreset)
// and ignores its action.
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
  RemoteVectorEnv(Client* client, const std::string& env_id, int num_envs,
                  const Options& options = Options(), uint64_t seed = 0);
  ~RemoteVectorEnv();
  RemoteVectorEnv(const RemoteVectorEnv&) = delete;
  RemoteVectorEnv& operator=(const RemoteVectorEnv&) = delete;

  // `seeds`: empty (continue each env's stream), one (env i gets seed + i)
  // or num_envs. `initial_states`: empty, one for all, or num_envs.
  ResetResult Reset(const std::vector<uint64_t>& seeds = {},
                    const std::vector<Eigen::VectorXd>& initial_states = {});
  // `actions` is num_envs x act_dim; one Step message for all envs.
  StepResult Step(const Eigen::Ref<const Eigen::MatrixXd>& actions);
  void Close();

  const EnvSpec& spec() const { return spec_; }
  uint64_t handle() const { return handle_; }
  int num_envs() const { return num_envs_; }
  int obs_dim() const { return spec_.observation_space.dim(); }
  int act_dim() const { return spec_.action_space.dim(); }

 private:
  Client* client_;
  EnvSpec spec_;
  uint64_t handle_ = 0;
  int num_envs_ = 0;
  bool open_ = false;
  v1::Request step_request_;  // reused by Step (keeps its actions' memory)
  v1::Reply step_reply_;      // reused by Reset and Step
  // Info vectors made before each Step's large allocations
  // (clients/cpp/remote_env.cc FillSpares)
  std::vector<Eigen::VectorXd> spares_;
};

}  // namespace demogym

#endif  // DEMOGYM_CLIENTS_CPP_CLIENT_H_
