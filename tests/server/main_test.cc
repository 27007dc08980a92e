// demogym-server as a real process: flags, serving, and a clean exit on
// SIGINT/SIGTERM.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <string>
#include <thread>
#include <zmq.hpp>

#include "proto/demogym.pb.h"

namespace demogym {
namespace {

struct Process {
  pid_t pid = -1;
  int stderr_fd = -1;
};

Process Spawn(const std::vector<std::string>& args) {
  int pipe_fds[2];
  EXPECT_EQ(pipe(pipe_fds), 0);
  Process p;
  p.pid = fork();
  if (p.pid == 0) {
    dup2(pipe_fds[1], 2);
    close(pipe_fds[0]);
    std::vector<char*> argv = {const_cast<char*>(DEMOGYM_SERVER_PATH)};
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(DEMOGYM_SERVER_PATH, argv.data());
    _exit(127);
  }
  close(pipe_fds[1]);
  p.stderr_fd = pipe_fds[0];
  return p;
}

// reads stderr until `marker` shows up (or 10 s pass); returns what was read
std::string ReadUntil(int fd, const std::string& marker) {
  std::string text;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  fcntl(fd, F_SETFL, O_NONBLOCK);
  while (text.find(marker) == std::string::npos && std::chrono::steady_clock::now() < deadline) {
    char buffer[512];
    const ssize_t n = read(fd, buffer, sizeof(buffer));
    if (n > 0) {
      text.append(buffer, n);
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  return text;
}

int WaitExit(pid_t pid) {
  int status = 0;
  for (int i = 0; i < 1000; ++i) {
    if (waitpid(pid, &status, WNOHANG) == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  return -2;  // did not stop within 10 s
}

TEST(ServerMainTest, ServesThenStopsCleanlyOnSignals) {
  for (int sig : {SIGTERM, SIGINT}) {
    Process p = Spawn({"--bind", "tcp://127.0.0.1:*", "--threads", "2"});
    const std::string log = ReadUntil(p.stderr_fd, "\n");
    const size_t at = log.find("listening on ");
    ASSERT_NE(at, std::string::npos) << log;
    const std::string endpoint = log.substr(at + 13, log.find('\n', at) - at - 13);

    // a real client gets a Pong
    zmq::context_t context;
    zmq::socket_t socket(context, zmq::socket_type::dealer);
    socket.set(zmq::sockopt::linger, 0);
    socket.connect(endpoint);
    v1::Request ping;
    ping.set_request_id(9);
    ping.mutable_ping();
    socket.send(zmq::buffer(ping.SerializeAsString()), zmq::send_flags::none);
    std::vector<zmq::pollitem_t> items = {{socket.handle(), 0, ZMQ_POLLIN, 0}};
    ASSERT_EQ(zmq::poll(items, std::chrono::milliseconds(5000)), 1);
    zmq::message_t frame;
    ASSERT_TRUE(socket.recv(frame));
    v1::Reply reply;
    ASSERT_TRUE(reply.ParseFromArray(frame.data(), frame.size()));
    EXPECT_EQ(reply.request_id(), 9u);
    EXPECT_EQ(reply.pong().protocol_version(), 1u);
    // the new client was logged
    EXPECT_NE(ReadUntil(p.stderr_fd, "new client").find("new client"), std::string::npos);

    kill(p.pid, sig);
    EXPECT_EQ(WaitExit(p.pid), 0) << "signal " << sig;
    close(p.stderr_fd);
  }
}

TEST(ServerMainTest, BadFlagsExit2) {
  for (const std::vector<std::string>& args : std::vector<std::vector<std::string>>{
           {"--no-such-flag"}, {"--threads", "many"}, {"--max-batch"}, {"--bind", "nonsense"}}) {
    Process p = Spawn(args);
    const int code = WaitExit(p.pid);
    EXPECT_EQ(code, 2) << args[0];
    close(p.stderr_fd);
  }
}

TEST(ServerMainTest, RemoteBindWithoutCurveIsRefused) {
  for (const std::string bind : {"tcp://0.0.0.0:0", "tcp://*:0"}) {
    Process p = Spawn({"--bind", bind});
    const int code = WaitExit(p.pid);
    const std::string log = ReadUntil(p.stderr_fd, "--insecure");
    EXPECT_EQ(code, 2) << bind;
    EXPECT_NE(log.find("refusing to bind " + bind + " without CURVE"), std::string::npos) << log;
    EXPECT_NE(log.find("--curve-secret-key"), std::string::npos) << log;
    close(p.stderr_fd);
  }
}

// The endpoint's form is checked before the bind policy: a missing
// transport or a host name gets its own message, not a CURVE refusal or
// ZeroMQ's "No such device".
TEST(ServerMainTest, MalformedBindSaysWhatIsWrong) {
  struct Case {
    std::string bind, message;
  };
  for (const Case& c : std::vector<Case>{
           {"127.0.0.1:5602", "--bind '127.0.0.1:5602' has no transport: use tcp://127.0.0.1:5602"},
           {"tcp://localhost:5603",
            "--bind 'tcp://localhost:5603': ZeroMQ binds to an interface or IP address, not a "
            "host name"},
           {"tcp://127.0.0.1", "--bind 'tcp://127.0.0.1' has no port"},
           {"udp://127.0.0.1:5604",
            "--bind 'udp://127.0.0.1:5604': 'udp' is not a transport demogym uses"}}) {
    Process p = Spawn({"--bind", c.bind});
    const int code = WaitExit(p.pid);
    const std::string log = ReadUntil(p.stderr_fd, "\n");
    EXPECT_EQ(code, 2) << c.bind;
    EXPECT_NE(log.find("demogym-server: " + c.message), std::string::npos) << log;
    EXPECT_EQ(log.find("refusing to bind"), std::string::npos) << log;
    EXPECT_EQ(log.find("No such device"), std::string::npos) << log;
    if (c.bind == "tcp://localhost:5603") {
      EXPECT_NE(log.find("use an IP address such as tcp://127.0.0.1:5603"), std::string::npos)
          << log;
    }
    close(p.stderr_fd);
  }
  // an interface name binds (ZeroMQ's own form), an IP address too
  Process p = Spawn({"--bind", "tcp://lo:0"});
  const std::string log = ReadUntil(p.stderr_fd, "\n");
  EXPECT_NE(log.find("listening on tcp://127.0.0.1:"), std::string::npos) << log;
  kill(p.pid, SIGTERM);
  EXPECT_EQ(WaitExit(p.pid), 0);
  close(p.stderr_fd);
}

}  // namespace
}  // namespace demogym
