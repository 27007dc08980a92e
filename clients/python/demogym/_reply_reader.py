"""Step and Reset replies read straight from their wire bytes with numpy
(docs/design.md §2.9), over the rows of demogym._field_layout.

A StepReply of n envs holds packed `obs`, `rewards`, `terminated`,
`truncated` (read with one numpy.frombuffer each) and n `Info` messages.
The Infos are found at receipt (those of many envs split at once:
_info_run) and read only when asked: one env's info alone, or the columns
of all, env by env for a few envs (up to _ROWS_MAX), for all envs together
for more (demogym._info_readers.vector_columns).
Anything else a valid encoder may write (unpacked repeated fields, other
field orders, unknown fields, ragged arrays, an error) takes the slow path,
the Protobuf runtime's own parser, with the same result. The infos go out
as Gymnasium's (demogym._gym_info).

`Reply` stands in for `pb.Reply` in `Client._try_once` (Client.reply_type):
Step and Reset bodies become `Batch`es, every other reply is the Protobuf
message itself.
"""
from __future__ import annotations

import struct
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

from demogym import _gym_info
from demogym._field_layout import (BOOLS, DOUBLES, INFO, MESSAGES, RESET_REPLY, STEP_REPLY,
                                   by_name, field_tag)
from demogym._info_readers import INFO_TAG, read_info, row_columns, slow_columns, vector_columns
from demogym._info_template import template_states
from demogym._proto import pb
from demogym._wire_bytes import F8, Slow, varint

_unpack_f8 = struct.Struct("<d").unpack_from
_ROWS_MAX = 64  # Infos of at most this many envs are read env by env
_RUN_BYTES = 512  # Infos taking more bytes are split at once (_info_run)
# Reply's fields read here: request_id and the bodies decoded into Batches
_STATE_AT = next(i for i, f in enumerate(INFO) if f.name == _gym_info.EVERY_ENV)
_REQUEST_ID_TAG = field_tag(pb.Reply.DESCRIPTOR, "request_id")
_BODY_TAGS = {field_tag(pb.Reply.DESCRIPTOR, kind): kind for kind in ("reset", "step")}


class _Body:
    """A body's rows as the reader uses them: the Infos' tag, the packed
    arrays by tag, and the tags of StepReply's outcome arrays."""

    def __init__(self, rows: Any) -> None:
        named = by_name(rows)
        self.info_tag = next(f.tag for f in rows if f.kind == MESSAGES)
        self.packed = {f.tag: f.name for f in rows if f.kind in (DOUBLES, BOOLS)}
        self.obs_tag = named["obs"].tag
        # a step's outcome arrays, kept as spans (a reset has none: tag 0, never read)
        self.rewards_tag, self.terminated_tag, self.truncated_tag = (
            named[name].tag if name in named else 0
            for name in ("rewards", "terminated", "truncated"))


_BODIES = {"step": _Body(STEP_REPLY), "reset": _Body(RESET_REPLY)}
_NO_SPAN = (0, 0)


