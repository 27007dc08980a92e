// Step and Reset replies (docs/design.md §2, §2.9) read straight from their
// wire bytes, without the Protobuf runtime, over the rows of
// proto/field_layout.h: the packed arrays (obs, rewards, terminated,
// truncated) as pointers into the bytes, the Infos field by field into
// StepInfo. Bytes in any other valid encoding
// (an error, unpacked repeated fields, a repeated packed field, unknown
// fields, multi-byte lengths past the end) make the readers return false;
// the caller then parses them with the Protobuf runtime, with the same
// result. clients/python/demogym/_reply_reader.py does the same for Python.
#ifndef DEMOGYM_CLIENTS_CPP_STEP_REPLY_READER_H_
#define DEMOGYM_CLIENTS_CPP_STEP_REPLY_READER_H_

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/status.h"
#include "envs/common/env.h"
#include "proto/demogym.pb.h"

namespace demogym {

// A Reply that holds only request_id (field 1) and a Reset (field 13) or
// Step (field 14) body, each at most once: no error, no other field.
struct WireReply {
  uint64_t request_id = 0;
  v1::Reply::BodyCase body = v1::Reply::BODY_NOT_SET;
  const char* begin = nullptr;  // the body's bytes [begin, end)
  const char* end = nullptr;
};

// The packed arrays of a StepReply or ResetReply, pointing into the bytes
// they were read from or into a parsed message: doubles in little-endian
// byte order (maybe unaligned), bools one byte each (true when nonzero).
// A ResetReply has no rewards, terminated, truncated (counts 0).
struct BatchArrays {
  const char* obs = nullptr;
  int num_obs = 0;
  const char* rewards = nullptr;
  int num_rewards = 0;
  const uint8_t* terminated = nullptr;
  int num_terminated = 0;
  const uint8_t* truncated = nullptr;
  int num_truncated = 0;
};

// Reads the top level of a Reply into `*out`; false when it is not a
// WireReply (then parse it with v1::Reply::ParseFromArray). Never throws.
bool ReadWireReply(const char* data, std::size_t size, WireReply* out);

// Reads the StepReply or ResetReply body of `reply`: its packed fields,
// each at most once, in any order, and its Infos, each of known fields in
// any order (the last of a repeated scalar wins, as in Protobuf). Sets
// `*arrays` and `*infos` (one StepInfo per Info, in order); false when the
// body is laid out otherwise, with `*arrays` and `*infos` unspecified.
// An Info array of the length of `spares->back()` takes that vector
// (popped) instead of allocating one; `spares` may be null. Never throws
// (but for std::bad_alloc).
bool ReadBatchBody(const WireReply& reply, BatchArrays* arrays, std::vector<StepInfo>* infos,
                   std::vector<Eigen::VectorXd>* spares = nullptr);

// The arrays of a parsed body (the Protobuf path); `infos` are read
// separately with InfoFromWire.
BatchArrays ArraysOf(const v1::StepReply& body);
BatchArrays ArraysOf(const v1::ResetReply& body);

// The double at `bytes` (8 bytes, little-endian, any alignment).
double DoubleAt(const char* bytes);

// Throws Internal unless `reply` carries the body `body` (of a `what`
// request, e.g. "Step").
void ExpectBody(const v1::Reply& reply, v1::Reply::BodyCase body, const char* what);

}  // namespace demogym

#endif  // DEMOGYM_CLIENTS_CPP_STEP_REPLY_READER_H_
