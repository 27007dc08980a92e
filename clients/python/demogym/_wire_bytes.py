"""Protobuf wire bytes read and written with numpy (docs/design.md §2): the
primitives the Step encoder (demogym._step_request) and the reply readers
(demogym._reply_reader, _info_readers, _info_template) share."""
from __future__ import annotations

from typing import Tuple

import numpy as np

PAD = 16  # zero bytes after a reply, so that a 10-byte varint window never runs off
PAD_BYTES = bytes(PAD)
F8 = np.dtype("<f8")  # the wire's doubles: little-endian float64
_AR10 = np.arange(10)  # byte positions in a varint
_SHIFTS = (7 * np.arange(10)).astype(np.uint64)


class Slow(Exception):
    """The bytes are not in the layout the fast path reads."""


def varint(buf: bytes, p: int) -> Tuple[int, int]:
    """(value, position after it) of the varint at buf[p]."""
    byte = buf[p]
    if byte < 0x80:
        return byte, p + 1
    value, shift = byte & 0x7F, 7
    while True:
        p += 1
        byte = buf[p]
        value |= (byte & 0x7F) << shift
        if byte < 0x80:
            return value, p + 1
        shift += 7
        if shift > 63:
            raise Slow


def encode_varint(value: int) -> bytes:
    out = bytearray()
    while value >= 0x80:
        out.append((value & 0x7F) | 0x80)
        value >>= 7
    out.append(value)
    return bytes(out)


def windows(B: np.ndarray, width: int) -> np.ndarray:
    """The read-only view of every `width` consecutive bytes of B, one row
    per start: B[pos] rows gathered without an index array."""
    out = np.ndarray((len(B) - width + 1, width), np.uint8, B, 0, (1, 1))
    out.flags.writeable = False
    return out


def varints(B: np.ndarray, pos: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """(values as uint64, byte counts) of the varints at B[pos]."""
    first = B[pos]
    long = first >= 0x80
    if np.count_nonzero(long) == 0:  # all one byte
        return first.astype(np.uint64), np.ones(len(pos), dtype=np.int64)
    second = B[pos + 1]
    if np.count_nonzero(long & (second >= 0x80)) == 0:  # all one or two bytes
        values = first.astype(np.uint64)
        values[long] += (second[long].astype(np.uint64) << np.uint64(7)) - np.uint64(0x80)
        return values, long + 1
    W = windows(B, 10)[pos]
    last = W < 0x80
    nbytes = last.argmax(axis=1) + 1
    if np.count_nonzero(last[np.arange(len(pos)), nbytes - 1]) != len(pos):
        raise Slow  # longer than 10 bytes
    digits = (W & 0x7F).astype(np.uint64) << _SHIFTS
    digits[_AR10 >= nbytes[:, None]] = 0
    return digits.sum(axis=1, dtype=np.uint64), nbytes
