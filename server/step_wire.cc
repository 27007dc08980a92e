#include "server/step_wire.h"

#include <algorithm>

#include "server/wire_writer.h"

namespace demogym {
namespace server_internal {
namespace {

// the Info's bytes (its fields in number order, defaults left out)
size_t InfoSize(const StepInfo& info, uint32_t elapsed_steps) {
  return VarintFieldSize(1, info.action_clipped) + VarintFieldSize(2, info.has_success) +
         VarintFieldSize(3, info.success) + VarintFieldSize(4, info.autoreset) +
         VarintFieldSize(5, info.episode_seed) + VarintFieldSize(6, elapsed_steps) +
         PackedSize(7, 8 * static_cast<size_t>(info.state.size())) +
         PackedSize(8, 8 * static_cast<size_t>(info.teacher_action.size())) +
         PackedSize(9, 8 * static_cast<size_t>(info.applied_action.size()));
}

void WriteInfo(const StepInfo& info, uint32_t elapsed_steps, WireWriter* w) {
  w->VarintField(1, info.action_clipped);
  w->VarintField(2, info.has_success);
  w->VarintField(3, info.success);
  w->VarintField(4, info.autoreset);
  w->VarintField(5, info.episode_seed);
  w->VarintField(6, elapsed_steps);
  w->Doubles(7, info.state);
  w->Doubles(8, info.teacher_action);
  w->Doubles(9, info.applied_action);
}

// StepReply's bytes: the packed arrays, then the infos' records
size_t StepBodySize(const StepReplyParts& p) {
  size_t infos = 0;
  for (int k = 0; k < p.num_parts; ++k) infos += p.info_parts[k]->size();
  const size_t n = static_cast<size_t>(p.num_envs);
  return PackedSize(1, 8 * n * p.obs_dim) + PackedSize(2, 8 * n) + 2 * PackedSize(3, n) + infos;
}

}  // namespace

void AppendInfoRecord(const StepInfo& info, std::string* out) {
  // StepReply.infos (field 5): tag and length, then the Info, in place
  const uint32_t elapsed_steps = static_cast<uint32_t>(std::max(info.elapsed_steps, 0));
  const size_t size = InfoSize(info, elapsed_steps);
  const size_t at = out->size();
  out->resize(at + MessageFieldSize(5, size));
  WireWriter w(reinterpret_cast<uint8_t*>(&(*out)[at]));
  w.Header(5, size);
  WriteInfo(info, elapsed_steps, &w);
}

size_t StepReplySize(const StepReplyParts& p) {
  return VarintFieldSize(1, p.request_id) + MessageFieldSize(14, StepBodySize(p));
}

void WriteStepReply(const StepReplyParts& p, uint8_t* out) {
  // Reply.request_id, Reply.step's tag and length, then StepReply's fields
  WireWriter w(out);
  w.VarintField(1, p.request_id);
  w.Header(14, StepBodySize(p));
  const size_t n = static_cast<size_t>(p.num_envs);
  w.Doubles(1, p.obs, n * p.obs_dim);
  w.Doubles(2, p.rewards, n);
  w.Bools(3, p.terminated, n);
  w.Bools(4, p.truncated, n);
  for (int k = 0; k < p.num_parts; ++k) w.Bytes(p.info_parts[k]->data(), p.info_parts[k]->size());
}

}  // namespace server_internal
}  // namespace demogym
