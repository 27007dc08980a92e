// Error type shared by environments, server and clients. Codes mirror
// demogym.v1.Error.Code so that a thrown Error maps 1:1 onto a reply.
#ifndef DEMOGYM_CORE_STATUS_H_
#define DEMOGYM_CORE_STATUS_H_

#include <stdexcept>
#include <string>

namespace demogym {

enum class ErrorCode {
  kOk = 0,
  kInvalidArgument = 1,
  kNotFound = 2,
  kResourceExhausted = 3,
  kFailedPrecondition = 4,
  kInternal = 5,
};

// Name as written in the protocol ("INVALID_ARGUMENT", ...).
const char* ErrorCodeName(ErrorCode code);

// An error that names what was wrong and what to do about it.
class Error : public std::runtime_error {
 public:
  Error(ErrorCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
  ErrorCode code() const { return code_; }

 private:
  ErrorCode code_;
};

inline Error InvalidArgument(const std::string& message) {
  return Error(ErrorCode::kInvalidArgument, message);
}
inline Error NotFound(const std::string& message) { return Error(ErrorCode::kNotFound, message); }
inline Error ResourceExhausted(const std::string& message) {
  return Error(ErrorCode::kResourceExhausted, message);
}
inline Error FailedPrecondition(const std::string& message) {
  return Error(ErrorCode::kFailedPrecondition, message);
}
inline Error Internal(const std::string& message) { return Error(ErrorCode::kInternal, message); }

}  // namespace demogym

#endif  // DEMOGYM_CORE_STATUS_H_
