"""The layout-template reader of many envs' Infos (demogym._wire's fast
path for more than _ROWS_MAX envs, docs/design.md §2).

Env 0's Info gives the template: its bools at fixed offsets from the start
of every record, its packed doubles' tags and lengths at fixed offsets from
the end; every record is checked against it with one strided view each,
and the optional varints between (episode_seed, elapsed_steps) are read
with one cursor per env, or, when their tags and byte counts are where
they were in the last reply, with one gather. A record that differs sends
the reply to `_vector_columns` (field by field).
"""
from __future__ import annotations

from typing import Any, Dict, List, Optional, Tuple

import numpy as np

from demogym._wire import (_BOOL, _F8, _INFO_FIELDS, _INFO_TAG, _PAD, _VARINT, _Slow, _varint,
                           _varints, _windows)

def _layout(buf: bytes, p: int, e: int) -> Tuple[Tuple[int, int, int, int], ...]:
    """The fields of the Info at buf[p:e] as (tag, offset of the tag and of
    the value from p, value bytes), in field-number order, each once, bools
    of one byte and packed doubles of whole, nonzero doubles (else _Slow)."""
    out = []
    start, last = p, 0
    while p < e:
        tag = buf[p]
        if tag <= last or not _INFO_TAG[tag]:
            raise _Slow
        last = tag
        if tag & 7 == 2:  # packed doubles: a length, then the bytes
            size, q = _varint(buf, p + 1)
            if size % 8 or size == 0:
                raise _Slow
            out.append((tag, p - start, q - start, size))
            p = q + size
        else:
            q = p + 1
            while q < e and buf[q] >= 0x80:
                q += 1
            if tag < 0x28 and q != p + 1:
                raise _Slow  # a multi-byte bool
            out.append((tag, p - start, p + 1 - start, q - p))
            p = q + 1
    if p != e:
        raise _Slow
    return tuple(out)


# head bytes, mask, values; tail bytes, the tail's checked columns (tags, lengths) and their bytes;
# fields (tag, offset, value offset, size)
# of the head and tail, offsets from the start of each
_Template = Tuple[int, np.ndarray, np.ndarray, int, np.ndarray, np.ndarray, Tuple[Any, ...]]
_TEMPLATES: Dict[Tuple[Any, ...], Optional[_Template]] = {}


def _template(buf: bytes, p: int, e: int) -> Optional[_Template]:
    """The layout template of Infos with the bools and packed doubles of
    the one at buf[p:e]: the head (the bools, at fixed offsets from the
    record's start: bytes & mask == values) and the tail (the packed
    doubles' tags and lengths, at fixed offsets from the record's end);
    the varints between them may differ. None without state or in
    another layout."""
    try:
        fields = _layout(buf, p, e)
    except _Slow:
        return None
    key = tuple(f if f[0] & 7 == 2 else f[0] for f in fields if f[0] not in (0x28, 0x30))
    if key in _TEMPLATES:
        return _TEMPLATES[key]
    template: Optional[_Template] = None
    bools = [f for f in fields if f[0] < 0x28]
    doubles = [f for f in fields if f[0] & 7 == 2]
    if doubles and doubles[0][0] == 0x3A:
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
        template = (head, hmask, hvalue, tail, tcols, tvalue[tcols], tuple(bools) + tuple(
            (tag, at - tail0, value_at - tail0, size) for tag, at, value_at, size in doubles))
    if len(_TEMPLATES) < 64:
        _TEMPLATES[key] = template
    return template


def _template_columns(buf: bytes, B: np.ndarray, starts: np.ndarray,
                      ends: np.ndarray) -> Optional[Dict[str, Any]]:
    """The raw columns of Infos that all have env 0's bools and packed
    doubles, read with a few strided views: the bools at fixed offsets from
    each record's start, the packed doubles at fixed offsets from its end,
    the varints between them with one cursor per env. None if an Info
    differs from the template (then _vector_columns walks them)."""
    template = _template(buf, int(starts[0]), int(ends[0]))
    if template is None:
        return None
    head, hmask, hvalue, tail, tcols, tvalue, fields = template
    n = len(starts)
    Tw = _windows(B, tail)[ends - tail]
    if np.count_nonzero(Tw[:, tcols] != tvalue):
        return None
    Hw = _windows(B, head)[starts] if head else None
    if Hw is not None and np.count_nonzero((Hw & hmask) != hvalue):
        return None
    varints = _middle_varints(B, starts, ends, head, tail, template)
    if varints is None:
        return None
    raw: Dict[str, Tuple[np.ndarray, Optional[np.ndarray]]] = {}
    by_tag = {f[0]: f for f in fields}
    for tag, name, kind in _INFO_FIELDS:
        field = by_tag.get(tag)
        if kind == _VARINT:
            raw[name] = (varints[tag == 0x30], None)
        elif field is None:
            # only action_clipped's array is returned (see _columns)
            raw[name] = (np.zeros(n, dtype=bool) if tag == 0x08 else _absent(n), None)
        elif kind == _BOOL:
            raw[name] = (Hw[:, field[2]] != 0, None)
        else:
            rows = Tw[:, field[2]:field[2] + field[3]].copy().view(_F8)
            raw[name] = (rows, _absent(n, True) if tag == 0x3A else np.ones(n, dtype=bool))
    return raw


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
                    tail: int, template: Any) -> Optional[Tuple[np.ndarray, np.ndarray]]:
    """(episode seeds, elapsed steps) of the optional varints between each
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
                return out[0], out[1]
    c = starts + head
    first = B[c]  # a varint's tag, or the tail (no varints): else give up before reading
    if np.count_nonzero((first != 0x28) & (first != 0x30) & (c != ends - tail)):
        return None
    zero = len(B) - _PAD  # a zero byte in B's padding: the value of an absent varint
    out, found = [], []
    for tag in (0x28, 0x30):  # optional in every env: present where its tag is under the cursor
        present = B[c] == tag
        count = np.count_nonzero(present)
        if count == n:
            values, nbytes = _varints(B, c + 1)
            found.append((tag, None, c, nbytes))
            c = c + 1 + nbytes
        elif count:
            values, nbytes = _varints(B, np.where(present, c + 1, zero))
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
    return out[0], out[1]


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
