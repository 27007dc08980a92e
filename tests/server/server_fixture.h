// What the server tests share: a raw client speaking demogym.v1 over a
// DEALER/REQ socket, request builders and a fixture that runs a Server on
// tcp://127.0.0.1:* (docs/design.md §2, §11).
#ifndef DEMOGYM_TESTS_SERVER_SERVER_FIXTURE_H_
#define DEMOGYM_TESTS_SERVER_SERVER_FIXTURE_H_

#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>
#include <zmq.hpp>

#include "proto/demogym.pb.h"
#include "server/server.h"

namespace demogym {
namespace server_test {

using std::chrono::milliseconds;

constexpr char kEnv[] = "CartPoleSwingUp-v0";
constexpr milliseconds kTimeout(5000);

std::vector<double> ToVector(const google::protobuf::RepeatedField<double>& field);

// A raw client: sends one Request per frame and waits for the Reply.
class TestClient {
 public:
  // Socket options beyond the defaults.
  struct Options {
    std::string routing_id;  // ZMQ_ROUTING_ID (empty: the ROUTER picks one)
    // CURVE (Z85) when curve_server_key is set
    std::string curve_server_key, curve_public_key, curve_secret_key;
  };
  TestClient(zmq::context_t* context, const std::string& endpoint,
             zmq::socket_type type = zmq::socket_type::dealer, const Options& options = {});

  void SendFrames(const std::vector<std::string>& frames);
  // gives a request without one the next request_id
  void Send(v1::Request request);
  // the next reply, or nothing after `timeout`
  std::optional<v1::Reply> Receive(milliseconds timeout = kTimeout);
  // sends and waits; a missing reply fails the test (and never hangs it)
  v1::Reply Call(v1::Request request);

 private:
  zmq::socket_t socket_;
  uint64_t next_id_ = 1;
};

// requests
v1::Request Ping();
v1::Request ListEnvs();
v1::Request Make(const std::string& env_id, uint32_t num_envs, uint64_t seed,
                 std::vector<std::pair<std::string, double>> options = {});
v1::Request Reset(uint64_t handle, std::vector<uint64_t> seeds = {},
                  std::vector<std::vector<double>> states = {});
v1::Request Step(uint64_t handle, const std::vector<double>& actions);
v1::Request Close(uint64_t handle);

class ServerTest : public ::testing::Test {
 protected:
  // A quiet server on tcp://127.0.0.1:* with 2 threads unless config says.
  void StartServer(ServerConfig config = ServerConfig());
  // A client of the server (started with the defaults if it is not yet).
  std::unique_ptr<TestClient> Connect(zmq::socket_type type = zmq::socket_type::dealer);
  // StartServer(config), then Connect().
  std::unique_ptr<TestClient> StartAndConnect(ServerConfig config);

  static void ExpectOk(const v1::Reply& reply);
  static void ExpectError(const v1::Reply& reply, v1::Error::Code code,
                          const std::string& fragment = "");
  // the server still answers
  static void ExpectServing(TestClient* client);

  uint64_t MakeHandle(TestClient* client, uint32_t num_envs, uint64_t seed,
                      std::vector<std::pair<std::string, double>> options = {});
  // MakeHandle, then a Reset (no seeds) that must succeed.
  uint64_t MakeResetHandle(TestClient* client, uint32_t num_envs, uint64_t seed,
                           std::vector<std::pair<std::string, double>> options = {});

  zmq::context_t context_;
  std::unique_ptr<Server> server_;
};

// Memory in use by this process [bytes]: the resident set size
// (/proc/self/statm), or under AddressSanitizer, whose quarantine keeps freed
// memory resident, the live heap bytes its allocator reports.
double ResidentBytes();

}  // namespace server_test
}  // namespace demogym

#endif  // DEMOGYM_TESTS_SERVER_SERVER_FIXTURE_H_
