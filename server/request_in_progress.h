// One request being served by the front end: its envelope, the decoded
// message and, for a Make, the work in progress.
#ifndef DEMOGYM_SERVER_REQUEST_IN_PROGRESS_H_
#define DEMOGYM_SERVER_REQUEST_IN_PROGRESS_H_

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/options.h"
#include "envs/common/env.h"
#include "proto/demogym.pb.h"
#include "server/worker.h"

namespace demogym {
namespace server_internal {

// Who owns a request (docs/design.md §11.8). Without CURVE: the ZeroMQ routing
// id the client chose. With CURVE: the client's public key (the ZAP User-Id,
// 40 Z85 characters, never a NUL), a NUL, then the routing id, so another key
// that forges a routing id owns nothing of the first's.
inline std::string OwnerKey(bool curve, const std::string& user_id, const std::string& route) {
  return curve ? user_id + '\0' + route : route;
}
// The routing id of an OwnerKey (the address its replies go to).
inline std::string RouteOf(bool curve, const std::string& key) {
  return curve ? key.substr(key.find('\0') + 1) : key;
}

// Bytes of a client's requests the front end holds behind its busy handles
// (--max-queued-request-bytes): counted from the queue until the request is
// served and destroyed.
class HeldRequestBytes {
 public:
  HeldRequestBytes() = default;
  HeldRequestBytes(const HeldRequestBytes&) = delete;
  HeldRequestBytes& operator=(const HeldRequestBytes&) = delete;
  ~HeldRequestBytes() { Release(); }
  void Hold(std::shared_ptr<std::size_t> counter, std::size_t bytes) {
    Release();
    counter_ = std::move(counter);
    bytes_ = bytes;
    *counter_ += bytes_;
  }

 private:
  void Release() {
    if (counter_ != nullptr) *counter_ -= bytes_;
    counter_.reset();
  }
  std::shared_ptr<std::size_t> counter_;
  std::size_t bytes_ = 0;
};

struct Op {
  std::string client;      // the owner key (OwnerKey): handles and cached replies
  std::string route;       // the routing id: where the reply goes
  int fd = -1;             // the connection it came on (ZMQ_SRCFD), -1 if none
  bool delimiter = false;  // REQ envelope: echo the empty frame
  bool decoded = false;
  // whether the reply is remembered for retries (ReplyCache), in the
  // client's scope (cache_handle 0) or in handle cache_handle's
  bool cached = false;
  uint64_t cache_handle = 0;
  v1::Request request;
  std::size_t wire_bytes = 0;  // the request frame's size
  HeldRequestBytes held;       // while it waits behind a busy handle
  // Make in progress
  uint64_t new_handle = 0;
  int num_envs = 0;
  Options options;
  Options teacher_options;
  EnvSpec spec;
  std::vector<std::unique_ptr<Job>> jobs;
  int pending = 0;
};

}  // namespace server_internal
}  // namespace demogym

#endif  // DEMOGYM_SERVER_REQUEST_IN_PROGRESS_H_
