// libFuzzer target over the server's request decoder and dispatcher (docs/design.md
// §11): requests are handled by a real Server object in direct mode
// (Server::StartDirect/HandleDirect: the same OnMessage -> decode -> validate
// -> dispatch -> reply path as over the ROUTER, on this thread, without
// sockets). One server lives across inputs. The first byte of an input picks
// one of two clients (bit 0, cross-client handle use) and its format (bit 7):
//   - raw (bit 7 clear): the rest is one request frame, as a client sends it;
//   - structured (bit 7 set): the rest builds up to kMaxRequests requests in
//     turn (request_builder.h): a byte picks the kind (Ping .. Evaluate, a
//     raw frame, a run of Steps), the following bytes fill its fields from
//     the registries' vocabulary; Reset/Step/Close address the handles the
//     input's Makes returned. The handles an input made are closed at its end.
//
// Checked: the server never crashes (ASan/UBSan abort on memory or UB
// errors), every request gets exactly one reply that parses as a Reply with
// the same request_id, and every error reply carries a message.
//
// To keep an input to milliseconds, tame.h bounds what a request costs
// (physics substeps per control step, substeps of a Demonstrate/Evaluate),
// the ServerConfig below keeps the limits small (max_episodes 2, 8 envs a
// handle, 16 a client) and an input runs at most kMaxInputSubsteps physics
// substeps of Steps.
#include <fuzzer/FuzzedDataProvider.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "envs/common/registry.h"
#include "proto/demogym.pb.h"
#include "server/server.h"
#include "tests/fuzz/request_builder.h"
#include "tests/fuzz/tame.h"

