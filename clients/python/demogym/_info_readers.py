"""Info messages read from a StepReply's or ResetReply's bytes (docs/design.md
§2.9), field by field over Info's rows (demogym._field_layout.INFO): env by
env (read_info, for a few envs), for all envs at once with one cursor per
env (vector_columns, after the layout template of demogym._info_template),
and from parsed messages (slow_columns, any encoding). Each gives the raw
columns demogym._gym_info maps to Gymnasium's infos: name -> (values over
envs, presence or None); bools as bool arrays, varints as uint64, packed
doubles as rows of zeros where absent. Bytes in another layout raise Slow."""
from __future__ import annotations

from typing import Any, Callable, Dict, List, Optional, Tuple

import numpy as np

from demogym import _gym_info
from demogym._field_layout import BOOL, DOUBLES, INFO, VARINT_KINDS
from demogym._info_template import template_columns
from demogym._wire_bytes import F8, PAD_BYTES, Slow, varint, varints, windows

Raw = Dict[str, Tuple[np.ndarray, Optional[np.ndarray]]]

_INFO_READ = tuple((f.tag, f.name, f.kind) for f in INFO)
INFO_TAG = np.zeros(256, dtype=bool)  # the bytes that can start an Info's field
INFO_TAG[[f.tag for f in INFO]] = True
_SCALARS = [i for i, f in enumerate(INFO) if f.kind != DOUBLES]  # bools and varints


def _read_info_source() -> str:
    """The source of read_info: one block per row of Info, in field-number
    order (the order serializers write), straight-line for speed."""
    lines = ["def read_info(buf, p, e):",
             "    " + ", ".join(f"v{i}" for i in range(len(INFO))) + " = " +
             ", ".join("None" if f.kind == DOUBLES else "0" for f in INFO)]
    for i, f in enumerate(INFO):
        lines.append(f"    if p < e and buf[p] == {f.tag}:  # {f.name}")
        if f.kind == BOOL:
            lines.append(f"        v{i}, p = buf[p + 1], p + 2")
        elif f.kind in VARINT_KINDS:
            lines.append(f"        v{i}, p = varint(buf, p + 1)")
        else:
            lines += ["        size = buf[p + 1]",
                      "        if size < 0x80:  # a one-byte length: no call",
                      "            p += 2",
                      "        else:",
                      "            size, p = varint(buf, p + 1)",
                      f"        v{i}, p = (p, size) if size else None, p + size"]
    lines += ["    if p != e:",
              "        raise Slow  # unknown fields, another field order or multi-byte bools",
              "    return [" + ", ".join(f"v{i}" for i in range(len(INFO))) + "]"]
    return "\n".join(lines) + "\n"


def _compile_read_info() -> Callable[[bytes, int, int], List[Any]]:
    scope: Dict[str, Any] = {"varint": varint, "Slow": Slow}
    exec(compile(_read_info_source(), "<demogym._info_readers.read_info>", "exec"), scope)
    return scope["read_info"]


# read_info(buf, p, e): the fields of the Info at buf[p:e] as a list in
# Info's row order: bools and varints as ints (0 when absent), packed
# doubles as (offset, byte count), None when absent
read_info = _compile_read_info()


