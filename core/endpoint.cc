#include "core/endpoint.h"

#include <arpa/inet.h>
#include <net/if.h>
#include <netdb.h>
#include <sys/socket.h>

#include "core/status.h"

namespace demogym {
namespace {

bool IsIpAddress(const std::string& host) {
  unsigned char address[sizeof(struct in6_addr)];
  return inet_pton(AF_INET, host.c_str(), address) == 1 ||
         inet_pton(AF_INET6, host.c_str(), address) == 1;
}

bool IsPort(const std::string& port, bool wildcard) {
  if (wildcard && port == "*") return true;
  if (port.empty() || port.size() > 5) return false;
  for (char c : port) {
    if (c < '0' || c > '9') return false;
  }
  const int value = std::stoi(port);
  return value <= 65535 && (wildcard || value > 0);
}

// "" when `host` resolves, else getaddrinfo's reason
std::string ResolveError(const std::string& host) {
  struct addrinfo hints = {};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  struct addrinfo* found = nullptr;
  const int error = getaddrinfo(host.c_str(), nullptr, &hints, &found);
  if (found != nullptr) freeaddrinfo(found);
  return error == 0 ? std::string() : gai_strerror(error);
}

}  // namespace

Endpoint CheckEndpoint(const std::string& text, EndpointUse use, const std::string& flag) {
  const bool bind = use == EndpointUse::kBind;
  const std::string quoted = flag + " '" + text + "'";
  const std::string example = bind ? "tcp://127.0.0.1:5555" : "tcp://HOST:5555";
  const size_t scheme_end = text.find("://");
  if (scheme_end == std::string::npos) {
    // "HOST:PORT" wants tcp:// in front; a bare host also a port
    const std::string fixed = text.empty()                          ? example
                              : text.find(':') == std::string::npos ? "tcp://" + text + ":5555"
                                                                    : "tcp://" + text;
    throw InvalidArgument(quoted + " has no transport: use " + fixed);
  }
  Endpoint e;
  e.transport = text.substr(0, scheme_end);
  const std::string rest = text.substr(scheme_end + 3);
  if (e.transport == "ipc" || e.transport == "inproc") {
    if (rest.empty()) {
      throw InvalidArgument(quoted + " names no " + (e.transport == "ipc" ? "path" : "name") +
                            ": use e.g. " + e.transport + "://" +
                            (e.transport == "ipc" ? "/tmp/demogym.sock" : "demogym"));
    }
    e.host = rest;
    return e;
  }
  if (e.transport != "tcp") {
    throw InvalidArgument(quoted + ": '" + e.transport +
                          "' is not a transport demogym uses: use tcp://HOST:PORT (e.g. " +
                          example + "), or ipc://PATH on this machine");
  }
  // tcp://HOST:PORT; a connect may name a source address first ("SRC;HOST:PORT")
  std::string address = rest;
  if (!bind && address.find(';') != std::string::npos)
    address = address.substr(address.rfind(';') + 1);
  const size_t colon = address.rfind(':');
  if (colon == std::string::npos || address.back() == ']') {
    throw InvalidArgument(quoted + " has no port: use e.g. tcp://" +
                          (address.empty() ? "HOST" : address) + ":5555");
  }
  e.host = address.substr(0, colon);
  e.port = address.substr(colon + 1);
  if (e.host.size() >= 2 && e.host.front() == '[' && e.host.back() == ']') {
    e.host = e.host.substr(1, e.host.size() - 2);
  }
  if (e.host.empty()) {
    throw InvalidArgument(quoted + " has no host: use e.g. " +
                          (bind ? "tcp://127.0.0.1:" : "tcp://HOST:") +
                          (e.port.empty() ? "5555" : e.port));
  }
  if (!IsPort(e.port, bind)) {
    throw InvalidArgument(quoted + ": the port '" + e.port + "' is not " +
                          (bind ? "a number from 0 to 65535 or *" : "a number from 1 to 65535") +
                          " (e.g. tcp://" + address.substr(0, colon) + ":5555)");
  }
  if (bind) {
    // ZeroMQ binds to "*", an IP address or an interface name; it does not
    // look host names up (docs/design.md §2)
    if (e.host == "*" || IsIpAddress(e.host) || if_nametoindex(e.host.c_str()) != 0) return e;
    throw InvalidArgument(
        quoted + ": ZeroMQ binds to an interface or IP address, not a host name ('" + e.host +
        "' is neither an IP address nor an interface here): use an IP "
        "address such as tcp://127.0.0.1:" +
        e.port + " (this machine only), or tcp://0.0.0.0:" + e.port +
        " for every interface (which needs CURVE or --insecure)");
  }
  if (e.host == "*") {
    throw InvalidArgument(quoted +
                          ": '*' (every interface) is for binding; connect to the "
                          "server's host, e.g. tcp://127.0.0.1:" +
                          e.port);
  }
  if (!IsIpAddress(e.host)) {
    const std::string error = ResolveError(e.host);
    if (!error.empty()) {
      throw InvalidArgument(quoted + ": the host '" + e.host + "' does not resolve (" + error +
                            "): check its spelling, or use the server's IP address instead");
    }
  }
  return e;
}

}  // namespace demogym
