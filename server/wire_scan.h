// The bytes of a serialized message that its schema does not know (unknown
// fields at any depth), counted from the wire format without parsing it:
// known length-delimited fields that are not messages (strings, packed
// numbers) are skipped in O(1), so a 64 MB padding costs nothing to find
// (docs/design.md §11.9, requests on arrival).
#ifndef DEMOGYM_SERVER_WIRE_SCAN_H_
#define DEMOGYM_SERVER_WIRE_SCAN_H_

#include <google/protobuf/descriptor.h>

#include <cstddef>
#include <cstdint>
#include <optional>

namespace demogym {
namespace server_internal {

// The unknown bytes (tags included) of the message of type `type` in
// [data, data + size), or nothing if the bytes are not a well-formed
// message at the wire level (the parser then says what is wrong).
std::optional<std::size_t> UnknownWireBytes(const uint8_t* data, std::size_t size,
                                            const google::protobuf::Descriptor* type);

}  // namespace server_internal
}  // namespace demogym

#endif  // DEMOGYM_SERVER_WIRE_SCAN_H_
