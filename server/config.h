// The server's settings (docs/design.md §2, §11): what demogym-server's flags
// set, read by the server's parts (server.h, curve_auth.h, handle_table.h,
// replies.h, requests.h) without the Server itself.
#ifndef DEMOGYM_SERVER_CONFIG_H_
#define DEMOGYM_SERVER_CONFIG_H_

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

#include "proto/demogym.pb.h"

namespace demogym {

struct ServerConfig {
  // A non-loopback bind needs CURVE (or `insecure`); Start refuses it otherwise.
  std::string bind = "tcp://127.0.0.1:5555";
  // Remote mode (docs/design.md §2): CurveZMQ with the secret key of this file
  // (`demogym keygen`) and a ZAP handler that admits only the client public
  // keys listed in `allow_keys_file`; both or neither.
  std::string curve_secret_key_file;          // --curve-secret-key FILE
  std::string allow_keys_file;                // --allow-keys FILE
  bool insecure = false;                      // --insecure: serve a non-loopback bind without CURVE
  int threads = 0;                            // 0: one worker per core
  std::size_t max_message_bytes = 64u << 20;  // --max-message-bytes
  int max_envs_per_client = 4096;             // --max-envs-per-client
  int max_batch = 4096;                       // --max-batch (num_envs of one handle)
  int max_clients = 256;                      // --max-clients
  double idle_expiry_s = 3600.0;              // --idle-expiry-s, 0 = never (docs/design.md §11.4)
  int max_episodes = 256;                     // --max-episodes: of one Demonstrate/Evaluate
  // Budgets of the whole server (docs/design.md §11), each refusal a
  // RESOURCE_EXHAUSTED naming its flag: envs of all clients together (Makes
  // in flight count), the weights of one Demonstrate/Evaluate policy, the
  // episodes x ceil(duration_s / dt) of one Demonstrate/Evaluate, and the
  // predicted reply bytes of the Demonstrate/Evaluate jobs accepted and not
  // yet answered (queued and running).
  int max_envs_total = 65536;                     // --max-envs-total
  int64_t max_policy_weights = int64_t{1} << 20;  // --max-policy-weights
  int64_t max_request_steps = 4000000;            // --max-request-steps
  // num_envs x physics substeps (dt / physics_dt) of one Step of a handle,
  // checked at Make: bounds the compute of one Step request.
  int64_t max_step_substeps = 524288;                  // --max-step-substeps
  std::size_t max_reply_bytes_in_flight = 512u << 20;  // --max-reply-bytes-in-flight
  // The bytes of Demonstrate/Evaluate replies the reply cache keeps for
  // retries, all clients together; beyond it the least recently answered
  // are dropped (a retry of a dropped one runs again, to the same bytes).
  std::size_t max_cached_reply_bytes = std::size_t{1} << 30;  // --max-cached-reply-bytes
  // Replies a client has not read (docs/design.md §11.9): the bytes handed
  // to libzmq and not yet written to its socket, plus those waiting in the
  // server and the predicted replies of its accepted Demonstrate/Evaluate
  // jobs; past it the client gets RESOURCE_EXHAUSTED for new work (its
  // replies still come, in order, as it reads). The same for all clients.
  std::size_t max_unread_reply_bytes = 64u << 20;  // --max-unread-reply-bytes
  std::size_t max_unread_reply_bytes_total = std::size_t{1}
                                             << 30;  // --max-unread-reply-bytes-total
  // Bytes of a client's requests waiting behind its busy handles.
  std::size_t max_queued_request_bytes = 8u << 20;  // --max-queued-request-bytes
  // expired handle ids remembered (oldest forgotten first) so that they
  // answer NOT_FOUND "expired" rather than "never made or closed"
  std::size_t expired_tombstones = 65536;
  // A client whose connection closed and that sent nothing for this long
  // loses its handles and is forgotten, so that it no longer counts for
  // --max-clients; 0 = never (docs/design.md §11.8).
  double disconnect_grace_s = 30.0;  // --disconnect-grace-s

  bool log = true;  // a line per client connect and per error (stderr)
  // Tests only: called with each decoded request before its reply is sent;
  // returning true drops the reply (it is still kept in the reply cache), as
  // if the network had lost it.
  std::function<bool(const v1::Request&)> drop_reply_for_testing;
};

}  // namespace demogym

#endif  // DEMOGYM_SERVER_CONFIG_H_
