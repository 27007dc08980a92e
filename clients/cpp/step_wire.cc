#include "clients/cpp/step_wire.h"

#include <climits>
#include <cstring>

namespace demogym {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "the wire readers copy little-endian doubles as they are");
static_assert(sizeof(bool) == 1, "RepeatedField<bool> is read as one byte per bool");

namespace {

// Wire tags (field << 3 | wire type) of the fields read here.
constexpr uint64_t kRequestIdTag = 0x08;   // Reply.request_id, varint
constexpr uint64_t kResetTag = 0x6A;       // Reply.reset, length-delimited
constexpr uint64_t kStepTag = 0x72;        // Reply.step
constexpr uint64_t kStepInfosTag = 0x2A;   // StepReply.infos
constexpr uint64_t kResetInfosTag = 0x12;  // ResetReply.infos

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

// One Info message, fields in any order.
bool ReadInfo(const char* begin, int size, StepInfo* info, std::vector<Eigen::VectorXd>* spares) {
  Reader reader(begin, begin + size);
  uint64_t tag = 0, value = 0;
  while (!reader.done()) {
    if (!reader.Varint(&tag)) return false;
    switch (tag) {
      case 0x08:  // action_clipped .. autoreset: bool varints
      case 0x10:
      case 0x18:
      case 0x20:
      case 0x28:  // episode_seed: uint64
      case 0x30:  // elapsed_steps: uint32 (Protobuf keeps the low 32 bits)
        if (!reader.Varint(&value)) return false;
        if (tag == 0x08) info->action_clipped = value != 0;
        if (tag == 0x10) info->has_success = value != 0;
        if (tag == 0x18) info->success = value != 0;
        if (tag == 0x20) info->autoreset = value != 0;
        if (tag == 0x28) info->episode_seed = value;
        if (tag == 0x30) info->elapsed_steps = static_cast<int>(static_cast<uint32_t>(value));
        break;
      case 0x3A:  // state, teacher_action, applied_action: packed doubles
        if (!ReadDoubles(&reader, &info->state, spares)) return false;
        break;
      case 0x42:
        if (!ReadDoubles(&reader, &info->teacher_action, spares)) return false;
        break;
      case 0x4A:
        if (!ReadDoubles(&reader, &info->applied_action, spares)) return false;
        break;
      default:  // unknown fields, unpacked doubles: left to Protobuf
        return false;
    }
  }
  return true;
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
  // StepReply: obs 1, rewards 2, terminated 3, truncated 4 (packed), infos 5;
  // ResetReply: obs 1, infos 2
  const bool step = reply.body == v1::Reply::kStep;
  if (!step && reply.body != v1::Reply::kReset) return false;
  const uint64_t infos_tag = step ? kStepInfosTag : kResetInfosTag;
  const uint64_t last_field = step ? 4 : 1;
  *arrays = BatchArrays();
  infos->clear();
  bool seen[5] = {false, false, false, false, false};
  Reader reader(reply.begin, reply.end);
  uint64_t tag = 0;
  const char* begin = nullptr;
  int size = 0;
  while (!reader.done()) {
    if (!reader.Varint(&tag)) return false;
    if (tag == infos_tag) {
      if (!reader.Bytes(&begin, &size)) return false;
      infos->emplace_back();
      if (!ReadInfo(begin, size, &infos->back(), spares)) return false;
      continue;
    }
    const uint64_t field = tag >> 3;
    if ((tag & 7) != 2 || field < 1 || field > last_field || seen[field]) return false;
    seen[field] = true;
    if (!reader.Bytes(&begin, &size)) return false;
    if (field <= 2) {  // doubles
      if (size % 8 != 0) return false;
      (field == 1 ? arrays->obs : arrays->rewards) = begin;
      (field == 1 ? arrays->num_obs : arrays->num_rewards) = size / 8;
      continue;
    }
    // bools: one-byte varints each
    const uint8_t* bytes = reinterpret_cast<const uint8_t*>(begin);
    for (int i = 0; i < size; ++i) {
      if (bytes[i] >= 0x80) return false;
    }
    (field == 3 ? arrays->terminated : arrays->truncated) = bytes;
    (field == 3 ? arrays->num_terminated : arrays->num_truncated) = size;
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
