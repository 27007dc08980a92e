#include "server/curve_auth.h"

#include <cerrno>
#include <cstdint>
#include <iterator>
#include <utility>
#include <vector>
#include <zmq_addon.hpp>

#include "core/curve_keys.h"
#include "core/endpoint.h"
#include "core/status.h"
#include "server/allow_list.h"

namespace demogym {
namespace server_internal {
namespace {

std::string FrameText(const zmq::message_t& frame) {
  return std::string(static_cast<const char*>(frame.data()), frame.size());
}

}  // namespace

bool IsLoopbackEndpoint(const std::string& endpoint) {
  if (endpoint.rfind("ipc://", 0) == 0 || endpoint.rfind("inproc://", 0) == 0) return true;
  if (endpoint.rfind("tcp://", 0) != 0) return false;
  std::string host = endpoint.substr(6);
  const size_t colon = host.rfind(':');
  if (colon == std::string::npos) return false;
  host.resize(colon);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);
  }
  return host.rfind("127.", 0) == 0 || host == "localhost" || host == "::1" || host == "lo";
}

void CheckBindPolicy(const ServerConfig& config) {
  // the endpoint's form first: a missing transport or a host name is not a
  // question of CURVE
  CheckEndpoint(config.bind, EndpointUse::kBind, "--bind");
  const bool curve = !config.curve_secret_key_file.empty();
  if (curve != !config.allow_keys_file.empty()) {
    throw InvalidArgument(
        "--curve-secret-key FILE and --allow-keys FILE go together: the server's secret key "
        "and the list of client public keys it admits");
  }
  if (!curve && !config.insecure && !IsLoopbackEndpoint(config.bind)) {
    throw InvalidArgument(
        "refusing to bind " + config.bind +
        " without CURVE: anyone who can reach it could use the server. Turn on CURVE with "
        "--curve-secret-key FILE --allow-keys FILE (keys from `demogym keygen --out PREFIX`), "
        "bind a loopback address such as tcp://127.0.0.1:5555, or pass --insecure to serve "
        "it unauthenticated anyway");
  }
}

CurveAuth::~CurveAuth() { Join(); }

void CurveAuth::LoadKeys(const std::string& secret_key_file, const std::string& allow_keys_file) {
  // keys first, for clear errors before any socket or thread
  if (!CurveAvailable()) {
    throw FailedPrecondition("this libzmq has no CURVE support (it needs libsodium)");
  }
  std::string secret = ReadCurveKeyFile(secret_key_file, "server secret key (--curve-secret-key)");
  std::set<std::string> allowed = ReadAllowList(allow_keys_file);
  public_key_ = CurvePublicKey(secret);
  secret_key_ = std::move(secret);
  allowed_keys_ = std::move(allowed);
  allow_keys_file_ = allow_keys_file;
}

void CurveAuth::Attach(zmq::socket_t* router) {
  // the ZAP handler, then CURVE on the ROUTER
  auto zap = std::make_unique<zmq::socket_t>(*context_, zmq::socket_type::rep);
  zap->set(zmq::sockopt::linger, 0);
  try {
    zap->bind("inproc://zeromq.zap.01");
  } catch (const zmq::error_t& e) {
    throw FailedPrecondition(std::string("cannot bind the ZAP handler: ") + e.what());
  }
  zap_thread_ = std::thread(&CurveAuth::ZapLoop, this, std::move(zap));
  router->set(zmq::sockopt::curve_server, true);
  router->set(zmq::sockopt::curve_secretkey, secret_key_);
  router->set(zmq::sockopt::zap_domain, "demogym");

  log_("CURVE on: server public key " + public_key_ + ", " + std::to_string(allowed_keys_.size()) +
       " allowed client key(s) from " + allow_keys_file_);
}

void CurveAuth::Join() {
  if (zap_thread_.joinable()) zap_thread_.join();
}

void CurveAuth::ZapLoop(std::unique_ptr<zmq::socket_t> socket) {
  // ZAP 1.0 (RFC 27): version, request id, domain, address, routing id,
  // mechanism, credentials -> version, request id, status, text, user, metadata
  std::vector<zmq::message_t> frames;
  for (;;) {
    frames.clear();
    try {
      if (!zmq::recv_multipart(*socket, std::back_inserter(frames))) continue;
    } catch (const zmq::error_t& e) {
      if (e.num() == EINTR) continue;
      if (e.num() != ETERM) log_(std::string("ZAP handler stops: ") + e.what());
      break;
    }
    std::string status = "400";
    std::string text = "not allowed";
    std::string user;
    const std::string address = frames.size() > 3 ? FrameText(frames[3]) : "?";
    const std::string mechanism = frames.size() > 5 ? FrameText(frames[5]) : "?";
    if (frames.size() >= 7 && FrameText(frames[0]) == "1.0" && mechanism == "CURVE" &&
        frames[6].size() == 32) {
      char key[41] = {};
      zmq_z85_encode(key, static_cast<const uint8_t*>(frames[6].data()), 32);
      if (allowed_keys_.count(key) > 0) {
        // the key is the User-Id of every message of the connection: the
        // front end's owner key (docs/design.md §11.8)
        status = "200";
        text = "OK";
        user = key;
      } else {
        log_("refused a CURVE client from " + address + ": its public key " + key +
             " is not on the allow list (--allow-keys " + allow_keys_file_ + ")");
      }
    } else {
      log_("refused a client from " + address + ": mechanism " + mechanism +
           " (this server only admits CURVE clients with an allowed key)");
    }
    try {
      const std::string request_id = frames.size() > 1 ? FrameText(frames[1]) : "";
      std::vector<zmq::const_buffer> reply = {zmq::str_buffer("1.0"), zmq::buffer(request_id),
                                              zmq::buffer(status),    zmq::buffer(text),
                                              zmq::buffer(user),      zmq::const_buffer()};
      zmq::send_multipart(*socket, reply);
    } catch (const zmq::error_t& e) {
      if (e.num() == ETERM) break;
      log_(std::string("ZAP handler could not answer: ") + e.what());
    }
  }
  socket.reset();
}

}  // namespace server_internal
}  // namespace demogym
