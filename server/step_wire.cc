#include "server/step_wire.h"

#include <google/protobuf/io/coded_stream.h>

#include <algorithm>
#include <cstring>

namespace demogym {
namespace server_internal {
namespace {

using google::protobuf::io::CodedOutputStream;

// wire types and the tags this file writes: (field << 3) | wire type
constexpr uint8_t kVarint = 0;
constexpr uint8_t kLengthDelimited = 2;
constexpr uint8_t Tag(int field, uint8_t wire_type) {
  return static_cast<uint8_t>((field << 3) | wire_type);
}

std::size_t VarintSize(uint64_t value) { return CodedOutputStream::VarintSize64(value); }

uint8_t* WriteVarint(uint64_t value, uint8_t* out) {
  return CodedOutputStream::WriteVarint64ToArray(value, out);
}

void AppendVarint(uint64_t value, std::string* out) {
  uint8_t bytes[10];
  const uint8_t* end = WriteVarint(value, bytes);
  out->append(reinterpret_cast<const char*>(bytes), end - bytes);
}

// a packed repeated double field of `count` values: tag, length, the values
std::size_t PackedDoublesSize(std::size_t count) {
  return count == 0 ? 0 : 1 + VarintSize(8 * count) + 8 * count;
}

uint8_t* WritePackedDoubles(int field, const double* values, std::size_t count, uint8_t* out) {
  if (count == 0) return out;
  *out++ = Tag(field, kLengthDelimited);
  out = WriteVarint(8 * count, out);
  std::memcpy(out, values, 8 * count);  // little-endian, as protobuf writes them
  return out + 8 * count;
}

// a packed repeated bool field: one byte (0 or 1) per value
std::size_t PackedBoolsSize(std::size_t count) {
  return count == 0 ? 0 : 1 + VarintSize(count) + count;
}

uint8_t* WritePackedBools(int field, const bool* values, std::size_t count, uint8_t* out) {
  if (count == 0) return out;
  *out++ = Tag(field, kLengthDelimited);
  out = WriteVarint(count, out);
  for (std::size_t i = 0; i < count; ++i) *out++ = values[i] ? 1 : 0;
  return out;
}

// the Info's bytes (its fields in number order, defaults left out)
std::size_t InfoSize(const StepInfo& info, uint32_t elapsed_steps) {
  return (info.action_clipped ? 2 : 0) + (info.has_success ? 2 : 0) + (info.success ? 2 : 0) +
         (info.autoreset ? 2 : 0) +
         (info.episode_seed != 0 ? 1 + VarintSize(info.episode_seed) : 0) +
         (elapsed_steps != 0 ? 1 + VarintSize(elapsed_steps) : 0) +
         PackedDoublesSize(info.state.size()) + PackedDoublesSize(info.teacher_action.size()) +
         PackedDoublesSize(info.applied_action.size());
}

uint8_t* WriteInfo(const StepInfo& info, uint32_t elapsed_steps, uint8_t* out) {
  const auto write_bool = [&out](int field, bool value) {
    if (!value) return;
    *out++ = Tag(field, kVarint);
    *out++ = 1;
  };
  write_bool(1, info.action_clipped);
  write_bool(2, info.has_success);
  write_bool(3, info.success);
  write_bool(4, info.autoreset);
  if (info.episode_seed != 0) {
    *out++ = Tag(5, kVarint);
    out = WriteVarint(info.episode_seed, out);
  }
  if (elapsed_steps != 0) {
    *out++ = Tag(6, kVarint);
    out = WriteVarint(elapsed_steps, out);
  }
  out = WritePackedDoubles(7, info.state.data(), info.state.size(), out);
  out = WritePackedDoubles(8, info.teacher_action.data(), info.teacher_action.size(), out);
  return WritePackedDoubles(9, info.applied_action.data(), info.applied_action.size(), out);
}

// StepReply's bytes before its infos, and the infos' bytes
std::size_t StepBodySize(const StepReplyParts& p) {
  std::size_t infos = 0;
  for (int k = 0; k < p.num_parts; ++k) infos += p.info_parts[k]->size();
  const std::size_t n = static_cast<std::size_t>(p.num_envs);
  return PackedDoublesSize(n * p.obs_dim) + PackedDoublesSize(n) + 2 * PackedBoolsSize(n) + infos;
}

}  // namespace

void AppendInfoRecord(const StepInfo& info, std::string* out) {
  // tag and length, then the Info written in place
  const uint32_t elapsed_steps = static_cast<uint32_t>(std::max(info.elapsed_steps, 0));
  const std::size_t size = InfoSize(info, elapsed_steps);
  out->push_back(static_cast<char>(Tag(5, kLengthDelimited)));
  AppendVarint(size, out);
  const std::size_t at = out->size();
  out->resize(at + size);
  WriteInfo(info, elapsed_steps, reinterpret_cast<uint8_t*>(&(*out)[at]));
}

std::size_t StepReplySize(const StepReplyParts& p) {
  const std::size_t body = StepBodySize(p);
  return (p.request_id != 0 ? 1 + VarintSize(p.request_id) : 0) + 1 + VarintSize(body) + body;
}

void WriteStepReply(const StepReplyParts& p, uint8_t* out) {
  // Reply.request_id, Reply.step's tag and length, then StepReply's fields
  if (p.request_id != 0) {
    *out++ = Tag(1, kVarint);
    out = WriteVarint(p.request_id, out);
  }
  *out++ = Tag(14, kLengthDelimited);
  out = WriteVarint(StepBodySize(p), out);
  const std::size_t n = static_cast<std::size_t>(p.num_envs);
  out = WritePackedDoubles(1, p.obs, n * p.obs_dim, out);
  out = WritePackedDoubles(2, p.rewards, n, out);
  out = WritePackedBools(3, p.terminated, n, out);
  out = WritePackedBools(4, p.truncated, n, out);
  for (int k = 0; k < p.num_parts; ++k) {
    const std::string& part = *p.info_parts[k];
    std::memcpy(out, part.data(), part.size());
    out += part.size();
  }
}

}  // namespace server_internal
}  // namespace demogym
