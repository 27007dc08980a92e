// One request being served by the front end: its envelope, the decoded
// message and, for a Make, the work in progress.
#ifndef DEMOGYM_SERVER_OP_H_
#define DEMOGYM_SERVER_OP_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/options.h"
#include "envs/common/env.h"
#include "proto/demogym.pb.h"
#include "server/worker.h"

namespace demogym {
namespace server_internal {

struct Op {
  std::string client;      // identity bytes
  bool delimiter = false;  // REQ envelope: echo the empty frame
  bool decoded = false;
  // whether the reply is remembered for retries (ReplyCache), in the
  // client's scope (cache_handle 0) or in handle cache_handle's
  bool cached = false;
  uint64_t cache_handle = 0;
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

}  // namespace server_internal
}  // namespace demogym

#endif  // DEMOGYM_SERVER_OP_H_
