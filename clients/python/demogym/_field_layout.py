"""The field layout of the messages the hand-written wire readers and the
Step encoder handle (docs/design.md §2.9), built once from the schema's
descriptors (proto/demogym.proto): Info, StepReply, ResetReply and Episode
as rows (field number, wire type, kind, member name), in field-number
order. proto/field_layout.h holds the same rows for C++.

The byte readers compare a field's tag with one byte, so every tag here is
below 0x80 (field numbers up to 15); a schema that breaks that, or a field
of a type the readers do not read, fails at import with the field's name.
"""
from __future__ import annotations

from typing import Any, Dict, NamedTuple, Tuple

from google.protobuf.descriptor import FieldDescriptor

from demogym._proto import pb

# protobuf's wire types (the low three bits of a tag)
VARINT_WIRE, LENGTH_WIRE = 0, 2

# how a field's value is held: bool, uint32, uint64 (varints), packed
# doubles, packed bools, repeated messages (length-delimited records)
BOOL, UINT32, UINT64, DOUBLES, BOOLS, MESSAGES = range(6)
VARINT_KINDS = (BOOL, UINT32, UINT64)


class Field(NamedTuple):
    number: int
    wire_type: int
    kind: int
    name: str
    tag: int  # number << 3 | wire_type: the field's one tag byte


def _kind(f: Any) -> int:
    repeated = f.label == FieldDescriptor.LABEL_REPEATED
    kinds = {(FieldDescriptor.TYPE_BOOL, False): BOOL, (FieldDescriptor.TYPE_UINT32, False): UINT32,
             (FieldDescriptor.TYPE_UINT64, False): UINT64,
             (FieldDescriptor.TYPE_DOUBLE, True): DOUBLES, (FieldDescriptor.TYPE_BOOL, True): BOOLS,
             (FieldDescriptor.TYPE_MESSAGE, True): MESSAGES}
    kind = kinds.get((f.type, repeated))
    if kind is None or (repeated and kind != MESSAGES and f.GetOptions().HasField("packed")
                        and not f.GetOptions().packed):
        raise TypeError(f"{f.full_name}: a field type the wire readers do not read; "
                        "give it a kind in demogym._field_layout")
    return kind


def tag_of(number: int, wire_type: int) -> int:
    """A field's tag, checked to fit the one byte the readers compare."""
    tag = number << 3 | wire_type
    if tag >= 0x80:
        raise ValueError(f"field number {number} takes a two-byte tag, which the wire "
                         "readers of demogym._field_layout do not read")
    return tag


def rows(descriptor: Any) -> Tuple[Field, ...]:
    """The rows of a message's fields, in field-number order."""
    out = []
    for f in sorted(descriptor.fields, key=lambda f: f.number):
        kind = _kind(f)
        wire = VARINT_WIRE if kind in VARINT_KINDS else LENGTH_WIRE
        out.append(Field(f.number, wire, kind, f.name, tag_of(f.number, wire)))
    return tuple(out)


def by_name(fields: Tuple[Field, ...]) -> Dict[str, Field]:
    return {f.name: f for f in fields}


INFO = rows(pb.Info.DESCRIPTOR)
STEP_REPLY = rows(pb.StepReply.DESCRIPTOR)
RESET_REPLY = rows(pb.ResetReply.DESCRIPTOR)
EPISODE = rows(pb.Episode.DESCRIPTOR)


def field_tag(descriptor: Any, name: str) -> int:
    """The tag of a singular field of another message (a Reply's body, a
    Request's request_id): a varint for scalars, length-delimited else."""
    f = descriptor.fields_by_name[name]
    varint = f.label != FieldDescriptor.LABEL_REPEATED and f.type in (
        FieldDescriptor.TYPE_BOOL, FieldDescriptor.TYPE_UINT32, FieldDescriptor.TYPE_UINT64)
    return tag_of(f.number, VARINT_WIRE if varint else LENGTH_WIRE)
