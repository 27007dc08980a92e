// demogym-server: serves the built-in envs over ZeroMQ (docs/design.md §2).
//
//   demogym-server [--bind E] [--threads N] [--max-message-bytes B]
//                  [--max-envs-per-client N] [--max-batch N] [--max-clients N]
//                  [--idle-expiry-s S] [--disconnect-grace-s S]
//                  [--max-envs-total N] [--max-policy-weights N]
//                  [--max-request-steps N] [--max-step-substeps N]
//                  [--max-reply-bytes-in-flight B]
//                  [--max-cached-reply-bytes B]
//                  [--max-unread-reply-bytes B] [--max-unread-reply-bytes-total B]
//                  [--max-queued-request-bytes B]
//                  [--curve-secret-key FILE --allow-keys FILE]
//                  [--insecure] [--quiet] [--help] [--version]
//
// Exit status: 0 after SIGINT/SIGTERM, 2 on bad usage, 1 if it cannot start.
#include <pthread.h>

#include <cerrno>
#include <chrono>
#include <climits>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "core/status.h"
#include "envs/common/registry.h"
#include "proto/demogym.pb.h"
#include "server/server.h"

namespace {

volatile std::sig_atomic_t g_stop = 0;

void OnSignal(int) { g_stop = 1; }

const char kUsage[] =
    "usage: demogym-server [flags]\n"
    "\n"
    "Serves the demogym environments over ZeroMQ (ROUTER socket, protocol v1).\n"
    "\n"
    "flags:\n"
    "  --bind E                 endpoint to bind (default tcp://127.0.0.1:5555,\n"
    "                           loopback only); another address needs CURVE\n"
    "                           or --insecure\n"
    "  --threads N              env worker threads, 0 = one per core (default 0)\n"
    "  --max-message-bytes B    largest request accepted (default 67108864)\n"
    "  --max-envs-per-client N  envs one client may hold (default 4096)\n"
    "  --max-batch N            num_envs of one handle (default 4096)\n"
    "  --max-clients N          clients holding envs at once (default 256)\n"
    "  --max-episodes N         episodes of one Demonstrate/Evaluate (default 256)\n"
    "  --max-envs-total N       envs of all clients together (default 65536)\n"
    "  --max-policy-weights N   weights of a Demonstrate/Evaluate policy\n"
    "                           (default 1048576)\n"
    "  --max-request-steps N    episodes x steps of one Demonstrate/Evaluate\n"
    "                           (default 4000000)\n"
    "  --max-step-substeps N    envs x physics substeps (dt / physics_dt) of one\n"
    "                           Step of a handle, checked at Make (default 524288)\n"
    "  --max-reply-bytes-in-flight B\n"
    "                           predicted reply bytes of the Demonstrate/Evaluate\n"
    "                           jobs accepted, not yet answered (default 536870912)\n"
    "  --max-cached-reply-bytes B\n"
    "                           Demonstrate/Evaluate reply bytes kept for retries,\n"
    "                           least recently answered dropped first (default 1073741824)\n"
    "  --max-unread-reply-bytes B\n"
    "                           reply bytes one client has not read yet (held by the\n"
    "                           server for it); past it new work is refused until\n"
    "                           it reads (default 67108864)\n"
    "  --max-unread-reply-bytes-total B\n"
    "                           the same for all clients together (default 1073741824)\n"
    "  --max-queued-request-bytes B\n"
    "                           request bytes one client may have waiting behind its\n"
    "                           busy handles (default 8388608)\n"
    "  --idle-expiry-s S        close handles idle this long and free their envs,\n"
    "                           0 = never (default 3600)\n"
    "  --disconnect-grace-s S   free the handles of a client whose connection\n"
    "                           closed and that sent nothing for S s, 0 = never\n"
    "                           (default 30)\n"
    "  --curve-secret-key FILE  turn on CurveZMQ with this secret key (a file from\n"
    "                           `demogym keygen --out PREFIX`: PREFIX.key); clients\n"
    "                           pass PREFIX.key.pub as --curve-server-key\n"
    "  --allow-keys FILE        with --curve-secret-key: the client public keys\n"
    "                           admitted, one Z85 key per line ('#' comments);\n"
    "                           others get no reply and are logged\n"
    "  --insecure               allow a non-loopback --bind without CURVE\n"
    "  --quiet                  no log lines on stderr\n"
    "  --help                   this text\n"
    "  --version                the project and protocol versions\n";

[[noreturn]] void UsageError(const std::string& message) {
  std::fprintf(stderr, "demogym-server: %s (see demogym-server --help)\n", message.c_str());
  std::exit(2);
}

long long ParseInteger(const std::string& flag, const std::string& text, long long lo,
                       long long hi) {
  char* end = nullptr;
  errno = 0;
  const long long value = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || errno != 0 || value < lo || value > hi) {
    UsageError(flag + " needs a whole number in [" + std::to_string(lo) + ", " +
               std::to_string(hi) + "], got '" + text + "'");
  }
  return value;
}

