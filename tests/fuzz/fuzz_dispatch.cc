// libFuzzer target over the server's request decoder and dispatcher (docs/design.md
// §11): each input is one request frame, handled by a real Server object
// in direct mode (Server::StartDirect/HandleDirect: the same OnMessage ->
// decode -> validate -> dispatch -> reply path as over the ROUTER, on this
// thread, without sockets). The server lives across inputs, so handles made
// by one input are reset, stepped and closed by later ones. The first byte
// picks one of two clients (cross-client handle use); the rest is the frame.
//
// Checked: the server never crashes (ASan/UBSan abort on memory or UB
// errors), every decoded request gets exactly one reply that parses as a
// Reply with the same request_id, and every error reply carries a message.
//
// To keep an input fast, Demonstrate/Evaluate episodes are cut to 0.05 s and
// the options physics_dt, dt and max_episode_steps are dropped (a valid but
// tiny physics_dt would make one Step take minutes); everything else reaches
// the server as the fuzzer wrote it.
#include <google/protobuf/stubs/logging.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "envs/common/registry.h"
#include "proto/demogym.pb.h"
#include "server/server.h"

namespace {

demogym::Server* TheServer() {
  static demogym::Server* const server = [] {
    // protobuf logs every string field with invalid UTF-8 it refuses; the
    // server answers those with INVALID_ARGUMENT, the log only slows us down
    google::protobuf::SetLogHandler(
        [](google::protobuf::LogLevel, const char*, int, const std::string&) {});
    demogym::ServerConfig config;
    config.log = false;
    config.max_message_bytes = 1 << 16;
    config.max_envs_per_client = 16;
    config.max_batch = 8;
    config.max_clients = 4;
    config.max_episodes = 2;
    auto* s = new demogym::Server(config, demogym::BuiltinEnvs());
    s->StartDirect();
    return s;
  }();
  return server;
}

template <typename Map>
void DropSlowOptions(Map* options) {
  for (const char* name : {"physics_dt", "dt", "max_episode_steps"}) options->erase(name);
}

// Makes expensive requests cheap; true if the request was changed.
bool Tame(demogym::v1::Request* request) {
  bool changed = false;
  auto cut = [&changed](double duration, bool zero_means_long) {
    if (duration > 0.05 || (zero_means_long && duration == 0.0)) {
      changed = true;
      return 0.05;
    }
    return duration;
  };
  if (request->has_make()) {
    const int before = request->make().options_size();
    DropSlowOptions(request->mutable_make()->mutable_options());
    changed = changed || request->make().options_size() != before;
  } else if (request->has_demonstrate()) {
    auto* d = request->mutable_demonstrate();
    const int before = d->options_size();
    DropSlowOptions(d->mutable_options());
    changed = changed || d->options_size() != before;
    d->set_duration_s(cut(d->duration_s(), false));
  } else if (request->has_evaluate()) {
    auto* e = request->mutable_evaluate();
    const int before = e->options_size();
    DropSlowOptions(e->mutable_options());
    changed = changed || e->options_size() != before;
    e->set_duration_s(cut(e->duration_s(), true));
  }
  return changed;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const std::string client = (data[0] & 1) ? "fuzz-client-b" : "fuzz-client-a";
  std::string frame(reinterpret_cast<const char*>(data + 1), size - 1);

  demogym::v1::Request request;
  const bool decodes = !frame.empty() && request.ParseFromString(frame);
  if (decodes && Tame(&request)) frame = request.SerializeAsString();

  const std::vector<std::string> replies = TheServer()->HandleDirect(client, frame);
  if (replies.size() > 1) {
    std::fprintf(stderr, "%zu replies to one request\n", replies.size());
    std::abort();
  }
  for (const std::string& bytes : replies) {
    demogym::v1::Reply reply;
    if (!reply.ParseFromString(bytes)) {
      std::fprintf(stderr, "a reply that does not parse\n");
      std::abort();
    }
    if (decodes && reply.request_id() != request.request_id()) {
      std::fprintf(stderr, "reply to request_id %llu carries %llu\n",
                   static_cast<unsigned long long>(request.request_id()),
                   static_cast<unsigned long long>(reply.request_id()));
      std::abort();
    }
    if (reply.has_error() && reply.error().code() != demogym::v1::Error::OK &&
        reply.error().message().empty()) {
      std::fprintf(stderr, "an error reply without a message\n");
      std::abort();
    }
  }
  // a decoded request is answered (a duplicate of one in flight is the only
  // exception, and direct mode has none in flight)
  if (replies.empty()) {
    std::fprintf(stderr, "no reply\n");
    std::abort();
  }
  return 0;
}
