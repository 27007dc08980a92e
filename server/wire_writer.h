// Protobuf's wire format written by hand into a buffer sized beforehand
// (docs/design.md §2, §10): what server/step_reply_writer.h and
// server/episode_writer.h build their replies with, field by field or a
// whole message from its rows of proto/field_layout.h (MessageSize,
// WriteMessage). Fields are written as protobuf writes them: proto3
// defaults (0, false, empty) left out, repeated scalars packed, doubles
// little-endian.
#ifndef DEMOGYM_SERVER_WIRE_WRITER_H_
#define DEMOGYM_SERVER_WIRE_WRITER_H_

#include <google/protobuf/io/coded_stream.h>

#include <Eigen/Core>
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>
#include <vector>

#include "proto/field_layout.h"

namespace demogym {
namespace server_internal {

static_assert(sizeof(double) == 8, "doubles go on the wire as 8 bytes");

constexpr uint32_t Tag(uint32_t field, layout::WireType type) {
  return layout::Tag(static_cast<int>(field), type);
}
constexpr layout::WireType kVarint = layout::WireType::kVarint;
constexpr layout::WireType kLengthDelimited = layout::WireType::kLengthDelimited;

// bytes of a varint field (none when 0, as proto3)
inline size_t VarintFieldSize(uint32_t field, uint64_t value) {
  using google::protobuf::io::CodedOutputStream;
  if (value == 0) return 0;
  return CodedOutputStream::VarintSize32(Tag(field, kVarint)) +
         CodedOutputStream::VarintSize64(value);
}

// bytes of a length-delimited field of `payload` bytes (written even when empty)
inline size_t MessageFieldSize(uint32_t field, size_t payload) {
  using google::protobuf::io::CodedOutputStream;
  return CodedOutputStream::VarintSize32(Tag(field, kLengthDelimited)) +
         CodedOutputStream::VarintSize64(payload) + payload;
}

// bytes of a packed field of `payload` bytes (none when empty, as proto3)
inline size_t PackedSize(uint32_t field, size_t payload) {
  return payload == 0 ? 0 : MessageFieldSize(field, payload);
}

// Writes fields from `at` on; the caller has sized the buffer.
class WireWriter {
 public:
  explicit WireWriter(uint8_t* at) : at_(at) {}
  uint8_t* at() const { return at_; }

  void Varint(uint64_t value) {
    at_ = google::protobuf::io::CodedOutputStream::WriteVarint64ToArray(value, at_);
  }
  void VarintField(uint32_t field, uint64_t value) {
    if (value == 0) return;
    Varint(Tag(field, kVarint));
    Varint(value);
  }
  // a length-delimited field's tag and length; its `payload` bytes follow
  void Header(uint32_t field, size_t payload) {
    Varint(Tag(field, kLengthDelimited));
    Varint(payload);
  }
  void Bytes(const void* data, size_t size) {
    if (size > 0) std::memcpy(at_, data, size);
    at_ += size;
  }
  // packed doubles
  void Doubles(uint32_t field, const double* values, size_t count) {
    if (count == 0) return;
    Header(field, 8 * count);
    Bytes(values, 8 * count);
  }
  void Doubles(uint32_t field, const Eigen::VectorXd& v) {
    Doubles(field, v.data(), static_cast<size_t>(v.size()));
  }
  // a matrix row after row (row-major on the wire), as packed doubles
  void Rows(uint32_t field, const Eigen::MatrixXd& m) {
    if (m.size() == 0) return;
    Header(field, 8 * static_cast<size_t>(m.size()));
    for (Eigen::Index r = 0; r < m.rows(); ++r) {
      for (Eigen::Index c = 0; c < m.cols(); ++c) {
        const double value = m(r, c);
        std::memcpy(at_, &value, 8);
        at_ += 8;
      }
    }
  }
  // flags as packed bools, one byte each (any nonzero value is true)
  template <typename Flag>
  void Bools(uint32_t field, const Flag* flags, size_t count) {
    if (count == 0) return;
    Header(field, count);
    for (size_t i = 0; i < count; ++i) *at_++ = flags[i] ? 1 : 0;
  }

 private:
  uint8_t* at_;
};

// A varint row's value on the wire (proto/field_layout.h's kinds).
template <typename S, typename M>
uint64_t VarintOf(const S& s, const layout::Field<S, M>& f) {
  if constexpr (std::is_same_v<M, bool>) {
    return (s.*f.member) ? 1 : 0;
  } else if constexpr (std::is_same_v<M, uint64_t>) {
    return s.*f.member;
  } else if constexpr (std::is_same_v<M, int>) {
    return static_cast<uint32_t>(std::max(s.*f.member, 0));
  } else {
    return static_cast<uint32_t>(std::max((s.*f.member)(), 0));
  }
}

// bytes of row `f` of `s` (none at its default)
template <typename S, typename M>
size_t FieldSize(const S& s, const layout::Field<S, M>& f) {
  if constexpr (std::is_same_v<M, Eigen::VectorXd> || std::is_same_v<M, Eigen::MatrixXd>) {
    return PackedSize(f.number, 8 * static_cast<size_t>((s.*f.member).size()));
  } else if constexpr (std::is_same_v<M, std::vector<uint8_t>>) {
    return PackedSize(f.number, (s.*f.member).size());
  } else {
    return VarintFieldSize(f.number, VarintOf(s, f));
  }
}

template <typename S, typename M>
void WriteField(const S& s, const layout::Field<S, M>& f, WireWriter* w) {
  if constexpr (std::is_same_v<M, Eigen::VectorXd>) {
    w->Doubles(f.number, s.*f.member);
  } else if constexpr (std::is_same_v<M, Eigen::MatrixXd>) {
    w->Rows(f.number, s.*f.member);
  } else if constexpr (std::is_same_v<M, std::vector<uint8_t>>) {
    w->Bools(f.number, (s.*f.member).data(), (s.*f.member).size());
  } else {
    w->VarintField(f.number, VarintOf(s, f));
  }
}

// bytes of the message `s` with the rows `fields`
template <typename S, typename Fields>
size_t MessageSize(const S& s, const Fields& fields) {
  size_t size = 0;
  layout::ForEachField(fields, [&](const auto& f) { size += FieldSize(s, f); });
  return size;
}

// writes the message `s` with the rows `fields`, in their (number) order
template <typename S, typename Fields>
void WriteMessage(const S& s, const Fields& fields, WireWriter* w) {
  layout::ForEachField(fields, [&](const auto& f) { WriteField(s, f, w); });
}

}  // namespace server_internal
}  // namespace demogym

#endif  // DEMOGYM_SERVER_WIRE_WRITER_H_
