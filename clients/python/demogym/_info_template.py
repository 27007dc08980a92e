"""The layout-template reader of many envs' Infos (the reply reader's fast
path for many envs, docs/design.md §2.9), over Info's rows
(demogym._field_layout.INFO): it reads Infos whose fields run bools, then
varints, then packed doubles in field-number order (else it gives way).

Env 0's Info gives the template: its bools at fixed offsets from the start
of every record, its packed doubles' tags and lengths at fixed offsets from
the end; every record is checked against it with one strided view each,
and the optional varints between (episode_seed, elapsed_steps) are read
with one cursor per env, or, when their tags and byte counts are where
they were in the last reply, with one gather. A record that differs sends
the reply to demogym._info_readers' cursors (field by field).
"""
from __future__ import annotations

from typing import Any, Dict, List, Optional, Tuple

import numpy as np

from demogym._field_layout import BOOL, DOUBLES, INFO, VARINT_KINDS
from demogym._gym_info import DROPPED_WHEN_FALSE, EVERY_ENV
from demogym._wire_bytes import F8, PAD, Slow, varint, varints, windows

_KIND_OF_TAG = {f.tag: f.kind for f in INFO}
_STATE_TAG = next(f.tag for f in INFO if f.name == EVERY_ENV)
_VARINT_TAGS = tuple(f.tag for f in INFO if f.kind in VARINT_KINDS and f.kind != BOOL)
# the template's order: the bools, then the varints, then the packed doubles
_GROUP = {BOOL: 0, DOUBLES: 2}
_FITS = [_GROUP.get(f.kind, 1) for f in INFO] == sorted(_GROUP.get(f.kind, 1) for f in INFO)


def _layout(buf: bytes, p: int, e: int) -> Tuple[Tuple[int, int, int, int], ...]:
    """The fields of the Info at buf[p:e] as (tag, offset of the tag and of
    the value from p, value bytes), in field-number order, each once, bools
    of one byte and packed doubles of whole, nonzero doubles (else Slow)."""
    out = []
    start, last = p, 0
    while p < e:
        tag = buf[p]
        kind = _KIND_OF_TAG.get(tag)
        if tag <= last or kind is None:
            raise Slow
        last = tag
        if kind == DOUBLES:  # packed doubles: a length, then the bytes
            size, q = varint(buf, p + 1)
            if size % 8 or size == 0:
                raise Slow
            out.append((tag, p - start, q - start, size))
            p = q + size
        else:
            q = p + 1
            while q < e and buf[q] >= 0x80:
                q += 1
            if kind == BOOL and q != p + 1:
                raise Slow  # a multi-byte bool
            out.append((tag, p - start, p + 1 - start, q - p))
            p = q + 1
    if p != e:
        raise Slow
    return tuple(out)


# head bytes, mask, values; tail bytes, the tail's checked columns (tags, lengths) and their bytes;
# fields (tag, offset, value offset, size)
# of the head and tail, offsets from the start of each
_Template = Tuple[int, np.ndarray, np.ndarray, int, np.ndarray, np.ndarray, Tuple[Any, ...]]
_TEMPLATES: Dict[Tuple[Any, ...], Optional[_Template]] = {}


def template(buf: bytes, p: int, e: int) -> Optional[_Template]:
    """The layout template of Infos with the bools and packed doubles of
    the one at buf[p:e]: the head (the bools, at fixed offsets from the
    record's start: bytes & mask == values) and the tail (the packed
    doubles' tags and lengths, at fixed offsets from the record's end);
    the varints between them may differ. None without state or in
    another layout."""
    if not _FITS:
        return None
    try:
        fields = _layout(buf, p, e)
    except Slow:
        return None
    key = tuple(f if _KIND_OF_TAG[f[0]] == DOUBLES else f[0] for f in fields
                if f[0] not in _VARINT_TAGS)
    if key in _TEMPLATES:
        return _TEMPLATES[key]
    found: Optional[_Template] = None
    bools = [f for f in fields if _KIND_OF_TAG[f[0]] == BOOL]
    doubles = [f for f in fields if _KIND_OF_TAG[f[0]] == DOUBLES]
    if doubles and doubles[0][0] == _STATE_TAG:
        head = 2 * len(bools)
        hmask, hvalue = np.full(head, 0xFF, np.uint8), np.zeros(head, np.uint8)
        for tag, at, _, _ in bools:  # a bool: its tag, a one-byte value
            hvalue[at], hmask[at + 1] = tag, 0x80
        tail0 = doubles[0][1]
        tail = e - p - tail0
        tmask, tvalue = np.zeros(tail, np.uint8), np.zeros(tail, np.uint8)
        for _, at, value_at, _ in doubles:
            tmask[at - tail0:value_at - tail0] = 0xFF
            tvalue[at - tail0:value_at - tail0] = np.frombuffer(
                buf, np.uint8, value_at - at, p + at)
        tcols = np.flatnonzero(tmask)  # the tags' and lengths' bytes
        found = (head, hmask, hvalue, tail, tcols, tvalue[tcols], tuple(bools) + tuple(
            (tag, at - tail0, value_at - tail0, size) for tag, at, value_at, size in doubles))
    if len(_TEMPLATES) < 64:
        _TEMPLATES[key] = found
    return found


