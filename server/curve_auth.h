// Who may talk to the server (docs/design.md §2 remote mode, §11): the bind
// policy (a non-loopback endpoint needs CURVE or --insecure) and CurveZMQ
// with a ZAP handler on a thread of its own that admits only the client
// public keys of the allow list and names each admitted connection's user by
// its public key (Z85). Refused keys and mechanisms are logged here, failed
// handshakes by the ROUTER's socket monitor (server/connections.h).
#ifndef DEMOGYM_SERVER_CURVE_AUTH_H_
#define DEMOGYM_SERVER_CURVE_AUTH_H_

#include <cstddef>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <zmq.hpp>

#include "server/config.h"
#include "server/log.h"

namespace demogym {
namespace server_internal {

// True for endpoints only this machine can reach: ipc://, inproc:// and tcp://
// on a loopback address (127.x.x.x, localhost, ::1, the "lo" interface).
bool IsLoopbackEndpoint(const std::string& endpoint);

// Throws InvalidArgument unless config.bind is an endpoint ZeroMQ can bind
// (core/endpoint.h: a transport, an IP address, "*" or an interface, a
// port), `config` names both key files or neither, and binds a loopback
// endpoint when it names neither (unless insecure).
void CheckBindPolicy(const ServerConfig& config);

// CURVE on one ROUTER socket. Use: LoadKeys, then Attach before the ROUTER
// binds; the owner shuts the context down before Join.
class CurveAuth {
 public:
  CurveAuth(zmq::context_t* context, Logger log) : context_(context), log_(log) {}
  ~CurveAuth();  // joins the ZAP thread: the context must be shut down first
  CurveAuth(const CurveAuth&) = delete;
  CurveAuth& operator=(const CurveAuth&) = delete;

  // Reads the server's secret key and the allow list. Throws
  // FailedPrecondition without CURVE in libzmq, InvalidArgument for an
  // unreadable or malformed file.
  void LoadKeys(const std::string& secret_key_file, const std::string& allow_keys_file);
  // Starts the ZAP handler (bound before the ROUTER accepts its first
  // connection) and turns `router` into a CURVE server.
  void Attach(zmq::socket_t* router);
  // The server's public key (Z85), after LoadKeys.
  const std::string& public_key() const { return public_key_; }
  std::size_t allowed_keys() const { return allowed_keys_.size(); }
  // Joins the ZAP thread (it ends with ETERM).
  void Join();

 private:
  void ZapLoop(std::unique_ptr<zmq::socket_t> socket);

  zmq::context_t* context_;
  const Logger log_;
  std::string secret_key_;
  std::string public_key_;
  std::string allow_keys_file_;
  std::set<std::string> allowed_keys_;  // read by the ZAP thread only once it runs
  std::thread zap_thread_;
};

}  // namespace server_internal
}  // namespace demogym

#endif  // DEMOGYM_SERVER_CURVE_AUTH_H_
