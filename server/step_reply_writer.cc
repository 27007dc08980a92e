#include "server/step_reply_writer.h"

#include "proto/field_layout.h"
#include "server/wire_writer.h"

namespace demogym {
namespace server_internal {
namespace {

constexpr uint32_t kInfosField = v1::StepReply::kInfosFieldNumber;

// The count and bytes of StepReply's array `member` (its values one after
// the other as the wire packs them).
struct ArrayBytes {
  size_t count;
  const void* data;
};

ArrayBytes ArrayOf(const StepReplyParts& p, layout::BatchArray member) {
  const size_t n = static_cast<size_t>(p.num_envs);
  switch (member) {
    case layout::BatchArray::kObs:
      return {n * p.obs_dim, p.obs};
    case layout::BatchArray::kRewards:
      return {n, p.rewards};
    case layout::BatchArray::kTerminated:
      return {n, p.terminated};
    case layout::BatchArray::kTruncated:
      return {n, p.truncated};
    case layout::BatchArray::kInfos:
      break;
  }
  return {0, nullptr};
}

// StepReply's bytes: its rows in number order, the infos' records last
size_t StepBodySize(const StepReplyParts& p) {
  size_t size = 0;
  for (const layout::BatchField& f : layout::kStepReplyFields) {
    if (f.kind == layout::FieldKind::kMessages) {
      for (int k = 0; k < p.num_parts; ++k) size += p.info_parts[k]->size();
      continue;
    }
    const size_t bytes =
        (f.kind == layout::FieldKind::kDoubles ? 8 : 1) * ArrayOf(p, f.member).count;
    size += PackedSize(f.number, bytes);
  }
  return size;
}

}  // namespace

void AppendInfoRecord(const StepInfo& info, std::string* out) {
  // StepReply.infos: tag and length, then the Info, in place
  const size_t size = MessageSize(info, layout::kInfoFields);
  const size_t at = out->size();
  out->resize(at + MessageFieldSize(kInfosField, size));
  WireWriter w(reinterpret_cast<uint8_t*>(&(*out)[at]));
  w.Header(kInfosField, size);
  WriteMessage(info, layout::kInfoFields, &w);
}

size_t StepReplySize(const StepReplyParts& p) {
  return VarintFieldSize(v1::Reply::kRequestIdFieldNumber, p.request_id) +
         MessageFieldSize(v1::Reply::kStepFieldNumber, StepBodySize(p));
}

void WriteStepReply(const StepReplyParts& p, uint8_t* out) {
  // Reply.request_id, Reply.step's tag and length, then StepReply's fields
  WireWriter w(out);
  w.VarintField(v1::Reply::kRequestIdFieldNumber, p.request_id);
  w.Header(v1::Reply::kStepFieldNumber, StepBodySize(p));
  for (const layout::BatchField& f : layout::kStepReplyFields) {
    if (f.kind == layout::FieldKind::kMessages) {
      for (int k = 0; k < p.num_parts; ++k) {
        w.Bytes(p.info_parts[k]->data(), p.info_parts[k]->size());
      }
      continue;
    }
    const ArrayBytes array = ArrayOf(p, f.member);
    if (f.kind == layout::FieldKind::kDoubles) {
      w.Doubles(f.number, static_cast<const double*>(array.data), array.count);
    } else {
      w.Bools(f.number, static_cast<const bool*>(array.data), array.count);
    }
  }
}

}  // namespace server_internal
}  // namespace demogym
