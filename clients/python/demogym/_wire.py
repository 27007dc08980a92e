"""Fast encoding of Step requests and decoding of Step/Reset replies
(docs/design.md §2), straight from the Protobuf wire bytes with numpy.

A StepReply of n envs holds packed `obs`, `rewards`, `terminated`,
`truncated` (read with one numpy.frombuffer each) and n `Info` messages.
The Infos of a few envs (up to _ROWS_MAX) are read env by env and batched
with one array per field. Those of more envs are split at once (_info_run)
and read for all envs together: field by field, in field-number order (the
order every Protobuf serializer writes), one cursor per env, with vectorized
varint decoding. Anything else a valid encoder may write (unpacked repeated
fields, other field orders, unknown fields, ragged arrays, an error) takes
the slow path, the Protobuf runtime's own parser, with the same result.

`Reply` stands in for `pb.Reply` in `Client._try_once` (Client.reply_type):
Step and Reset bodies become `Batch`es, every other reply is the Protobuf
message itself.
"""
from __future__ import annotations

import struct
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

from demogym._proto import pb

# Info's fields in field-number order: (tag byte, name, kind)
_BOOL, _VARINT, _DOUBLES = 0, 1, 2
_INFO_FIELDS = ((0x08, "action_clipped", _BOOL), (0x10, "has_success", _BOOL),
                (0x18, "success", _BOOL), (0x20, "autoreset", _BOOL),
                (0x28, "episode_seed", _VARINT), (0x30, "elapsed_steps", _VARINT),
                (0x3A, "state", _DOUBLES), (0x42, "teacher_action", _DOUBLES),
                (0x4A, "applied_action", _DOUBLES))
_INFO_TAG = np.zeros(256, dtype=bool)  # the bytes that can start an Info
_INFO_TAG[[tag for tag, _, _ in _INFO_FIELDS]] = True
# Reply body tags (field << 3 | 2) of the bodies decoded here
_BODY_TAGS = {0x6A: "reset", 0x72: "step"}
_STEP_PACKED = (0x12, 0x1A, 0x22)  # StepReply's rewards, terminated, truncated
_PAD = 16  # zero bytes after the reply, so that a 10-byte varint window never runs off
_PAD_BYTES = bytes(_PAD)
_AR10 = np.arange(10)  # byte positions in a varint
_SHIFTS = (7 * np.arange(10)).astype(np.uint64)
_F8 = np.dtype("<f8")
WIRE_F8 = _F8  # the wire's doubles: little-endian float64
_unpack_f8 = struct.Struct("<d").unpack_from
_ROWS_MAX = 64  # Infos of at most this many envs are read env by env
_RUN_BYTES = 2048  # Infos taking more bytes are split at once (_info_run)
_USE_TEMPLATE = True  # read the Infos of many envs by a layout template (_template_columns)


class _Slow(Exception):
    """The bytes are not in the layout the fast path reads."""


def _varint(buf: bytes, p: int) -> Tuple[int, int]:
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
            raise _Slow


def _encode_varint(value: int) -> bytes:
    out = bytearray()
    while value >= 0x80:
        out.append((value & 0x7F) | 0x80)
        value >>= 7
    out.append(value)
    return bytes(out)


def request_id_bytes(request_id: int) -> bytes:
    """Request's first field, request_id (tag and varint), as the Protobuf
    serializer writes it (left out when 0)."""
    if request_id < 0x80:
        return _ID_BYTES[request_id]
    return b"\x08" + _encode_varint(request_id)


def step_prefix(handle: int, nbytes: int) -> bytes:
    """The bytes of a Request holding Step{handle, actions of `nbytes`
    bytes} that follow request_id and precede the actions' bytes: the body's
    tag and length, Step's handle and the actions' tag and length, as the
    Protobuf serializer writes them (fields of value 0 left out), so that
    request_id_bytes(id) + step_prefix(h, n) + actions is
    Request(request_id=id, step=Step(handle=h, actions=...)).SerializeToString()."""
    inner = (b"\x08" + _encode_varint(handle) if handle else b"") + \
        (b"\x12" + _encode_varint(nbytes) if nbytes else b"")
    return _STEP_TAG + _encode_varint(len(inner) + nbytes) + inner


_ID_BYTES = [b""] + [bytes((0x08, i)) for i in range(1, 0x80)]
_STEP_TAG = b"\x72"  # Request.step: field 14, length-delimited