def _tails(B: np.ndarray, starts: np.ndarray, ends: np.ndarray,
           found: _Template) -> Optional[np.ndarray]:
    """Each record's tail (its last `tail` bytes, one strided view), or None
    where a record is shorter or its packed doubles' tags and lengths differ
    from the template's."""
    tail, tcols, tvalue = found[3], found[4], found[5]
    if np.count_nonzero(ends - starts < tail):
        return None
    Tw = windows(B, tail)[ends - tail]
    return None if np.count_nonzero(Tw[:, tcols] != tvalue) else Tw


def template_columns(buf: bytes, B: np.ndarray, starts: np.ndarray,
                      ends: np.ndarray) -> Optional[Dict[str, Any]]:
    """The raw columns of Infos that all have env 0's bools and packed
    doubles, read with a few strided views: the bools at fixed offsets from
    each record's start, the packed doubles at fixed offsets from its end,
    the varints between them with one cursor per env. None if an Info
    differs from the template (then demogym._info_readers walks them)."""
    found = template(buf, int(starts[0]), int(ends[0]))
    if found is None:
        return None
    head, hmask, hvalue, tail, fields = found[0], found[1], found[2], found[3], found[6]
    n = len(starts)
    Tw = _tails(B, starts, ends, found)
    if Tw is None:
        return None
    Hw = windows(B, head)[starts] if head else None
    if Hw is not None and np.count_nonzero((Hw & hmask) != hvalue):
        return None
    middle = _middle_varints(B, starts, ends, head, tail, found)
    if middle is None:
        return None
    raw: Dict[str, Tuple[np.ndarray, Optional[np.ndarray]]] = {}
    by_tag = {f[0]: f for f in fields}
    for row in INFO:
        field = by_tag.get(row.tag)
        if row.tag in middle:
            raw[row.name] = (middle[row.tag], None)
        elif field is None:
            # a column demogym._gym_info does not give when false may be shared
            raw[row.name] = (_absent(n) if row.name in DROPPED_WHEN_FALSE else
                             np.zeros(n, dtype=bool), None)
        elif row.kind == BOOL:
            raw[row.name] = (Hw[:, field[2]] != 0, None)
        else:
            rows = Tw[:, field[2]:field[2] + field[3]].copy().view(F8)
            raw[row.name] = (rows, _absent(n, True) if row.name == EVERY_ENV else
                             np.ones(n, dtype=bool))
    return raw


def template_states(buf: bytes, starts: np.ndarray, ends: np.ndarray) -> Optional[np.ndarray]:
    """The true states of the Infos at buf[starts[i]:ends[i]] as the rows of
    one fresh array, read with one strided view where every record's packed
    doubles have the tags and lengths of the first one's template (the state
    at a fixed offset from each record's end); None where one differs (or
    the first is in another layout)."""
    found = template(buf, int(starts[0]), int(ends[0]))
    if found is None:
        return None
    Tw = _tails(np.frombuffer(buf, dtype=np.uint8), starts, ends, found)
    if Tw is None:
        return None
    _, _, at, size = next(f for f in found[6] if f[0] == _STATE_TAG)
    return Tw[:, at:at + size].copy().view(F8)


_ABSENT: Dict[Tuple[int, bool], np.ndarray] = {}


