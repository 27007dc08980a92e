#include "server/wire_scan.h"

namespace demogym {
namespace server_internal {
namespace {

using google::protobuf::Descriptor;
using google::protobuf::FieldDescriptor;

// the varint at *p (advanced past it), or nothing if cut short or too long
std::optional<uint64_t> ReadVarint(const uint8_t** p, const uint8_t* end) {
  uint64_t value = 0;
  for (int shift = 0; shift < 64 && *p < end; shift += 7) {
    const uint8_t byte = *(*p)++;
    value |= static_cast<uint64_t>(byte & 0x7f) << shift;
    if ((byte & 0x80) == 0) return value;
  }
  return std::nullopt;
}

// Nested messages deeper than this are left to the parser (which has its
// own recursion limit of 100).
constexpr int kMaxDepth = 32;

std::optional<std::size_t> Scan(const uint8_t* p, const uint8_t* end, const Descriptor* type,
                                int depth) {
  if (depth > kMaxDepth) return std::size_t{0};
  std::size_t unknown = 0;
  while (p < end) {
    const uint8_t* field_start = p;
    const std::optional<uint64_t> tag = ReadVarint(&p, end);
    if (!tag || (*tag >> 3) == 0 || (*tag >> 3) > INT32_MAX) return std::nullopt;
    const FieldDescriptor* field = type->FindFieldByNumber(static_cast<int>(*tag >> 3));
    switch (*tag & 7) {
      case 0:
        if (!ReadVarint(&p, end)) return std::nullopt;
        break;
      case 1:
        if (end - p < 8) return std::nullopt;
        p += 8;
        break;
      case 5:
        if (end - p < 4) return std::nullopt;
        p += 4;
        break;
      case 2: {
        const std::optional<uint64_t> length = ReadVarint(&p, end);
        if (!length || *length > static_cast<uint64_t>(end - p)) return std::nullopt;
        if (field != nullptr && field->type() == FieldDescriptor::TYPE_MESSAGE) {
          const std::optional<std::size_t> inner =
              Scan(p, p + *length, field->message_type(), depth + 1);
          if (!inner) return std::nullopt;
          unknown += *inner;
        }
        p += *length;
        break;
      }
      default:
        return std::nullopt;  // groups (unused by proto3) or garbage
    }
    if (field == nullptr) unknown += static_cast<std::size_t>(p - field_start);
  }
  return unknown;
}

}  // namespace

std::optional<std::size_t> UnknownWireBytes(const uint8_t* data, std::size_t size,
                                            const Descriptor* type) {
  return Scan(data, data + size, type, 0);
}

}  // namespace server_internal
}  // namespace demogym