# Info's fields as `_read_info` returns them
_NAMES = tuple(name for _, name, _ in _INFO_FIELDS)


def _read_info(buf: bytes, p: int, e: int) -> Tuple[Any, ...]:
    """The fields of the Info at buf[p:e] in Info's field order; the packed
    doubles as (offset, byte count), or None."""
    ac = hs = su = ar = seed = steps = 0
    state = teacher = applied = None
    if p < e and buf[p] == 0x08:
        ac, p = buf[p + 1], p + 2
    if p < e and buf[p] == 0x10:
        hs, p = buf[p + 1], p + 2
    if p < e and buf[p] == 0x18:
        su, p = buf[p + 1], p + 2
    if p < e and buf[p] == 0x20:
        ar, p = buf[p + 1], p + 2
    if p < e and buf[p] == 0x28:
        seed, p = _varint(buf, p + 1)
    if p < e and buf[p] == 0x30:
        steps, p = _varint(buf, p + 1)
    if p < e and buf[p] == 0x3A:
        size = buf[p + 1]
        if size < 0x80:  # a one-byte length: no call
            p += 2
        else:
            size, p = _varint(buf, p + 1)
        state, p = (p, size), p + size
    if p < e and buf[p] == 0x42:
        size = buf[p + 1]
        if size < 0x80:  # a one-byte length: no call
            p += 2
        else:
            size, p = _varint(buf, p + 1)
        teacher, p = (p, size) if size else None, p + size
    if p < e and buf[p] == 0x4A:
        size = buf[p + 1]
        if size < 0x80:  # a one-byte length: no call
            p += 2
        else:
            size, p = _varint(buf, p + 1)
        applied, p = (p, size) if size else None, p + size
    if p != e:
        raise _Slow  # unknown fields, another field order or multi-byte bools
    return ac, hs, su, ar, seed, steps, state, teacher, applied


