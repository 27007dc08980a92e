// A Step reply written straight into its wire bytes (docs/design.md §2, §10).
//
// The workers append each env's Info record to a buffer of their shard while
// they step it, in parallel; the front end then writes the Reply around the
// records and the packed arrays with a few copies, instead of filling 256
// Info messages and serializing them on one thread. The bytes are exactly
// protobuf's own serialization of the same message: fields in number order,
// proto3 defaults (false, 0, empty) left out, repeated scalars packed. The
// StepReply and Info fields are those of their rows in proto/field_layout.h;
// the Reply around them holds request_id and step.
#ifndef DEMOGYM_SERVER_STEP_REPLY_WRITER_H_
#define DEMOGYM_SERVER_STEP_REPLY_WRITER_H_

#include <cstddef>
#include <cstdint>
#include <string>

#include "envs/common/env.h"

namespace demogym {
namespace server_internal {

// Appends `info` as one element of StepReply.infos: its tag, its
// length and the Info's bytes.
void AppendInfoRecord(const StepInfo& info, std::string* out);

// The parts of one Step reply: `num_envs` envs with `obs_dim` observations
// each, and the Info records of all envs in env order, split in `num_parts`
// buffers (one per shard, concatenated in order).
struct StepReplyParts {
  uint64_t request_id = 0;
  int num_envs = 0;
  int obs_dim = 0;
  const double* obs = nullptr;  // num_envs x obs_dim
  const double* rewards = nullptr;
  const bool* terminated = nullptr;
  const bool* truncated = nullptr;
  const std::string* const* info_parts = nullptr;
  int num_parts = 0;
};

// The size of the serialized Reply.
std::size_t StepReplySize(const StepReplyParts& parts);
// Writes the serialized Reply into `out` (StepReplySize bytes).
void WriteStepReply(const StepReplyParts& parts, uint8_t* out);

}  // namespace server_internal
}  // namespace demogym

#endif  // DEMOGYM_SERVER_STEP_REPLY_WRITER_H_
