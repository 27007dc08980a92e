#include "clients/cpp/step_reply_reader.h"

#include <climits>
#include <cstring>
#include <iterator>
#include <type_traits>

#include "proto/field_layout.h"

namespace demogym {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "the wire readers copy little-endian doubles as they are");
static_assert(sizeof(bool) == 1, "RepeatedField<bool> is read as one byte per bool");

namespace {

using layout::Tag;
using layout::WireType;

// Reply's fields read here: request_id and the Reset or Step body.
constexpr uint64_t kRequestIdTag = Tag(v1::Reply::kRequestIdFieldNumber, WireType::kVarint);
constexpr uint64_t kResetTag = Tag(v1::Reply::kResetFieldNumber, WireType::kLengthDelimited);
constexpr uint64_t kStepTag = Tag(v1::Reply::kStepFieldNumber, WireType::kLengthDelimited);

// A cursor over wire bytes; every read checks the bounds and returns false
// on bytes it does not read.
class Reader {
 public:
  Reader(const char* begin, const char* end)
      : p_(reinterpret_cast<const uint8_t*>(begin)), end_(reinterpret_cast<const uint8_t*>(end)) {}
  bool done() const { return p_ == end_; }

  // A varint of at most 10 bytes (64 bits).
  bool Varint(uint64_t* value) {
    if (p_ != end_ && *p_ < 0x80) {  // the common one-byte case
      *value = *p_++;
      return true;
    }
    uint64_t out = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      if (p_ == end_) return false;
      const uint8_t byte = *p_++;
      if (shift == 63 && byte > 1) return false;
      out |= static_cast<uint64_t>(byte & 0x7F) << shift;
      if (byte < 0x80) {
        *value = out;
        return true;
      }
    }
    return false;
  }

  // A length-delimited field's bytes [*begin, *begin + *size).
  bool Bytes(const char** begin, int* size) {
    uint64_t length = 0;
    if (!Varint(&length) || length > static_cast<uint64_t>(end_ - p_) || length > INT_MAX) {
      return false;
    }
    *begin = reinterpret_cast<const char*>(p_);
    *size = static_cast<int>(length);
    p_ += length;
    return true;
  }

 private:
  const uint8_t* p_;
  const uint8_t* end_;
};

// Packed doubles into `out` (which must be empty: a repeated packed field
// is concatenated by Protobuf, left to it here), in spares->back() when it
// has their length.
bool ReadDoubles(Reader* reader, Eigen::VectorXd* out, std::vector<Eigen::VectorXd>* spares) {
  const char* begin = nullptr;
  int size = 0;
  if (!reader->Bytes(&begin, &size) || size % 8 != 0 || out->size() != 0) return false;
  if (spares != nullptr && !spares->empty() && spares->back().size() == size / 8) {
    out->swap(spares->back());
    spares->pop_back();
  } else {
    out->resize(size / 8);
  }
  if (size > 0) std::memcpy(out->data(), begin, size);
  return true;
}

// Info's row `f` of `info` from the reader (its tag read).
template <typename M>
bool ReadInfoField(const layout::Field<StepInfo, M>& f, Reader* reader, StepInfo* info,
                   std::vector<Eigen::VectorXd>* spares) {
  if constexpr (std::is_same_v<M, Eigen::VectorXd>) {
    return ReadDoubles(reader, &(info->*f.member), spares);
  } else {
    uint64_t value = 0;
    if (!reader->Varint(&value)) return false;
    if constexpr (std::is_same_v<M, bool>) {
      info->*f.member = value != 0;
    } else if constexpr (std::is_same_v<M, int>) {  // a uint32: Protobuf keeps the low 32 bits
      info->*f.member = static_cast<int>(static_cast<uint32_t>(value));
    } else {
      info->*f.member = value;
    }
    return true;
  }
}

// One Info message, fields in any order (rows of proto/field_layout.h).
bool ReadInfo(const char* begin, int size, StepInfo* info, std::vector<Eigen::VectorXd>* spares) {
  Reader reader(begin, begin + size);
  uint64_t tag = 0;
  while (!reader.done()) {
    if (!reader.Varint(&tag) || tag > UINT32_MAX) return false;
    bool ok = false;
    const bool known =
        layout::ForFieldOfTag(layout::kInfoFields, static_cast<uint32_t>(tag),
                              [&](const auto& f) { ok = ReadInfoField(f, &reader, info, spares); });
    if (!known || !ok) return false;  // unknown fields, unpacked doubles: left to Protobuf
  }
  return true;
}

