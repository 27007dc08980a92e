"""Step requests written straight into their wire bytes (docs/design.md §2):
the bytes of Request{request_id, step = Step{handle, actions}} as the
Protobuf serializer writes them, around the actions' own bytes (WIRE_F8)."""
from __future__ import annotations

from demogym._field_layout import field_tag
from demogym._proto import pb
from demogym._wire_bytes import F8, encode_varint

WIRE_F8 = F8  # the wire's doubles: little-endian float64
_REQUEST_ID_TAG = bytes((field_tag(pb.Request.DESCRIPTOR, "request_id"),))
_STEP_TAG = bytes((field_tag(pb.Request.DESCRIPTOR, "step"),))
_HANDLE_TAG = bytes((field_tag(pb.Step.DESCRIPTOR, "handle"),))
_ACTIONS_TAG = bytes((field_tag(pb.Step.DESCRIPTOR, "actions"),))
_ID_BYTES = [b""] + [_REQUEST_ID_TAG + bytes((i,)) for i in range(1, 0x80)]


def request_id_bytes(request_id: int) -> bytes:
    """Request's first field, request_id (tag and varint), as the Protobuf
    serializer writes it (left out when 0)."""
    if request_id < 0x80:
        return _ID_BYTES[request_id]
    return _REQUEST_ID_TAG + encode_varint(request_id)


def step_prefix(handle: int, nbytes: int) -> bytes:
    """The bytes of a Request holding Step{handle, actions of `nbytes`
    bytes} that follow request_id and precede the actions' bytes: the body's
    tag and length, Step's handle and the actions' tag and length, as the
    Protobuf serializer writes them (fields of value 0 left out), so that
    request_id_bytes(id) + step_prefix(h, n) + actions is
    Request(request_id=id, step=Step(handle=h, actions=...)).SerializeToString()."""
    inner = (_HANDLE_TAG + encode_varint(handle) if handle else b"") + \
        (_ACTIONS_TAG + encode_varint(nbytes) if nbytes else b"")
    return _STEP_TAG + encode_varint(len(inner) + nbytes) + inner
