"""Env options between Python values and the wire's OptionValue (docs/design.md §3.8)."""
from __future__ import annotations

from typing import Any, Mapping, Optional

import numpy as np

from demogym import _proto
from demogym.errors import InvalidArgumentError


def option_to_wire(name: str, value: Any) -> Any:
    """One Python option value as an OptionValue: bool -> flag, number ->
    number, str -> text, sequences/arrays (nested ones flattened) -> list."""
    out = _proto.pb.OptionValue()
    if isinstance(value, (bool, np.bool_)):
        out.flag = bool(value)
    elif isinstance(value, (int, float, np.integer, np.floating)):
        out.number = float(value)
    elif isinstance(value, str):
        out.text = value
    else:
        try:
            values = np.asarray(value, dtype=np.float64).ravel()
        except (TypeError, ValueError) as e:
            raise InvalidArgumentError(
                f"option '{name}' must be a number, bool, string or list of numbers, "
                f"got {type(value).__name__}") from e
        out.list.values.extend(values.tolist())
        out.list.SetInParent()
    return out


def options_to_wire(options: Optional[Mapping[str, Any]], target: Any) -> None:
    """Fills a map<string, OptionValue> field."""
    for name, value in (options or {}).items():
        target[name].CopyFrom(option_to_wire(name, value))


def option_from_wire(value: Any) -> Any:
    kind = value.WhichOneof("kind")
    if kind == "number":
        return value.number
    if kind == "text":
        return value.text
    if kind == "flag":
        return value.flag
    if kind == "list":
        return list(value.list.values)
    return None