// The pointer and count of BatchArrays' array `member`.
template <typename Data>
void SetArray(BatchArrays* arrays, layout::BatchArray member, Data* data, int count) {
  switch (member) {
    case layout::BatchArray::kObs:
      arrays->obs = reinterpret_cast<const char*>(data);
      arrays->num_obs = count;
      break;
    case layout::BatchArray::kRewards:
      arrays->rewards = reinterpret_cast<const char*>(data);
      arrays->num_rewards = count;
      break;
    case layout::BatchArray::kTerminated:
      arrays->terminated = reinterpret_cast<const uint8_t*>(data);
      arrays->num_terminated = count;
      break;
    case layout::BatchArray::kTruncated:
      arrays->truncated = reinterpret_cast<const uint8_t*>(data);
      arrays->num_truncated = count;
      break;
    case layout::BatchArray::kInfos:
      break;
  }
}

}  // namespace

bool ReadWireReply(const char* data, std::size_t size, WireReply* out) {
  *out = WireReply();
  Reader reader(data, data + size);
  uint64_t tag = 0;
  while (!reader.done()) {
    if (!reader.Varint(&tag)) return false;
    if (tag == kRequestIdTag) {
      if (!reader.Varint(&out->request_id)) return false;
    } else if ((tag == kResetTag || tag == kStepTag) && out->begin == nullptr) {
      int length = 0;
      if (!reader.Bytes(&out->begin, &length)) return false;
      out->end = out->begin + length;
      out->body = tag == kStepTag ? v1::Reply::kStep : v1::Reply::kReset;
    } else {
      return false;  // an error, another body, unknown fields
    }
  }
  return out->begin != nullptr;
}

bool ReadBatchBody(const WireReply& reply, BatchArrays* arrays, std::vector<StepInfo>* infos,
                   std::vector<Eigen::VectorXd>* spares) {
  // the body's rows: packed arrays, each at most once, and the Info records
  const bool step = reply.body == v1::Reply::kStep;
  if (!step && reply.body != v1::Reply::kReset) return false;
  const layout::BatchField* fields = step ? layout::kStepReplyFields : layout::kResetReplyFields;
  const int num_fields = static_cast<int>(step ? std::size(layout::kStepReplyFields)
                                               : std::size(layout::kResetReplyFields));
  *arrays = BatchArrays();
  infos->clear();
  bool seen[std::size(layout::kStepReplyFields)] = {};
  Reader reader(reply.begin, reply.end);
  uint64_t tag = 0;
  const char* begin = nullptr;
  int size = 0;
  while (!reader.done()) {
    if (!reader.Varint(&tag)) return false;
    int i = 0;
    while (i < num_fields && fields[i].tag() != tag) ++i;
    if (i == num_fields || !reader.Bytes(&begin, &size)) return false;
    const layout::BatchField& f = fields[i];
    if (f.kind == layout::FieldKind::kMessages) {
      infos->emplace_back();
      if (!ReadInfo(begin, size, &infos->back(), spares)) return false;
      continue;
    }
    if (seen[i]) return false;  // a repeated packed field: concatenated by Protobuf
    seen[i] = true;
    if (f.kind == layout::FieldKind::kDoubles) {
      if (size % 8 != 0) return false;
      SetArray(arrays, f.member, begin, size / 8);
      continue;
    }
    // bools: one-byte varints each
    const uint8_t* bytes = reinterpret_cast<const uint8_t*>(begin);
    for (int k = 0; k < size; ++k) {
      if (bytes[k] >= 0x80) return false;
    }
    SetArray(arrays, f.member, bytes, size);
  }
  return true;
}

BatchArrays ArraysOf(const v1::StepReply& body) {
  BatchArrays out;
  out.obs = reinterpret_cast<const char*>(body.obs().data());
  out.num_obs = body.obs_size();
  out.rewards = reinterpret_cast<const char*>(body.rewards().data());
  out.num_rewards = body.rewards_size();
  out.terminated = reinterpret_cast<const uint8_t*>(body.terminated().data());
  out.num_terminated = body.terminated_size();
  out.truncated = reinterpret_cast<const uint8_t*>(body.truncated().data());
  out.num_truncated = body.truncated_size();
  return out;
}

BatchArrays ArraysOf(const v1::ResetReply& body) {
  BatchArrays out;
  out.obs = reinterpret_cast<const char*>(body.obs().data());
  out.num_obs = body.obs_size();
  return out;
}

double DoubleAt(const char* bytes) {
  double value = 0.0;
  std::memcpy(&value, bytes, sizeof(value));
  return value;
}

void ExpectBody(const v1::Reply& reply, v1::Reply::BodyCase body, const char* what) {
  if (reply.body_case() != body) {
    throw Internal(std::string("the server answered a ") + what +
                   " request with a different reply; is the endpoint a "
                   "demogym-server of protocol version 1?");
  }
}

}  // namespace demogym
