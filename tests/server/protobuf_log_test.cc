// protobuf's own log messages go through the server's log as one line each;
// a request with invalid UTF-8 in a string field is answered INVALID_ARGUMENT
// and leaves exactly one line on stderr, the server's (server/log.h).
#include <google/protobuf/stubs/logging.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "envs/common/registry.h"
#include "proto/demogym.pb.h"
#include "server/server.h"

namespace demogym {
namespace {

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  size_t begin = 0;
  for (size_t end; (end = text.find('\n', begin)) != std::string::npos; begin = end + 1) {
    lines.push_back(text.substr(begin, end - begin));
  }
  if (begin < text.size()) lines.push_back(text.substr(begin));
  return lines;
}

TEST(ProtobufLogTest, InvalidUtf8InAStringFieldGivesOneLogLineAndInvalidArgument) {
  ServerConfig config;
  config.log = true;
  Server server(config, BuiltinEnvs());
  server.StartDirect();
  v1::Request ping;
  ping.set_request_id(1);
  ping.mutable_ping();
  server.HandleDirect("utf8-client", ping.SerializeAsString());  // logs "new client"

  // Request{request_id: 7, make: Make{env_id: "\xff\xfe"}} written by hand:
  // protobuf would not serialize invalid UTF-8 in a string field cleanly
  const std::string frame("\x08\x07\x62\x04\x0a\x02\xff\xfe", 8);
  testing::internal::CaptureStderr();
  const std::vector<std::string> replies = server.HandleDirect("utf8-client", frame);
  const std::string err = testing::internal::GetCapturedStderr();

  ASSERT_EQ(replies.size(), 1u);
  v1::Reply reply;
  ASSERT_TRUE(reply.ParseFromString(replies[0]));
  EXPECT_EQ(reply.error().code(), v1::Error::INVALID_ARGUMENT);
  EXPECT_NE(reply.error().message().find("could not decode"), std::string::npos)
      << reply.error().message();
  const std::vector<std::string> lines = Lines(err);
  ASSERT_EQ(lines.size(), 1u) << err;
  EXPECT_NE(lines[0].find("demogym-server: error INVALID_ARGUMENT"), std::string::npos) << err;
  EXPECT_EQ(err.find("libprotobuf"), std::string::npos) << err;
}

TEST(ProtobufLogTest, OtherProtobufMessagesBecomeOneServerLogLine) {
  ServerConfig config;
  config.log = true;
  Server server(config, BuiltinEnvs());
  testing::internal::CaptureStderr();
  GOOGLE_LOG(WARNING) << "first part\nsecond part\n";
  const std::string err = testing::internal::GetCapturedStderr();
  const std::vector<std::string> lines = Lines(err);
  ASSERT_EQ(lines.size(), 1u) << err;
  EXPECT_NE(lines[0].find("demogym-server: protobuf WARNING: first part second part"),
            std::string::npos)
      << err;

  // a server with its log off keeps them off stderr too
  ServerConfig quiet;
  quiet.log = false;
  Server silent(quiet, BuiltinEnvs());
  testing::internal::CaptureStderr();
  GOOGLE_LOG(WARNING) << "not shown";
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
}

}  // namespace
}  // namespace demogym
