// CheckEndpoint (core/endpoint.h): each mistake's message and what passes.
#include "core/endpoint.h"

#include <gtest/gtest.h>

#include <string>

#include "core/status.h"

namespace demogym {
namespace {

std::string Refusal(const std::string& text, EndpointUse use) {
  try {
    CheckEndpoint(text, use, use == EndpointUse::kBind ? "--bind" : "endpoint");
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    return e.what();
  }
  ADD_FAILURE() << text << " was accepted";
  return "";
}

TEST(EndpointTest, BindRefusalsNameTheFix) {
  const EndpointUse bind = EndpointUse::kBind;
  EXPECT_EQ(Refusal("127.0.0.1:5602", bind),
            "--bind '127.0.0.1:5602' has no transport: use tcp://127.0.0.1:5602");
  EXPECT_EQ(Refusal("somehost", bind),
            "--bind 'somehost' has no transport: use tcp://somehost:5555");
  const std::string name = Refusal("tcp://localhost:5603", bind);
  EXPECT_NE(name.find("ZeroMQ binds to an interface or IP address, not a host name"),
            std::string::npos)
      << name;
  EXPECT_NE(name.find("use an IP address such as tcp://127.0.0.1:5603"), std::string::npos) << name;
  EXPECT_NE(Refusal("tcp://127.0.0.1", bind).find("has no port: use e.g. tcp://127.0.0.1:5555"),
            std::string::npos);
  EXPECT_NE(Refusal("tcp://:5555", bind).find("has no host"), std::string::npos);
  EXPECT_NE(Refusal("tcp://127.0.0.1:70000", bind).find("the port '70000'"), std::string::npos);
  EXPECT_NE(Refusal("tcp://127.0.0.1:http", bind).find("the port 'http'"), std::string::npos);
  EXPECT_NE(Refusal("udp://127.0.0.1:5555", bind).find("'udp' is not a transport"),
            std::string::npos);
  EXPECT_NE(Refusal("ipc://", bind).find("names no path"), std::string::npos);
}

TEST(EndpointTest, BindAcceptsAddressesWildcardsAndInterfaces) {
  for (const char* text :
       {"tcp://127.0.0.1:5555", "tcp://0.0.0.0:0", "tcp://*:5555", "tcp://127.0.0.1:*",
        "tcp://[::1]:5555", "tcp://lo:5555", "ipc:///tmp/demogym.sock", "inproc://demogym"}) {
    EXPECT_NO_THROW(CheckEndpoint(text, EndpointUse::kBind, "--bind")) << text;
  }
  const Endpoint e = CheckEndpoint("tcp://[::1]:5555", EndpointUse::kBind, "--bind");
  EXPECT_EQ(e.transport, "tcp");
  EXPECT_EQ(e.host, "::1");
  EXPECT_EQ(e.port, "5555");
}

TEST(EndpointTest, ConnectRefusalsNameTheFix) {
  const EndpointUse connect = EndpointUse::kConnect;
  const std::string unresolved = Refusal("tcp://no-such-host.invalid:5555", connect);
  EXPECT_EQ(unresolved.rfind("endpoint 'tcp://no-such-host.invalid:5555': the host "
                             "'no-such-host.invalid' does not resolve (",
                             0),
            0u)
      << unresolved;
  EXPECT_NE(unresolved.find("use the server's IP address"), std::string::npos) << unresolved;
  EXPECT_EQ(Refusal("127.0.0.1:5602", connect),
            "endpoint '127.0.0.1:5602' has no transport: use tcp://127.0.0.1:5602");
  EXPECT_NE(Refusal("tcp://*:5555", connect).find("is for binding"), std::string::npos);
  EXPECT_NE(Refusal("tcp://127.0.0.1:*", connect).find("the port '*'"), std::string::npos);
  EXPECT_NE(Refusal("tcp://127.0.0.1:0", connect).find("from 1 to 65535"), std::string::npos);
}

TEST(EndpointTest, ConnectAcceptsAddressesAndNamesThatResolve) {
  for (const char* text : {"tcp://127.0.0.1:5555", "tcp://localhost:5555", "tcp://[::1]:1",
                           "tcp://127.0.0.1:0;127.0.0.1:5555", "ipc:///tmp/demogym.sock"}) {
    EXPECT_NO_THROW(CheckEndpoint(text, EndpointUse::kConnect, "endpoint")) << text;
  }
}

}  // namespace
}  // namespace demogym
