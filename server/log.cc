#include "server/log.h"

#include <google/protobuf/stubs/logging.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <sstream>

#include "server/request_in_progress.h"

namespace demogym {
namespace server_internal {
namespace {

// UTC wall clock with milliseconds, e.g. "2024-05-01T12:00:00.123Z"
std::string Timestamp() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  const auto ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buffer[40];
  const size_t n = std::strftime(buffer, sizeof(buffer), "%Y-%m-%dT%H:%M:%S", &tm);
  std::snprintf(buffer + n, sizeof(buffer) - n, ".%03dZ", static_cast<int>(ms));
  return buffer;
}

// whether protobuf's lines are written (InstallProtobufLogHandler)
std::atomic<bool> protobuf_log_enabled{true};

// protobuf's message on one line: newlines and tabs become spaces, trailing
// blanks go
std::string OneLine(const std::string& message) {
  std::string line = message;
  for (char& c : line) {
    if (c == '\n' || c == '\r' || c == '\t') c = ' ';
  }
  while (!line.empty() && line.back() == ' ') line.pop_back();
  return line;
}

void ForwardProtobufLog(google::protobuf::LogLevel level, const char*, int,
                        const std::string& message) {
  // "String field 'demogym.v1.Make.env_id' contains invalid UTF-8 data when
  // parsing a protocol buffer. ...": the decode error reply speaks for it
  if (message.find("invalid UTF-8") != std::string::npos &&
      message.find("when parsing") != std::string::npos) {
    return;
  }
  static const char* const kLevels[] = {"INFO", "WARNING", "ERROR", "FATAL"};
  const int index = static_cast<int>(level);
  const char* name = index >= 0 && index < 4 ? kLevels[index] : "LOG";
  Logger(protobuf_log_enabled.load())(std::string("protobuf ") + name + ": " + OneLine(message));
}

}  // namespace

void InstallProtobufLogHandler(Logger log) {
  // set once: protobuf's handler pointer is not safe to change while a
  // server on another thread may log
  protobuf_log_enabled = log.enabled();
  static const bool installed = [] {
    google::protobuf::SetLogHandler(&ForwardProtobufLog);
    return true;
  }();
  (void)installed;
}

void Logger::operator()(const std::string& line) const {
  if (!enabled_) return;
  const std::string text = Timestamp() + " demogym-server: " + line + "\n";
  std::fwrite(text.data(), 1, text.size(), stderr);
}

std::string Hex(const std::string& bytes) {
  static const char kDigits[] = "0123456789abcdef";
  std::string out;
  out.reserve(2 * bytes.size());
  for (unsigned char c : bytes) {
    out.push_back(kDigits[c >> 4]);
    out.push_back(kDigits[c & 15]);
  }
  return out;
}

std::string ClientName(bool curve, const std::string& key) {
  const std::string route = RouteOf(curve, key);
  if (!curve) return "client " + Hex(route);
  return "client " + Hex(route) + " key " + key.substr(0, key.size() - route.size() - 1);
}

std::string FormatNumber(double x) {
  std::ostringstream out;
  out << x;
  return out.str();
}

const char* BodyName(v1::Request::BodyCase body) {
  switch (body) {
    case v1::Request::kPing:
      return "Ping";
    case v1::Request::kListEnvs:
      return "ListEnvs";
    case v1::Request::kMake:
      return "Make";
    case v1::Request::kReset:
      return "Reset";
    case v1::Request::kStep:
      return "Step";
    case v1::Request::kClose:
      return "Close";
    case v1::Request::kDemonstrate:
      return "Demonstrate";
    case v1::Request::kEvaluate:
      return "Evaluate";
    case v1::Request::BODY_NOT_SET:
      return "(no body)";
    default:
      break;
  }
  return "(unsupported body)";
}

}  // namespace server_internal
}  // namespace demogym