def row_columns(buf: bytes, rows: List[List[Any]]) -> Raw:
    """The raw columns of Infos read env by env (read_info)."""
    n = len(rows)
    fields = list(zip(*rows)) if n else [()] * len(INFO)
    scalars = np.array([fields[i] for i in _SCALARS], dtype=np.uint64).reshape(-1, n)
    flags = scalars != 0
    raw: Raw = {}
    for j, i in enumerate(_SCALARS):
        _, name, kind = _INFO_READ[i]
        raw[name] = (flags[j] if kind == BOOL else scalars[j], None)
    for (_, name, kind), spans in zip(_INFO_READ, fields):
        if kind != DOUBLES:
            continue
        missing = spans.count(None)
        if missing == n:
            raw[name] = (np.zeros(n, dtype=bool), None)
            continue
        sizes = {s[1] for s in spans if s is not None}
        size = sizes.pop()
        if sizes or size % 8:
            raise Slow  # ragged: the slow path's zero rows
        zero = bytes(size)
        data = bytearray().join([buf[s[0]:s[0] + size] if s else zero for s in spans])
        present = np.array([s is not None for s in spans], dtype=bool) if missing else \
            np.ones(n, dtype=bool)
        raw[name] = (np.frombuffer(data, dtype=F8).reshape(n, size // 8), present)
    return raw


def _gather(B: np.ndarray, data: np.ndarray, present: np.ndarray, size: int,
            count: int) -> np.ndarray:
    """Rows of size // 8 doubles at B[data] of the present envs, zero elsewhere."""
    if size % 8 or size == 0:
        raise Slow
    if count == len(present):
        return windows(B, size)[data].view(F8)
    rows = windows(B, size)[np.where(present, data, 0)].view(F8)
    rows[~present] = 0.0
    return rows


def vector_columns(buf: bytes, starts: Any, ends: Any) -> Raw:
    """The raw columns of all envs' Infos at once: by the layout template
    (demogym._info_template) when every record has env 0's bools and packed
    doubles, else one cursor per env, field after field. A field read where
    there is none moves its cursor past the Info's end, which the final
    check catches."""
    n = len(starts)
    zero = len(buf)
    B = np.frombuffer(buf + PAD_BYTES, dtype=np.uint8)  # read-only
    c = np.asarray(starts, dtype=np.int64)
    raw = template_columns(buf, B, c, np.asarray(ends, dtype=np.int64))
    if raw is not None:
        return raw
    raw = {}
    here = B[c]  # the tag under each cursor; tags only grow, so below `low` no env has one
    low = int(here.min())
    for tag, name, kind in _INFO_READ:
        present = here == tag if tag >= low else None
        count = 0 if present is None else np.count_nonzero(present)
        if count == 0:
            raw[name] = (np.zeros(n, dtype=bool if kind in (BOOL, DOUBLES) else np.uint64), None)
            continue
        full = count == n
        if kind == BOOL:
            values = B[c + 1] != 0
            raw[name] = (values if full else values & present, present)
            c = c + (2 if full else 2 * present)
        else:
            # a varint: the value or the byte count of the packed doubles
            values, nbytes = varints(B, c + 1 if full else np.where(present, c + 1, zero))
            c = c + (1 + nbytes if full else (1 + nbytes) * present)
            if kind in VARINT_KINDS:
                raw[name] = (values, present)
            else:
                size = int(values[present.argmax()])
                if np.count_nonzero(values != size) != n - count:
                    raise Slow  # ragged: the slow path's zero rows
                raw[name] = (_gather(B, c, present, size, count), present)
                c = c + (size if full else size * present)
        here = B[c]
        low = int(here.min())
    if np.count_nonzero(c != np.asarray(ends, dtype=np.int64)):
        raise Slow  # unknown fields, another field order or multi-byte bools
    return raw


def slow_columns(infos: Any) -> _gym_info.Columns:
    """The columns of Info messages read field by field (any encoding):
    arrays of a length other than the first env's are left zero."""
    n = len(infos)
    raw: Raw = {}
    for _, name, kind in _INFO_READ:
        if kind == DOUBLES:
            rows = [np.array(getattr(info, name), dtype=np.float64) for info in infos]
            present = np.array([len(r) > 0 for r in rows], dtype=bool)
            if name == _gym_info.EVERY_ENV:
                present = np.ones(n, dtype=bool)
            width = next((len(r) for r, p in zip(rows, present) if p), 0)
            values = np.zeros((n, width))
            for i, row in enumerate(rows):
                if present[i] and len(row) == width:
                    values[i] = row
            raw[name] = (values, present)
        else:
            dtype = bool if kind == BOOL else np.uint64
            raw[name] = (np.array([getattr(info, name) for info in infos], dtype=dtype), None)
    return _gym_info.columns(raw, n)
