// The server's log lines and the small formatting helpers they use.
#ifndef DEMOGYM_SERVER_LOG_H_
#define DEMOGYM_SERVER_LOG_H_

#include <string>

#include "proto/demogym.pb.h"

namespace demogym {
namespace server_internal {

// Writes "<UTC time with ms> demogym-server: <line>\n" to stderr in one
// write, or nothing when off (ServerConfig::log). A value, safe to copy to
// and call from any thread.
class Logger {
 public:
  explicit Logger(bool enabled = true) : enabled_(enabled) {}
  void operator()(const std::string& line) const;
  bool enabled() const { return enabled_; }

 private:
  bool enabled_;
};

// Routes protobuf's own log messages through `log` as one line each
// ("protobuf ERROR: ..."), instead of protobuf's lines on stderr. The
// complaint about a string field with invalid UTF-8 while parsing is dropped:
// the request fails to decode and the server's own error line and
// INVALID_ARGUMENT reply say so. Process-wide (protobuf keeps one handler):
// the last server made sets whether the lines are written. Installed once.
void InstallProtobufLogHandler(Logger log);

// Lower-case hex of `bytes` (client identities in the log).
std::string Hex(const std::string& bytes);
// "client <routing id hex>" for an OwnerKey (server/request_in_progress.h), with CURVE
// followed by " key <public key>".
std::string ClientName(bool curve, const std::string& key);
// `x` as operator<< prints it ("0.2", "12.5").
std::string FormatNumber(double x);
// "Ping", "Make", ... for a request body; "(no body)", "(unsupported body)".
const char* BodyName(v1::Request::BodyCase body);

}  // namespace server_internal
}  // namespace demogym

#endif  // DEMOGYM_SERVER_LOG_H_
