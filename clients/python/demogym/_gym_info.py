"""Info messages as Gymnasium's infos (docs/design.md §2.9): the columns of
a batch (`columns[name] = (values over envs, mask of the envs that have
the field, or None for all)`) and one env's dict, for every field of
Info's rows (demogym._field_layout.INFO). Most fields go as they are; the
rules below are the exceptions: `success` only where `has_success` (which
is folded into its mask), `autoreset` only where true, `state` in every
env; bools and uint64s go as they are, uint32s as int64, packed doubles
where present. The readers hand over raw columns (values, presence or
None) or one env's fields (a list in Info's row order: varints as ints,
packed doubles as (offset, byte count) spans or None). The keys come in
the rules' groups, the same order on every path."""
from __future__ import annotations

from typing import Any, Callable, Dict, List, Optional, Tuple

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


# each row's rule: how its column and value go out
_DROP, _EVERY, _FLAGGED, _WHEN_TRUE, _PRESENT, _INT, _AS_IS = range(7)
_POS = {f.name: i for i, f in enumerate(INFO)}


def _rule(name: str, kind: int) -> int:
    if name in _FLAGS:
        return _DROP
    if name == EVERY_ENV:
        return _EVERY
    if name in _FLAG_OF:
        return _FLAGGED
    if name in _ONLY_WHEN_TRUE:
        return _WHEN_TRUE
    return _PRESENT if kind == DOUBLES else _INT if kind == UINT32 else _AS_IS


def _scalar(kind: int) -> Callable[[int], Any]:
    return bool if kind == BOOL else np.uint64 if kind == UINT64 else int


# (name, rule, how a value becomes Python's) of Info's rows
_RULES = tuple((f.name, _rule(f.name, f.kind), _scalar(f.kind)) for f in INFO)


def _names(*rules: int) -> Tuple[str, ...]:
    return tuple(name for name, rule, _ in _RULES if rule in rules)


# the rules' groups of names, in row order within each
_COLUMNS_AS_IS, _COLUMNS_INT = _names(_AS_IS, _EVERY), _names(_INT)
_COLUMNS_FLAGGED = tuple((name, _FLAG_OF[name]) for name in _names(_FLAGGED))
_COLUMNS_WHEN_TRUE, _COLUMNS_PRESENT = _names(_WHEN_TRUE), _names(_PRESENT)


def columns(raw: Columns, n: int) -> Columns:
    """The public columns from the raw per-field ones, by rule (every
    reader's in the same order)."""
    present = raw[EVERY_ENV][1]
    if present is None or np.count_nonzero(present) != n:
        raise Slow  # envs without a state: the slow path's shapes
    out: Columns = {name: (raw[name][0], None) for name in _COLUMNS_AS_IS}
    for name in _COLUMNS_INT:  # in every env, as Python's ints do
        out[name] = (raw[name][0].astype(np.int64), None)
    for name, flag_name in _COLUMNS_FLAGGED:
        flag = raw[flag_name][0]
        if np.count_nonzero(flag):
            out[name] = (raw[name][0] & flag, flag)
    for name in _COLUMNS_WHEN_TRUE:
        values = raw[name][0]
        if np.count_nonzero(values):
            out[name] = (values, values.copy())
    for name in _COLUMNS_PRESENT:
        values, present = raw[name]
        if present is not None and np.count_nonzero(present):
            out[name] = (values, present)
    return out


# info_of's groups, in the order of columns' keys: (name, position, how a value goes out)
_SCALAR_OF = {name: scalar for name, _, scalar in _RULES}
_INFO_EVERY_ENV = tuple((name, _POS[name], name == EVERY_ENV, _SCALAR_OF[name])
                        for name in _COLUMNS_AS_IS + _COLUMNS_INT)
_INFO_FLAGGED = tuple((name, _POS[name], _POS[flag], _SCALAR_OF[name])
                      for name, flag in _COLUMNS_FLAGGED)
_INFO_WHEN_TRUE = tuple((name, _POS[name]) for name in _COLUMNS_WHEN_TRUE)
_INFO_PRESENT = tuple((name, _POS[name]) for name in _COLUMNS_PRESENT)


def info_of(fields: List[Any], doubles_at: Callable[[Any], np.ndarray]) -> Dict[str, Any]:
    """One env's info dict from its fields as a reader gives them (a list
    in Info's row order; packed doubles read by `doubles_at` from their
    spans), with the keys in the order of columns'."""
    out: Dict[str, Any] = {}
    for name, at, doubles, scalar in _INFO_EVERY_ENV:
        out[name] = doubles_at(fields[at]) if doubles else scalar(fields[at])
    for name, at, flag_at, scalar in _INFO_FLAGGED:
        if fields[flag_at]:
            out[name] = scalar(fields[at])
    for name, at in _INFO_WHEN_TRUE:
        if fields[at]:
            out[name] = True
    for name, at in _INFO_PRESENT:
        if fields[at] is not None:
            out[name] = doubles_at(fields[at])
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
