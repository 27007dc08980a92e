"""Info messages as Gymnasium's infos (docs/design.md §2.9): the columns of
a batch (`columns[name] = (values over envs, mask of the envs that have
the field, or None for all)`) and one env's dict, for every field of
Info's rows (demogym._field_layout.INFO). Most fields go as they are; the
rules below are the exceptions: `success` only where `has_success` (which
is folded into its mask), `autoreset` only where true, `state` in every
env. The readers hand over raw columns (values, presence or None) or one
env's fields (a dict: varints as ints, packed doubles as (offset, byte
count) spans or None)."""
from __future__ import annotations

from typing import Any, Callable, Dict, Optional, Tuple

import numpy as np

from demogym._field_layout import BOOL, DOUBLES, INFO, UINT32, UINT64
from demogym._wire_bytes import Slow

Columns = Dict[str, Tuple[np.ndarray, Optional[np.ndarray]]]

_FLAG_OF = {"success": "has_success"}  # a field given only where its flag is set
_FLAGS = frozenset(_FLAG_OF.values())  # folded into the masks, not given
_ONLY_WHEN_TRUE = frozenset({"autoreset"})
EVERY_ENV = "state"  # in every env's info (a reply without it takes the slow path)
# the fields not given where false (a reader may hand over a shared array for them)
DROPPED_WHEN_FALSE = _FLAGS | frozenset(_FLAG_OF) | _ONLY_WHEN_TRUE


def columns(raw: Columns, n: int) -> Columns:
    """The public columns from the raw per-field ones, in Info's field order."""
    values, present = raw[EVERY_ENV]
    if present is None or np.count_nonzero(present) != n:
        raise Slow  # envs without a state: the slow path's shapes
    out: Columns = {}
    for field in INFO:
        name = field.name
        values, present = raw[name]
        if name in _FLAGS:
            continue
        if name == EVERY_ENV:
            out[name] = (values, None)
        elif name in _FLAG_OF:
            flag = raw[_FLAG_OF[name]][0]
            if np.count_nonzero(flag):
                out[name] = (values & flag, flag)
        elif name in _ONLY_WHEN_TRUE:
            if np.count_nonzero(values):
                out[name] = (values, values.copy())
        elif field.kind == DOUBLES:
            if present is not None and np.count_nonzero(present):
                out[name] = (values, present)
        elif field.kind == UINT32:  # in every env, as Python's ints do
            out[name] = (values.astype(np.int64), None)
        else:  # bools and uint64s: in every env
            out[name] = (values, None)
    return out


def _scalar(kind: int) -> Callable[[int], Any]:
    return bool if kind == BOOL else np.uint64 if kind == UINT64 else int


# (name, kind, how a value becomes Python's) of Info's rows
_INFO_ROWS = tuple((f.name, f.kind, _scalar(f.kind)) for f in INFO)


def info_of(fields: Dict[str, Any], doubles_at: Callable[[Any], np.ndarray]) -> Dict[str, Any]:
    """One env's info dict from its fields as a reader gives them (packed
    doubles read by `doubles_at` from their spans)."""
    out: Dict[str, Any] = {}
    for name, kind, scalar in _INFO_ROWS:
        value = fields[name]
        if name in _FLAGS:
            continue
        if name in _FLAG_OF:
            if fields[_FLAG_OF[name]]:
                out[name] = scalar(value)
        elif name in _ONLY_WHEN_TRUE:
            if value:
                out[name] = True
        elif kind == DOUBLES:
            if value is not None or name == EVERY_ENV:
                out[name] = doubles_at(value)
        else:
            out[name] = scalar(value)
    return out


def info_at(cols: Columns, i: int) -> Dict[str, Any]:
    """Env i's info dict from the columns."""
    out: Dict[str, Any] = {}
    for key, (values, mask) in cols.items():
        if mask is None or mask[i]:
            value = values[i]
            out[key] = value.copy() if values.ndim == 2 else \
                value if values.dtype == np.uint64 else value.item()
    return out


def vector_infos(cols: Columns, n: int) -> Dict[str, Any]:
    """Gymnasium's vector info layout: key -> array over envs, '_key' ->
    the mask of the envs that have it."""
    out: Dict[str, Any] = {}
    for key, (values, mask) in cols.items():
        out[key] = values
        out["_" + key] = np.ones(n, dtype=bool) if mask is None else mask
    return out