double ParseSeconds(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !std::isfinite(value) || value < 0) {
    UsageError(flag + " needs a number of seconds >= 0, got '" + text + "'");
  }
  return value;
}

// The project version (CMake's project(VERSION)) and the protocol version of
// this server's Pong (docs/design.md §2), from a server run in-process.
void PrintVersion() {
  demogym::ServerConfig config;
  config.log = false;
  demogym::Server server(config, demogym::BuiltinEnvs());
  server.StartDirect();
  demogym::v1::Request ping;
  ping.set_request_id(1);
  ping.mutable_ping();
  const std::vector<std::string> replies = server.HandleDirect("version", ping.SerializeAsString());
  demogym::v1::Reply reply;
  if (replies.empty() || !reply.ParseFromString(replies[0]) || !reply.has_pong()) {
    std::fputs("demogym-server: the in-process server gave no Pong\n", stderr);
    std::exit(1);
  }
  std::printf("demogym-server %s (protocol version %u)\n", DEMOGYM_VERSION,
              reply.pong().protocol_version());
}

demogym::ServerConfig ParseFlags(int argc, char** argv) {
  // "--flag value" or "--flag=value"
  demogym::ServerConfig config;
  for (int i = 1; i < argc; ++i) {
    std::string flag = argv[i];
    std::string value;
    bool has_value = false;
    const size_t eq = flag.find('=');
    if (flag.rfind("--", 0) == 0 && eq != std::string::npos) {
      value = flag.substr(eq + 1);
      flag = flag.substr(0, eq);
      has_value = true;
    }
    if (flag == "--help" || flag == "-h") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    }
    if (flag == "--version") {
      PrintVersion();
      std::exit(0);
    }
    if (flag == "--quiet" || flag == "--insecure") {
      if (has_value) UsageError(flag + " takes no value");
      if (flag == "--quiet") config.log = false;
      if (flag == "--insecure") config.insecure = true;
      continue;
    }
    const bool known = flag == "--bind" || flag == "--threads" || flag == "--max-message-bytes" ||
                       flag == "--max-envs-per-client" || flag == "--max-batch" ||
                       flag == "--max-clients" || flag == "--idle-expiry-s" ||
                       flag == "--max-episodes" || flag == "--curve-secret-key" ||
                       flag == "--allow-keys" || flag == "--disconnect-grace-s";
    const bool budget = flag == "--max-envs-total" || flag == "--max-policy-weights" ||
                        flag == "--max-request-steps" || flag == "--max-reply-bytes-in-flight" ||
                        flag == "--max-step-substeps" || flag == "--max-cached-reply-bytes" ||
                        flag == "--max-unread-reply-bytes" ||
                        flag == "--max-unread-reply-bytes-total" ||
                        flag == "--max-queued-request-bytes";
    if (!known && !budget) UsageError("unknown flag '" + flag + "'");
    if (!has_value) {
      if (i + 1 >= argc) UsageError(flag + " needs a value");
      value = argv[++i];
    }
    if (flag == "--bind") {
      if (value.empty()) UsageError("--bind needs an endpoint such as tcp://127.0.0.1:5555");
      config.bind = value;
    } else if (flag == "--threads") {
      config.threads = static_cast<int>(ParseInteger(flag, value, 0, 1024));
    } else if (flag == "--max-message-bytes") {
      config.max_message_bytes = static_cast<std::size_t>(ParseInteger(flag, value, 1, 1LL << 40));
    } else if (flag == "--max-envs-per-client") {
      config.max_envs_per_client = static_cast<int>(ParseInteger(flag, value, 1, INT_MAX));
    } else if (flag == "--max-batch") {
      config.max_batch = static_cast<int>(ParseInteger(flag, value, 1, INT_MAX));
    } else if (flag == "--max-clients") {
      config.max_clients = static_cast<int>(ParseInteger(flag, value, 1, INT_MAX));
    } else if (flag == "--max-episodes") {
      config.max_episodes = static_cast<int>(ParseInteger(flag, value, 1, 1000000));
    } else if (flag == "--max-envs-total") {
      config.max_envs_total = static_cast<int>(ParseInteger(flag, value, 1, INT_MAX));
    } else if (flag == "--max-policy-weights") {
      config.max_policy_weights = ParseInteger(flag, value, 1, 1LL << 40);
    } else if (flag == "--max-request-steps") {
      config.max_request_steps = ParseInteger(flag, value, 1, 1LL << 50);
    } else if (flag == "--max-step-substeps") {
      config.max_step_substeps = ParseInteger(flag, value, 1, 1LL << 50);
    } else if (flag == "--max-reply-bytes-in-flight") {
      config.max_reply_bytes_in_flight =
          static_cast<std::size_t>(ParseInteger(flag, value, 1, 1LL << 50));
    } else if (flag == "--max-cached-reply-bytes") {
      config.max_cached_reply_bytes =
          static_cast<std::size_t>(ParseInteger(flag, value, 1, 1LL << 50));
    } else if (flag == "--max-unread-reply-bytes") {
      config.max_unread_reply_bytes =
          static_cast<std::size_t>(ParseInteger(flag, value, 1, 1LL << 50));
    } else if (flag == "--max-unread-reply-bytes-total") {
      config.max_unread_reply_bytes_total =
          static_cast<std::size_t>(ParseInteger(flag, value, 1, 1LL << 50));
    } else if (flag == "--max-queued-request-bytes") {
      config.max_queued_request_bytes =
          static_cast<std::size_t>(ParseInteger(flag, value, 1, 1LL << 50));
    } else if (flag == "--curve-secret-key") {
      if (value.empty()) UsageError("--curve-secret-key needs a key file");
      config.curve_secret_key_file = value;
    } else if (flag == "--allow-keys") {
      if (value.empty()) UsageError("--allow-keys needs a file of client public keys");
      config.allow_keys_file = value;
    } else if (flag == "--idle-expiry-s") {
      config.idle_expiry_s = ParseSeconds(flag, value);
    } else if (flag == "--disconnect-grace-s") {
      config.disconnect_grace_s = ParseSeconds(flag, value);
    }
  }
  return config;
}

}  // namespace

int main(int argc, char** argv) {
  const demogym::ServerConfig config = ParseFlags(argc, argv);

  // the server's threads inherit a mask without SIGINT/SIGTERM, so the
  // signals reach this thread only and never interrupt a ZeroMQ call there
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  struct sigaction action {};
  action.sa_handler = OnSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  std::signal(SIGPIPE, SIG_IGN);

  demogym::Server server(config, demogym::BuiltinEnvs());
  try {
    server.Start();
  } catch (const demogym::Error& e) {
    // a malformed --bind is bad usage; a port in use is a failure
    std::fprintf(stderr, "demogym-server: %s\n", e.what());
    return e.code() == demogym::ErrorCode::kInvalidArgument ? 2 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "demogym-server: %s\n", e.what());
    return 1;
  }
  pthread_sigmask(SIG_UNBLOCK, &signals, nullptr);
  std::fprintf(stderr, "demogym-server listening on %s\n", server.endpoint().c_str());

  // the handler sets a flag; this loop notices it
  while (!g_stop) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  if (config.log) std::fputs("demogym-server: shutting down\n", stderr);
  server.Stop();
  return 0;
}
