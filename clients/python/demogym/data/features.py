"""Named observation features, as learners/features.cc: a component name
("theta") or "sin(c)"/"cos(c)" of one."""
from __future__ import annotations

import math
from typing import Any, List, Sequence, Tuple

import numpy as np


def parse_features(features: Sequence[str],
                   observation_names: Sequence[str]) -> List[Tuple[int, str]]:
    """(component index, "value" | "sin" | "cos") per feature."""
    names = list(observation_names)
    out: List[Tuple[int, str]] = []
    for feature in features:
        kind, name = "value", feature
        for prefix in ("sin(", "cos("):
            if len(feature) > len(prefix) + 1 and feature.startswith(prefix) and \
                    feature.endswith(")"):
                kind, name = prefix[:3], feature[len(prefix):-1]
        if name not in names:
            raise ValueError(f"input '{feature}' is not an observation component "
                             f"({', '.join(names)}) nor sin(...)/cos(...) of one")
        out.append((names.index(name), kind))
    return out


def _libm(f: Any, v: np.ndarray) -> np.ndarray:
    # libm's sin/cos (as std::sin/std::cos in C++); numpy's SIMD versions
    # differ in the last bit for about half the inputs
    flat = np.fromiter(map(f, v.ravel().tolist()), dtype=np.float64, count=v.size)
    return flat.reshape(v.shape)


def compute_features(obs: np.ndarray, parsed: Sequence[Tuple[int, str]]) -> np.ndarray:
    """Features of observations (..., obs_dim) -> (..., len(parsed)), bit
    for bit as the C++ learners compute them."""
    obs = np.asarray(obs, dtype=np.float64)
    columns = []
    for index, kind in parsed:
        v = obs[..., index]
        columns.append(v if kind == "value" else _libm(math.sin if kind == "sin" else math.cos, v))
    return np.stack(columns, axis=-1)