def _doubles_at(buf: bytes, span: Optional[Tuple[int, int]]) -> np.ndarray:
    offset, size = span or (0, 0)
    if size % 8:
        raise Slow
    return np.frombuffer(buf, dtype=F8, count=size // 8, offset=offset).copy()


class Batch:
    """A decoded StepReply or ResetReply of n envs: `obs` (flat, n x obs_dim,
    row-major), `rewards`, `terminated`, `truncated` (None for a reset), and
    the Infos as `columns` (built on first use): `columns[name] = (values
    over envs, mask of the envs whose Info has the field, or None for all)`,
    as demogym._gym_info gives them (without the fields no env has;
    has_success folded into success's mask). Every array is fresh and writable.
    A StepReply read from its bytes keeps the spans of rewards, terminated
    and truncated (checked) and builds their arrays on first use; outcome(i)
    reads env i's without them. The Infos are kept as their (start, end) in
    buf and read when asked: info(i) reads env i's alone, states(envs) the
    true states of a few, columns all of them."""

    __slots__ = ("n", "obs", "_rewards", "_terminated", "_truncated", "_spans", "_columns",
                 "_buf", "_rows", "_kind", "_info_spans")

    def __init__(self, n: int, obs: np.ndarray, rewards: Optional[np.ndarray],
                 terminated: Optional[np.ndarray], truncated: Optional[np.ndarray],
                 columns: Optional[Dict[str, Any]], buf: bytes = b"", kind: str = "step",
                 spans: Optional[Tuple[Tuple[int, int], ...]] = None,
                 info_spans: Optional[Tuple[Any, Any]] = None) -> None:
        self.n, self.obs, self._rewards = n, obs, rewards
        self._terminated, self._truncated, self._spans = terminated, truncated, spans
        self._columns, self._buf, self._kind = columns, buf, kind
        self._info_spans = info_spans  # the Infos' (starts, ends), read when asked
        self._rows: Optional[List[List[Any]]] = None  # every Info's fields, once read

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
        if self._columns is None:  # from the Infos' bytes (the whole reply in buf)
            try:
                if self.n <= _ROWS_MAX or self._info_spans is None:  # env by env
                    raw = row_columns(self._buf, self._all_rows())
                else:  # all envs at once
                    raw = vector_columns(self._buf, *self._info_spans)
                self._columns = _gym_info.columns(raw, self.n)
            except (Slow, IndexError):
                body = getattr(pb.Reply.FromString(self._buf), self._kind)
                self._columns = slow_columns(body.infos)
        return self._columns

    def _all_rows(self) -> List[List[Any]]:
        """Every env's Info fields (read_info), read on first use."""
        if self._rows is None:
            starts, ends = self._info_spans or ([], [])
            self._rows = [read_info(self._buf, a, b) for a, b in zip(starts, ends)]
        return self._rows

    def _row(self, i: int) -> Optional[List[Any]]:
        """Env i's Info fields read from the bytes, or None where the
        columns must answer (no spans kept, or a layout read_info leaves to
        the Protobuf runtime); IndexError for an env the reply lacks."""
        if self._rows is not None:
            return self._rows[i]
        if self._info_spans is None:
            return None
        starts, ends = self._info_spans
        a, b = int(starts[i]), int(ends[i])
        try:
            return read_info(self._buf, a, b)
        except (Slow, IndexError):
            return None

    def info(self, i: int = 0) -> Dict[str, Any]:
        """Env i's info as a dict: action_clipped, episode_seed (numpy
        uint64: seeds use all 64 bits), elapsed_steps, state (true,
        noise-free); success only on an episode's final step, autoreset,
        teacher_action and applied_action only when the server sent them."""
        row = self._row(i)
        if row is not None:
            buf = self._buf
            return _gym_info.info_of(row, lambda span: _doubles_at(buf, span))
        return _gym_info.info_at(self.columns, i)

    def states(self, envs: np.ndarray) -> np.ndarray:
        """info(i)["state"] of the envs i in `envs` as the rows of one
        array (len(envs), state_dim), without the dicts."""
        if self._info_spans is not None and self._columns is None and len(envs):
            starts, ends = (np.asarray(a, dtype=np.int64)[envs] for a in self._info_spans)
            fast = template_states(self._buf, starts, ends)  # one strided view
            if fast is not None:
                return fast
            rows = [self._row(int(i)) for i in envs]
            spans = [None if r is None else r[_STATE_AT] for r in rows]
            if spans and None not in spans and len({s[1] for s in spans}) == 1 and \
                    spans[0][1] % 8 == 0:
                buf = self._buf
                data = bytearray().join([buf[a:a + size] for a, size in spans])  # writable
                return np.frombuffer(data, dtype=F8).reshape(len(spans), -1)
        return np.stack([self.info(int(i))[_gym_info.EVERY_ENV] for i in envs])

    def infos(self) -> Dict[str, Any]:
        """Gymnasium's vector info layout: key -> array over envs, '_key' ->
        the mask of the envs that have it."""
        return _gym_info.vector_infos(self.columns, self.n)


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
    ok = (R[q + 1] < 0x80) & (nxt <= len(R)) & INFO_TAG[R[q + 2]]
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
    layout = _BODIES[kind]
    packed: Dict[int, Tuple[int, int]] = {}
    info_tag = layout.info_tag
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
                    size, p = varint(buf, p)
                starts.append(p)
                p += size
                ends.append(p)
                if p >= end or buf[p] != info_tag:
                    break
                p += 1
        elif tag not in packed and tag in layout.packed:
            size = buf[p]
            if size < 0x80:  # one byte: no call
                p += 1
            else:
                size, p = varint(buf, p)
            packed[tag] = (p, size)
            p += size
        else:
            raise Slow
    if p != end:
        raise Slow
    n = len(starts)
    info_spans = (starts, ends)  # the Infos, read when asked (Batch.columns, Batch.info)
    columns = None if n else slow_columns([])
    obs = _doubles_at(buf, packed.get(layout.obs_tag))
    if kind == "reset":
        return Batch(n, obs, None, None, None, columns, buf, kind, None, info_spans)
    spans = (packed.get(layout.rewards_tag, _NO_SPAN), packed.get(layout.terminated_tag, _NO_SPAN),
             packed.get(layout.truncated_tag, _NO_SPAN))
    (_, rewards), (t, terminated), (u, truncated) = spans
    # the checks of the arrays built on first use: whole doubles, bools of 0 or 1
    if rewards % 8 or buf[t:t + terminated].translate(None, b"\x00\x01") or \
            buf[u:u + truncated].translate(None, b"\x00\x01"):
        raise Slow
    return Batch(n, obs, None, None, None, columns, buf, kind, spans, info_spans)


def _bools_at(buf: bytes, span: Tuple[int, int]) -> np.ndarray:
    """Packed bools, each byte 0 or 1 (checked by _decode_body)."""
    offset, size = span
    return np.frombuffer(buf, dtype=bool, count=size, offset=offset).copy()


def _slow_batch(body: Any, kind: str) -> Batch:
    obs = np.array(body.obs, dtype=np.float64)
    columns = slow_columns(body.infos)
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
        except (Slow, IndexError, ValueError):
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
            if tag == _REQUEST_ID_TAG:
                request_id, p = varint(buf, p)
            elif tag in _BODY_TAGS and kind is None:
                kind = _BODY_TAGS[tag]
                size, p = varint(buf, p)
                body = (p, p + size)
                p += size
            else:
                raise Slow
        if kind is None or p != end:
            raise Slow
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


