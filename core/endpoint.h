// ZeroMQ endpoints as the server binds them (--bind) and the clients connect
// to them (--endpoint, Client(...)), checked before ZeroMQ sees them
// (docs/design.md §2), so that a mistake gets a message naming it and the
// fix rather than ZeroMQ's errno text ("Invalid argument", "No such device")
// or, for a host that does not resolve, a timeout much later.
#ifndef DEMOGYM_CORE_ENDPOINT_H_
#define DEMOGYM_CORE_ENDPOINT_H_

#include <string>

namespace demogym {

enum class EndpointUse { kBind, kConnect };

struct Endpoint {
  std::string transport;  // "tcp", "ipc" or "inproc"
  std::string host;       // tcp: the host (IPv6 without its brackets); else the path or name
  std::string port;       // tcp: digits, or "*" (bind only); else empty
};

// Parses and checks one endpoint "tcp://HOST:PORT", "ipc://PATH" or
// "inproc://NAME". Throws InvalidArgument naming `text` and the fix for: no
// transport ("127.0.0.1:5602": use tcp://127.0.0.1:5602), another transport,
// a missing or bad port; to bind, a host that is neither an IP address, "*"
// nor an interface of this machine (ZeroMQ does not look names up to bind:
// use an IP address such as tcp://127.0.0.1:PORT); to connect, "*" or a host
// name that does not resolve (getaddrinfo; an IP address is not looked up).
// `flag` names where the endpoint came from in the message ("--bind",
// "endpoint").
Endpoint CheckEndpoint(const std::string& text, EndpointUse use, const std::string& flag);

}  // namespace demogym

#endif  // DEMOGYM_CORE_ENDPOINT_H_