def _absent(n: int, value: bool = False) -> np.ndarray:
    """A shared read-only array of n `value`s, for the raw columns that
    _columns reads but does not return (absent flags, state's presence)."""
    out = _ABSENT.get((n, value))
    if out is None:
        out = np.full(n, value, dtype=bool)
        out.flags.writeable = False
        if len(_ABSENT) < 16:
            _ABSENT[(n, value)] = out
    return out


# the varints' layout last read by _middle_varints: (starts, template, positions of
# their tags and bytes, mask, expected bytes & mask, tag count, shifts, offsets, fields)
_LAST_MIDDLE: List[Tuple[Any, ...]] = []


def _middle_varints(B: np.ndarray, starts: np.ndarray, ends: np.ndarray, head: int,
                    tail: int, template: Any) -> Optional[Dict[int, np.ndarray]]:
    """The values by tag of the optional varints (episode_seed, elapsed_steps) between each
    record's head and tail, read with one cursor per env; None unless
    they fill that space exactly. The last layout (each tag's place, each
    varint's bytes) is reused where the split, the template, the tags and
    the bytes' continuation bits are the same again."""
    n = len(starts)
    if _LAST_MIDDLE:
        last = _LAST_MIDDLE[0]
        if last[0] is starts and last[1] is template:
            _, _, where, mask, expected, k, shifts, offsets, fields = last
            G = B[where]
            if (G & mask).tobytes() == expected:
                sums = np.add.reduceat((G[k:] & 0x7F).astype(np.uint64) << shifts, offsets)
                out = []
                for envs, slots in fields:
                    if envs is None:
                        out.append(sums[slots])
                    else:
                        values = np.zeros(n, dtype=np.uint64)
                        values[envs] = sums[slots]
                        out.append(values)
                return dict(zip(_VARINT_TAGS, out))
    c = starts + head
    first = B[c]  # a varint's tag, or the tail (no varints): else give up before reading
    fits = c == ends - tail
    for tag in _VARINT_TAGS:
        fits |= first == tag
    if np.count_nonzero(~fits):
        return None
    zero = len(B) - PAD  # a zero byte in B's padding: the value of an absent varint
    out, found = [], []
    for tag in _VARINT_TAGS:  # optional in every env: present where its tag is under the cursor
        present = B[c] == tag
        count = np.count_nonzero(present)
        if count == n:
            values, nbytes = varints(B, c + 1)
            found.append((tag, None, c, nbytes))
            c = c + 1 + nbytes
        elif count:
            values, nbytes = varints(B, np.where(present, c + 1, zero))
            envs = np.flatnonzero(present)
            found.append((tag, envs, c[envs], nbytes[envs]))
            c = c + (1 + nbytes) * present
        else:
            values = np.zeros(n, dtype=np.uint64)
            found.append((tag, np.zeros(0, dtype=np.int64), c[:0], np.zeros(0, dtype=np.int64)))
        out.append(values)
    if np.count_nonzero(c != ends - tail):
        return None
    _remember_middle(B, starts, template, found)
    return dict(zip(_VARINT_TAGS, out))


def _remember_middle(B: np.ndarray, starts: np.ndarray, template: Any,
                     found: List[Tuple[int, Optional[np.ndarray], np.ndarray, np.ndarray]]
                     ) -> None:
    """Keeps the varints' layout read by _middle_varints (each field's tag
    places and byte counts, of its envs or of all) for the next reply."""
    tags = np.concatenate([c for _, _, c, _ in found])
    lengths = np.concatenate([nb for _, _, _, nb in found]).astype(np.int64)
    k = len(tags)
    if k == 0:
        return
    offsets = np.cumsum(lengths) - lengths
    within = np.arange(int(lengths.sum())) - np.repeat(offsets, lengths)
    where = np.concatenate([tags, np.repeat(tags + 1, lengths) + within])
    mask = np.concatenate([np.full(k, 0xFF, np.uint8), np.full(len(within), 0x80, np.uint8)])
    fields, slot = [], 0
    for _, envs, c, _ in found:
        fields.append((envs, np.arange(slot, slot + len(c))))
        slot += len(c)
    _LAST_MIDDLE[:] = [(starts, template, where, mask, (B[where] & mask).tobytes(), k,
                        (7 * within).astype(np.uint64), offsets, tuple(fields))]