def _doubles_at(buf: bytes, span: Optional[Tuple[int, int]]) -> np.ndarray:
    offset, size = span or (0, 0)
    if size % 8:
        raise _Slow
    return np.frombuffer(buf, dtype=_F8, count=size // 8, offset=offset).copy()


def _windows(B: np.ndarray, width: int) -> np.ndarray:
    """The read-only view of every `width` consecutive bytes of B, one row
    per start: B[pos] rows gathered without an index array."""
    windows = np.ndarray((len(B) - width + 1, width), np.uint8, B, 0, (1, 1))
    windows.flags.writeable = False
    return windows


def _gather(B: np.ndarray, data: np.ndarray, present: np.ndarray, size: int,
            count: int) -> np.ndarray:
    """Rows of size // 8 doubles at B[data] of the present envs, zero elsewhere."""
    if size % 8 or size == 0:
        raise _Slow
    if count == len(present):
        return _windows(B, size)[data].view(_F8)
    rows = _windows(B, size)[np.where(present, data, 0)].view(_F8)
    rows[~present] = 0.0
    return rows


def _row_columns(buf: bytes, rows: List[Tuple[Any, ...]]) -> Dict[str, Any]:
    """The raw columns of Infos read env by env."""
    n = len(rows)
    fields = list(zip(*rows))
    scalars = np.array(fields[:6], dtype=np.uint64)  # the bools, seeds and steps
    flags = scalars[:4] != 0
    raw: Dict[str, Tuple[np.ndarray, Optional[np.ndarray]]] = {
        name: (flags[k], None) for k, name in enumerate(_NAMES[:4])}
    raw["episode_seed"] = (scalars[4], None)
    raw["elapsed_steps"] = (scalars[5], None)
    for name, spans in zip(_NAMES[6:], fields[6:]):
        missing = spans.count(None)
        if missing == n:
            raw[name] = (np.zeros(n, dtype=bool), None)
            continue
        sizes = {s[1] for s in spans if s is not None}
        size = sizes.pop()
        if sizes or size % 8:
            raise _Slow  # ragged: the slow path's zero rows
        zero = bytes(size)
        data = bytearray().join([buf[s[0]:s[0] + size] if s else zero for s in spans])
        present = np.array([s is not None for s in spans], dtype=bool) if missing else \
            np.ones(n, dtype=bool)
        raw[name] = (np.frombuffer(data, dtype=_F8).reshape(n, size // 8), present)
    return raw


def _varints(B: np.ndarray, pos: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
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
    W = _windows(B, 10)[pos]
    last = W < 0x80
    nbytes = last.argmax(axis=1) + 1
    if np.count_nonzero(last[np.arange(len(pos)), nbytes - 1]) != len(pos):
        raise _Slow  # longer than 10 bytes
    digits = (W & 0x7F).astype(np.uint64) << _SHIFTS
    digits[_AR10 >= nbytes[:, None]] = 0
    return digits.sum(axis=1, dtype=np.uint64), nbytes


def _vector_columns(buf: bytes, starts: Any, ends: Any) -> Dict[str, Any]:
    """The raw columns of all envs' Infos at once, one cursor per env,
    field after field. A field read where there is none moves its cursor
    past the Info's end, which the final check catches."""
    n = len(starts)
    zero = len(buf)
    B = np.frombuffer(buf + _PAD_BYTES, dtype=np.uint8)  # read-only
    c = np.asarray(starts, dtype=np.int64)
    if _USE_TEMPLATE:
        raw = _template_columns(buf, B, c, np.asarray(ends, dtype=np.int64))
        if raw is not None:
            return raw
    raw: Dict[str, Tuple[np.ndarray, Optional[np.ndarray]]] = {}
    here = B[c]  # the tag under each cursor; tags only grow, so below `low` no env has one
    low = int(here.min())
    for tag, name, kind in _INFO_FIELDS:
        present = here == tag if tag >= low else None
        count = 0 if present is None else np.count_nonzero(present)
        if count == 0:
            raw[name] = (np.zeros(n, dtype=np.uint64 if kind == _VARINT else bool), None)
            continue
        full = count == n
        if kind == _BOOL:
            values = B[c + 1] != 0
            raw[name] = (values if full else values & present, present)
            c = c + (2 if full else 2 * present)
        else:
            # a varint: the value or the byte count of the packed doubles
            values, nbytes = _varints(B, c + 1 if full else np.where(present, c + 1, zero))
            c = c + (1 + nbytes if full else (1 + nbytes) * present)
            if kind == _VARINT:
                raw[name] = (values, present)
            else:
                size = int(values[present.argmax()])
                if np.count_nonzero(values != size) != n - count:
                    raise _Slow  # ragged: the slow path's zero rows
                raw[name] = (_gather(B, c, present, size, count), present)
                c = c + (size if full else size * present)
        here = B[c]
        low = int(here.min())
    if np.count_nonzero(c != np.asarray(ends, dtype=np.int64)):
        raise _Slow  # unknown fields, another field order or multi-byte bools
    return raw


def _columns(raw: Dict[str, Tuple[np.ndarray, Optional[np.ndarray]]],
             n: int) -> Dict[str, Tuple[np.ndarray, Optional[np.ndarray]]]:
    """The public columns from the raw per-field ones (values, presence)."""
    state, present = raw["state"]
    if present is None or np.count_nonzero(present) != n:
        raise _Slow  # envs without a state: the slow path's shapes
    out: Dict[str, Tuple[np.ndarray, Optional[np.ndarray]]] = {
        "action_clipped": (raw["action_clipped"][0], None),
        "episode_seed": (raw["episode_seed"][0], None),
        "elapsed_steps": (raw["elapsed_steps"][0].astype(np.int64), None),
        "state": (state, None)}
    has_success = raw["has_success"][0]
    if np.count_nonzero(has_success):
        out["success"] = (raw["success"][0] & has_success, has_success)
    autoreset = raw["autoreset"][0]
    if np.count_nonzero(autoreset):
        out["autoreset"] = (autoreset, autoreset.copy())
    for key in ("teacher_action", "applied_action"):
        values, present = raw[key]
        if present is not None and np.count_nonzero(present):
            out[key] = (values, present)
    return out


class Batch:
    """A decoded StepReply or ResetReply of n envs: `obs` (flat, n x obs_dim,
    row-major), `rewards`, `terminated`, `truncated` (None for a reset), and
    the Infos as `columns` (built on first use): `columns[name] = (values
    over envs, mask of the envs whose Info has the field, or None for all)`,
    in Info's field order, without the fields no env has (has_success is
    folded into success's mask). Every array is fresh and writable.
    A StepReply read from its bytes keeps the spans of rewards, terminated
    and truncated (checked) and builds their arrays on first use; outcome(i)
    reads env i's without them."""

    __slots__ = ("n", "obs", "_rewards", "_terminated", "_truncated", "_spans", "_columns",
                 "_buf", "_rows", "_kind")

    def __init__(self, n: int, obs: np.ndarray, rewards: Optional[np.ndarray],
                 terminated: Optional[np.ndarray], truncated: Optional[np.ndarray],
                 columns: Optional[Dict[str, Any]], buf: bytes = b"",
                 rows: Optional[List[Tuple[Any, ...]]] = None, kind: str = "step",
                 spans: Optional[Tuple[Tuple[int, int], ...]] = None) -> None:
        self.n, self.obs, self._rewards = n, obs, rewards
        self._terminated, self._truncated, self._spans = terminated, truncated, spans
        self._columns, self._buf, self._rows, self._kind = columns, buf, rows, kind

    @property
    def rewards(self) -> Optional[np.ndarray]:
        if self._rewards is None and self._spans is not None:
            self._rewards = _doubles_at(self._buf, self._spans[0])
        return self._rewards

    @property
    def terminated(self) -> Optional[np.ndarray]:
        if self._terminated is None and self._spans is not None:
            self._terminated = _bools_at(self._buf, self._spans[1])
        return self._terminated

    @property
    def truncated(self) -> Optional[np.ndarray]:
        if self._truncated is None and self._spans is not None:
            self._truncated = _bools_at(self._buf, self._spans[2])
        return self._truncated

    def outcome(self, i: int = 0) -> Tuple[float, bool, bool]:
        """(reward, terminated, truncated) of env i as Python values (a
        step's; IndexError where the arrays would raise it)."""
        spans = self._spans
        if spans is None or i < 0:
            return float(self.rewards[i]), bool(self.terminated[i]), bool(self.truncated[i])
        (rp, rs), (tp, ts), (up, us) = spans
        if i >= rs // 8 or i >= ts or i >= us:
            raise IndexError(f"env {i} of a reply of {rs // 8} rewards, {ts} terminated, "
                             f"{us} truncated")
        buf = self._buf
        return _unpack_f8(buf, rp + 8 * i)[0], buf[tp + i] == 1, buf[up + i] == 1

    @property
    def columns(self) -> Dict[str, Tuple[np.ndarray, Optional[np.ndarray]]]:
        if self._columns is None:  # from the rows read env by env (the whole reply in buf)
            try:
                self._columns = _columns(_row_columns(self._buf, self._rows or []), self.n)
            except _Slow:
                body = getattr(pb.Reply.FromString(self._buf), self._kind)
                self._columns = _slow_columns(body.infos)
        return self._columns

    def info(self, i: int = 0) -> Dict[str, Any]:
        """Env i's info as a dict: action_clipped, episode_seed (numpy
        uint64: seeds use all 64 bits), elapsed_steps, state (true,
        noise-free); success only on an episode's final step, autoreset,
        teacher_action and applied_action only when the server sent them."""
        if self._rows is not None:
            ac, hs, su, ar, seed, steps, state, teacher, applied = self._rows[i]
            out: Dict[str, Any] = {"action_clipped": bool(ac), "episode_seed": np.uint64(seed),
                                   "elapsed_steps": steps, "state": _doubles_at(self._buf, state)}
            if hs:
                out["success"] = bool(su)
            if ar:
                out["autoreset"] = True
            if teacher is not None:
                out["teacher_action"] = _doubles_at(self._buf, teacher)
            if applied is not None:
                out["applied_action"] = _doubles_at(self._buf, applied)
            return out
        out = {}
        for key, (values, mask) in self.columns.items():
            if mask is None or mask[i]:
                value = values[i]
                out[key] = value.copy() if values.ndim == 2 else \
                    value if key == "episode_seed" else value.item()
        return out

    def infos(self) -> Dict[str, Any]:
        """Gymnasium's vector info layout: key -> array over envs, '_key' ->
        the mask of the envs that have it."""
        out: Dict[str, Any] = {}
        for key, (values, mask) in self.columns.items():
            out[key] = values
            out["_" + key] = np.ones(self.n, dtype=bool) if mask is None else mask
        return out


def _info_run(buf: bytes, p: int, end: int, tag: int) -> Optional[Tuple[np.ndarray, ...]]:
    """(starts, ends) of the Infos filling buf[p:end] exactly, each a tag
    byte, a one-byte length and its bytes, found at once: every record start
    is a tag byte, then a length, then an Info field's tag, and its record
    ends at the next one. None if they are not (then they are walked one by
    one): a record of 128 bytes or more, or a start that only looks like one
    (about once in 300 replies of 256 envs)."""
    R = np.frombuffer(buf, dtype=np.uint8, count=end - p, offset=p)
    q = np.flatnonzero(R[:-2] == tag)
    nxt = q + 2 + R[q + 1]
    ok = (R[q + 1] < 0x80) & (nxt <= len(R)) & _INFO_TAG[R[q + 2]]
    ok[ok] = (nxt[ok] == len(R)) | (R[np.minimum(nxt[ok], len(R) - 1)] == tag)
    q, nxt = q[ok], nxt[ok]
    if len(q) == 0 or q[0] != 0 or nxt[-1] != len(R) or np.count_nonzero(q[1:] != nxt[:-1]):
        return None
    return p + q + 2, p + nxt


# the last split _info_run found: (start, end, tag, starts, ends, the record
# heads' positions and bytes (tag, one-byte length))
_LAST_SPLIT: List[Tuple[Any, ...]] = []


def _split(buf: bytes, p: int, end: int, tag: int) -> Optional[Tuple[np.ndarray, ...]]:
    """_info_run's split of buf[p:end], or the last one when the records'
    heads are at the same places again: each a tag and its record's
    one-byte length, chained from p to end, is the true split."""
    if _LAST_SPLIT:
        last = _LAST_SPLIT[0]
        if last[0] == p and last[1] == end and last[2] == tag and \
                np.frombuffer(buf, np.uint8)[last[5]].tobytes() == last[6]:
            return last[3], last[4]
    run = _info_run(buf, p, end, tag)
    if run is not None:
        starts, ends = run
        heads = np.empty(2 * len(starts), dtype=np.int64)
        heads[0::2], heads[1::2] = starts - 2, starts - 1
        starts.flags.writeable = ends.flags.writeable = False  # shared by the Batches
        _LAST_SPLIT[:] = [(p, end, tag, starts, ends, heads,
                           np.frombuffer(buf, np.uint8)[heads].tobytes())]
    return run


def _decode_body(buf: bytes, p: int, end: int, kind: str) -> Batch:
    """A StepReply (kind 'step') or ResetReply ('reset') at buf[p:end]."""
    # packed fields by tag; Infos' (start, end) of their bytes
    packed: Dict[int, Tuple[int, int]] = {}
    info_tag = 0x2A if kind == "step" else 0x12
    starts: Any = []
    ends: Any = []
    while p < end:
        tag = buf[p]
        p += 1
        if tag == info_tag:
            run = _split(buf, p - 1, end, tag) if end - p > _RUN_BYTES and not starts \
                else None
            if run is not None:
                starts, ends = run
                p = end
                continue
            while True:  # the run of Infos, one by one
                size = buf[p]
                if size < 0x80:
                    p += 1
                else:
                    size, p = _varint(buf, p)
                starts.append(p)
                p += size
                ends.append(p)
                if p >= end or buf[p] != info_tag:
                    break
                p += 1
        elif tag not in packed and (tag == 0x0A or (kind == "step" and tag in _STEP_PACKED)):
            size = buf[p]
            if size < 0x80:  # one byte: no call
                p += 1
            else:
                size, p = _varint(buf, p)
            packed[tag] = (p, size)
            p += size
        else:
            raise _Slow
    if p != end:
        raise _Slow
    n = len(starts)
    if n <= _ROWS_MAX:
        rows: Optional[List[Tuple[Any, ...]]] = [
            _read_info(buf, a, b) for a, b in zip(list(starts), list(ends))]
        columns = None if n else _slow_columns([])
    else:
        rows, columns = None, _columns(_vector_columns(buf, starts, ends), n)
    obs = _doubles_at(buf, packed.get(0x0A))
    if kind == "reset":
        return Batch(n, obs, None, None, None, columns, buf, rows, kind)
    spans = (packed.get(0x12, (0, 0)), packed.get(0x1A, (0, 0)), packed.get(0x22, (0, 0)))
    (_, rewards), (t, terminated), (u, truncated) = spans
    # the checks of the arrays built on first use: whole doubles, bools of 0 or 1
    if rewards % 8 or buf[t:t + terminated].translate(None, b"\x00\x01") or \
            buf[u:u + truncated].translate(None, b"\x00\x01"):
        raise _Slow
    return Batch(n, obs, None, None, None, columns, buf, rows, kind, spans)


def _bools_at(buf: bytes, span: Tuple[int, int]) -> np.ndarray:
    """Packed bools, each byte 0 or 1 (checked by _decode_body)."""
    offset, size = span
    return np.frombuffer(buf, dtype=bool, count=size, offset=offset).copy()


# ---------------------------------------------------------------- slow path

def _slow_columns(infos: Any) -> Dict[str, Tuple[np.ndarray, Optional[np.ndarray]]]:
    """The columns of Info messages read field by field (any encoding):
    arrays of a length other than the first env's are left zero."""
    n = len(infos)
    raw: Dict[str, Tuple[np.ndarray, Optional[np.ndarray]]] = {}
    for _, name, kind in _INFO_FIELDS:
        if kind == _DOUBLES:
            rows = [np.array(getattr(info, name), dtype=np.float64) for info in infos]
            present = np.array([len(r) > 0 for r in rows], dtype=bool)
            if name == "state":
                present = np.ones(n, dtype=bool)
            width = next((len(r) for r, p in zip(rows, present) if p), 0)
            values = np.zeros((n, width))
            for i, row in enumerate(rows):
                if present[i] and len(row) == width:
                    values[i] = row
            raw[name] = (values, present)
        else:
            dtype = bool if kind == _BOOL else np.uint64
            raw[name] = (np.array([getattr(info, name) for info in infos], dtype=dtype), None)
    return _columns(raw, n)


def _slow_batch(body: Any, kind: str) -> Batch:
    obs = np.array(body.obs, dtype=np.float64)
    columns = _slow_columns(body.infos)
    n = len(body.infos)
    if kind == "reset":
        return Batch(n, obs, None, None, None, columns)
    return Batch(n, obs, np.array(body.rewards, dtype=np.float64),
                 np.array(body.terminated, dtype=bool), np.array(body.truncated, dtype=bool),
                 columns)


class Reply:
    """pb.Reply's reading side, as Client uses it (request_id, HasField,
    error, WhichOneof, the body by name), with Step and Reset bodies decoded
    into `Batch`es. Other replies are the Protobuf message itself."""

    def __init__(self) -> None:
        self.request_id = 0
        self._kind: Optional[str] = None
        self._batch: Optional[Batch] = None
        self._message: Any = None

    def ParseFromString(self, buf: bytes) -> None:  # noqa: N802 - pb.Reply's name
        try:
            self._parse_fast(buf)
        except (_Slow, IndexError, ValueError):
            message = pb.Reply()
            message.ParseFromString(buf)  # raises DecodeError on bad bytes
            self.request_id = message.request_id
            self._message = message
            self._kind = message.WhichOneof("body")
            self._batch = None
            if self._kind in ("step", "reset") and not \
                    (message.HasField("error") and message.error.code != pb.Error.OK):
                self._batch = _slow_batch(getattr(message, self._kind), self._kind)

    def _parse_fast(self, buf: bytes) -> None:
        """request_id and one Step or Reset body, nothing else."""
        p, end, kind = 0, len(buf), None
        request_id = 0
        while p < end:
            tag = buf[p]
            p += 1
            if tag == 0x08:
                request_id, p = _varint(buf, p)
            elif tag in _BODY_TAGS and kind is None:
                kind = _BODY_TAGS[tag]
                size, p = _varint(buf, p)
                body = (p, p + size)
                p += size
            else:
                raise _Slow
        if kind is None or p != end:
            raise _Slow
        self._batch = _decode_body(buf, body[0], body[1], kind)
        self.request_id, self._kind, self._message = request_id, kind, None

    def batch(self, kind: str) -> Optional[Batch]:
        """The body if it is a `kind` ('step' or 'reset') read by the fast
        path (so without an error), else None: then ask as of a pb.Reply."""
        return self._batch if self._message is None and self._kind == kind else None

    def HasField(self, name: str) -> bool:  # noqa: N802
        return self._message is not None and self._message.HasField(name)

    def WhichOneof(self, name: str) -> Optional[str]:  # noqa: N802
        return self._kind if self._message is None else self._message.WhichOneof(name)

    def __getattr__(self, name: str) -> Any:
        fields = self.__dict__
        if name == fields.get("_kind") and fields.get("_batch") is not None:
            return fields["_batch"]
        message = fields.get("_message")
        if message is None:
            raise AttributeError(name)
        return getattr(message, name)


# the layout-template reader of many envs' Infos (imported last: it uses the above)
from demogym._template import _template, _template_columns  # noqa: E402,F401
