#include "tests/server/server_fixture.h"

#include <unistd.h>

#include <cstdio>
#include <iterator>
#include <zmq_addon.hpp>

#include "envs/common/registry.h"

#if defined(__SANITIZE_ADDRESS__)
#define DEMOGYM_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define DEMOGYM_TEST_ASAN 1
#endif
#endif
#ifdef DEMOGYM_TEST_ASAN
// from <sanitizer/allocator_interface.h>, which GCC does not install
extern "C" size_t __sanitizer_get_current_allocated_bytes(void);
#endif

namespace demogym {
namespace server_test {

std::vector<double> ToVector(const google::protobuf::RepeatedField<double>& field) {
  return std::vector<double>(field.begin(), field.end());
}

// ---------------------------------------------------------------- client

TestClient::TestClient(zmq::context_t* context, const std::string& endpoint, zmq::socket_type type,
                       const Options& options)
    : socket_(*context, type) {
  socket_.set(zmq::sockopt::linger, 0);
  if (!options.routing_id.empty()) socket_.set(zmq::sockopt::routing_id, options.routing_id);
  if (!options.curve_server_key.empty()) {
    socket_.set(zmq::sockopt::curve_serverkey, options.curve_server_key);
    socket_.set(zmq::sockopt::curve_publickey, options.curve_public_key);
    socket_.set(zmq::sockopt::curve_secretkey, options.curve_secret_key);
  }
  socket_.connect(endpoint);
}

void TestClient::SendFrames(const std::vector<std::string>& frames) {
  for (size_t i = 0; i < frames.size(); ++i) {
    socket_.send(zmq::buffer(frames[i]),
                 i + 1 < frames.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
  }
}

void TestClient::Send(v1::Request request) {
  if (request.request_id() == 0) request.set_request_id(next_id_++);
  SendFrames({request.SerializeAsString()});
}

std::optional<v1::Reply> TestClient::Receive(milliseconds timeout) {
  std::vector<zmq::pollitem_t> items = {{socket_.handle(), 0, ZMQ_POLLIN, 0}};
  if (zmq::poll(items, timeout) == 0) return std::nullopt;
  std::vector<zmq::message_t> frames;
  if (!zmq::recv_multipart(socket_, std::back_inserter(frames))) return std::nullopt;
  EXPECT_EQ(frames.size(), 1u) << "a reply is one frame";
  v1::Reply reply;
  EXPECT_TRUE(reply.ParseFromArray(frames.back().data(), frames.back().size()));
  return reply;
}

v1::Reply TestClient::Call(v1::Request request) {
  if (request.request_id() == 0) request.set_request_id(next_id_++);
  const uint64_t id = request.request_id();
  Send(request);
  std::optional<v1::Reply> reply = Receive();
  if (!reply) {
    ADD_FAILURE() << "no reply within " << kTimeout.count() << " ms";
    v1::Reply timeout;
    timeout.mutable_error()->set_code(v1::Error::INTERNAL);
    timeout.mutable_error()->set_message("test: no reply");
    return timeout;
  }
  EXPECT_EQ(reply->request_id(), id);
  return *reply;
}

// ---------------------------------------------------------------- requests

v1::Request Ping() {
  v1::Request r;
  r.mutable_ping();
  return r;
}

v1::Request ListEnvs() {
  v1::Request r;
  r.mutable_list_envs();
  return r;
}

v1::Request Make(const std::string& env_id, uint32_t num_envs, uint64_t seed,
                 std::vector<std::pair<std::string, double>> options) {
  v1::Request r;
  v1::Make* make = r.mutable_make();
  make->set_env_id(env_id);
  make->set_num_envs(num_envs);
  make->set_seed(seed);
  for (const auto& [name, value] : options) (*make->mutable_options())[name].set_number(value);
  return r;
}

v1::Request Reset(uint64_t handle, std::vector<uint64_t> seeds,
                  std::vector<std::vector<double>> states) {
  v1::Request r;
  v1::Reset* reset = r.mutable_reset();
  reset->set_handle(handle);
  for (uint64_t seed : seeds) reset->add_seeds(seed);
  for (const auto& state : states) {
    v1::State* s = reset->add_initial_states();
    for (double v : state) s->add_values(v);
  }
  return r;
}

v1::Request Step(uint64_t handle, const std::vector<double>& actions) {
  v1::Request r;
  r.mutable_step()->set_handle(handle);
  for (double a : actions) r.mutable_step()->add_actions(a);
  return r;
}

v1::Request Close(uint64_t handle) {
  v1::Request r;
  r.mutable_close()->set_handle(handle);
  return r;
}

// ---------------------------------------------------------------- fixture

void ServerTest::StartServer(ServerConfig config) {
  config.bind = "tcp://127.0.0.1:*";
  config.log = false;
  if (config.threads == 0) config.threads = 2;
  server_ = std::make_unique<Server>(config, BuiltinEnvs());
  server_->Start();
}

std::unique_ptr<TestClient> ServerTest::Connect(zmq::socket_type type) {
  if (server_ == nullptr) StartServer();
  return std::make_unique<TestClient>(&context_, server_->endpoint(), type);
}

std::unique_ptr<TestClient> ServerTest::StartAndConnect(ServerConfig config) {
  StartServer(std::move(config));
  return Connect();
}

void ServerTest::ExpectOk(const v1::Reply& reply) {
  EXPECT_EQ(reply.error().code(), v1::Error::OK) << reply.error().message();
}

void ServerTest::ExpectError(const v1::Reply& reply, v1::Error::Code code,
                             const std::string& fragment) {
  EXPECT_EQ(reply.error().code(), code)
      << v1::Error::Code_Name(reply.error().code()) << ": " << reply.error().message();
  EXPECT_FALSE(reply.error().message().empty());
  EXPECT_EQ(reply.body_case(), v1::Reply::BODY_NOT_SET);
  if (!fragment.empty()) {
    EXPECT_NE(reply.error().message().find(fragment), std::string::npos)
        << "'" << fragment << "' not in: " << reply.error().message();
  }
}

void ServerTest::ExpectServing(TestClient* client) {
  const v1::Reply reply = client->Call(Ping());
  ExpectOk(reply);
  EXPECT_TRUE(reply.has_pong());
}

uint64_t ServerTest::MakeHandle(TestClient* client, uint32_t num_envs, uint64_t seed,
                                std::vector<std::pair<std::string, double>> options) {
  const v1::Reply reply = client->Call(Make(kEnv, num_envs, seed, std::move(options)));
  ExpectOk(reply);
  EXPECT_NE(reply.make().handle(), 0u);
  return reply.make().handle();
}

uint64_t ServerTest::MakeResetHandle(TestClient* client, uint32_t num_envs, uint64_t seed,
                                     std::vector<std::pair<std::string, double>> options) {
  const uint64_t handle = MakeHandle(client, num_envs, seed, std::move(options));
  ExpectOk(client->Call(Reset(handle)));
  return handle;
}

double ResidentBytes() {
#ifdef DEMOGYM_TEST_ASAN
  return static_cast<double>(__sanitizer_get_current_allocated_bytes());
#else
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (f == nullptr) return 0.0;
  long pages_total = 0;
  long pages_resident = 0;
  const int n = std::fscanf(f, "%ld %ld", &pages_total, &pages_resident);
  std::fclose(f);
  return n == 2 ? static_cast<double>(pages_resident) * sysconf(_SC_PAGESIZE) : 0.0;
#endif
}

}  // namespace server_test
}  // namespace demogym