namespace {

using demogym::fuzz::Kind;
using demogym::fuzz::MadeHandle;
using demogym::fuzz::Session;

constexpr int kMaxEpisodes = 2;
constexpr int kMaxRequests = 16;
constexpr int kMaxBatchRequests = 3;      // Demonstrate/Evaluate of one input
constexpr int kMaxInputSubsteps = 20000;  // physics substeps of one input's Steps

demogym::Server* TheServer() {
  static demogym::Server* const server = [] {
    // log off: the server's lines and protobuf's (server/log.h) only slow us down
    demogym::ServerConfig config;
    config.log = false;
    config.max_message_bytes = 1 << 16;
    config.max_envs_per_client = 16;
    config.max_batch = 8;
    config.max_clients = 4;
    config.max_episodes = kMaxEpisodes;
    auto* s = new demogym::Server(config, demogym::BuiltinEnvs());
    s->StartDirect();
    return s;
  }();
  return server;
}

[[noreturn]] void Fail(const char* what) {
  std::fprintf(stderr, "%s\n", what);
  std::abort();
}

// Sends one frame; checks the replies (`request` is the decoded request, or
// nullptr when the frame does not decode) and returns the one reply.
demogym::v1::Reply Send(const std::string& client, const std::string& frame,
                        const demogym::v1::Request* request) {
  const std::vector<std::string> replies = TheServer()->HandleDirect(client, frame);
  // a request is answered (a duplicate of one in flight is the only
  // exception, and direct mode has none in flight)
  if (replies.empty()) Fail("no reply");
  if (replies.size() > 1) Fail("more than one reply to one request");
  demogym::v1::Reply reply;
  if (!reply.ParseFromString(replies.front())) Fail("a reply that does not parse");
  if (request != nullptr && reply.request_id() != request->request_id()) {
    std::fprintf(stderr, "reply to request_id %llu carries %llu\n",
                 static_cast<unsigned long long>(request->request_id()),
                 static_cast<unsigned long long>(reply.request_id()));
    std::abort();
  }
  if (reply.has_error() && reply.error().code() != demogym::v1::Error::OK &&
      reply.error().message().empty()) {
    Fail("an error reply without a message");
  }
  return reply;
}

// Tames and sends a request built by the harness.
demogym::v1::Reply SendRequest(const std::string& client, demogym::v1::Request* request) {
  demogym::fuzz::Tame(request, kMaxEpisodes);
  const std::string frame = request->SerializeAsString();
  // a string field with invalid UTF-8 serializes but does not decode
  demogym::v1::Request decoded;
  return Send(client, frame, decoded.ParseFromString(frame) ? request : nullptr);
}

bool IsOk(const demogym::v1::Reply& reply) {
  return !reply.has_error() || reply.error().code() == demogym::v1::Error::OK;
}

// Close of handle `id`, with a request_id of its own.
void CloseHandle(const std::string& client, uint64_t id, Session* session) {
  demogym::v1::Request close;
  close.set_request_id(session->next_request_id++);
  close.mutable_close()->set_handle(id);
  SendRequest(client, &close);
}

// One frame as it comes; a handle it made is closed again, so that raw
// Makes do not fill the client's env limit for the structured inputs.
void RunRaw(const std::string& client, const uint8_t* data, size_t size, Session* session) {
  std::string frame(reinterpret_cast<const char*>(data), size);
  demogym::v1::Request request;
  const bool decodes = !frame.empty() && request.ParseFromString(frame);
  if (decodes && demogym::fuzz::Tame(&request, kMaxEpisodes)) {
    frame = request.SerializeAsString();
  }
  const demogym::v1::Reply reply = Send(client, frame, decodes ? &request : nullptr);
  if (reply.has_make() && IsOk(reply)) CloseHandle(client, reply.make().handle(), session);
}

// Notes the handle a Make returned.
void Remember(const demogym::v1::Request& request, const demogym::v1::Reply& reply,
              Session* session) {
  if (!request.has_make() || !reply.has_make() || !IsOk(reply)) return;
  MadeHandle h;
  h.id = reply.make().handle();
  h.env_id = request.make().env_id();
  h.num_envs = static_cast<int>(reply.make().num_envs());
  const demogym::v1::EnvSpec& spec = reply.make().spec();
  for (uint32_t n : spec.observation_space().shape()) h.obs_dim += static_cast<int>(n);
  for (uint32_t n : spec.action_space().shape()) h.act_dim += static_cast<int>(n);
  h.state_dim = static_cast<int>(spec.state_dim());
  h.substeps = demogym::fuzz::SubstepsOf(h.env_id, request.make().options());
  session->handles.push_back(h);
}

// A run of Steps on one handle, a Reset first and whenever a single env's
// episode is over, within the input's substep budget.
void RunSteps(const std::string& client, FuzzedDataProvider* in, Session* session,
              int* substeps_left) {
  if (session->handles.empty()) return;
  const MadeHandle h =
      session->handles[in->ConsumeIntegralInRange<size_t>(0, session->handles.size() - 1)];
  const int cost = h.num_envs * h.substeps;
  int steps = in->ConsumeIntegralInRange<int>(1, 512);
  bool reset = in->ConsumeBool();
  for (; steps > 0 && *substeps_left >= cost; --steps) {
    demogym::v1::Request request;
    if (reset) {
      request.set_request_id(session->next_request_id++);
      request.mutable_reset()->set_handle(h.id);
      request.mutable_reset()->add_seeds(static_cast<uint64_t>(steps));
      reset = false;
      if (!IsOk(SendRequest(client, &request))) return;
      continue;
    }
    demogym::fuzz::BuildStep(h, in, session, &request);
    *substeps_left -= cost;
    const demogym::v1::Reply reply = SendRequest(client, &request);
    if (!IsOk(reply)) return;
    reset = h.num_envs == 1 && reply.step().terminated_size() == 1 &&
            (reply.step().terminated(0) || reply.step().truncated(0));
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const std::string client = (data[0] & 1) ? "fuzz-client-b" : "fuzz-client-a";
  // request_ids keep growing over the inputs: an input's first request is
  // never a retry of an earlier input's last one
  static uint64_t next_request_id = 1;
  Session session;
  session.next_request_id = next_request_id;
  if ((data[0] & 0x80) == 0) {
    RunRaw(client, data + 1, size - 1, &session);
    next_request_id = session.next_request_id;
    return 0;
  }

  FuzzedDataProvider in(data + 1, size - 1);
  int batch_left = kMaxBatchRequests;
  int substeps_left = kMaxInputSubsteps;
  for (int i = 0; i < kMaxRequests && in.remaining_bytes() > 0; ++i) {
    const Kind kind = demogym::fuzz::ConsumeKind(&in);
    if (kind == Kind::kRawFrame) {
      const std::string frame = in.ConsumeRandomLengthString(512);
      RunRaw(client, reinterpret_cast<const uint8_t*>(frame.data()), frame.size(), &session);
      continue;
    }
    if (kind == Kind::kStepRun) {
      RunSteps(client, &in, &session, &substeps_left);
      continue;
    }
    if (kind == Kind::kDemonstrate || kind == Kind::kEvaluate) {
      if (batch_left == 0) continue;
      --batch_left;
    }
    demogym::v1::Request request;
    demogym::fuzz::BuildRequest(kind, &in, &session, &request);
    if (request.has_step()) {
      substeps_left -= demogym::fuzz::kMaxSubsteps * 8;  // at most 8 envs a handle
      if (substeps_left < 0) continue;
    }
    const demogym::v1::Reply reply = SendRequest(client, &request);
    Remember(request, reply, &session);
  }
  for (const MadeHandle& h : session.handles) CloseHandle(client, h.id, &session);
  next_request_id = session.next_request_id;
  return 0;
}
