"""Named observation features, as learners/features.cc: a component name
("theta") or "sin(c)"/"cos(c)" of one, optionally k steps back ("theta[-2]",
docs/design.md §7.3); before an episode's first observation the first one
repeats."""
from __future__ import annotations

import math
import re
from typing import Any, List, Optional, Sequence, Tuple

import numpy as np

MAX_FEATURE_LAG = 64  # learners/features.h kMaxFeatureLag
_LAG = re.compile(r"^(.+)\[-(\d{1,3})\]$")


def split_lag(feature: str) -> Tuple[str, int]:
    """"name[-k]" -> ("name", k); a name without the suffix -> (name, 0)."""
    if not feature.endswith("]") or "[-" not in feature:
        return feature, 0
    m = _LAG.match(feature)
    if m is None or not 1 <= int(m.group(2)) <= MAX_FEATURE_LAG:
        raise ValueError(f"input '{feature}': a lag is written NAME[-k] with 1 <= k <= "
                         f"{MAX_FEATURE_LAG} (e.g. theta[-2])")
    return m.group(1), int(m.group(2))


def history_steps(features: Sequence[str]) -> int:
    """1 + the largest lag among `features` (1: no history)."""
    return max([1] + [split_lag(f)[1] + 1 for f in features])


def parse_history_features(features: Sequence[str], observation_names: Sequence[str]
                           ) -> List[Tuple[int, str, int]]:
    """(component index, "value" | "sin" | "cos", lag) per feature."""
    names = list(observation_names)
    out: List[Tuple[int, str, int]] = []
    for feature in features:
        base, lag = split_lag(feature)
        kind, name = "value", base
        for prefix in ("sin(", "cos("):
            if len(base) > len(prefix) + 1 and base.startswith(prefix) and base.endswith(")"):
                kind, name = prefix[:3], base[len(prefix):-1]
        if name not in names:
            raise ValueError(f"input '{feature}' is not an observation component "
                             f"({', '.join(names)}) nor sin(...)/cos(...) of one, optionally "
                             "with a lag [-k]")
        out.append((names.index(name), kind, lag))
    return out


def parse_features(features: Sequence[str],
                   observation_names: Sequence[str]) -> List[Tuple[int, str]]:
    """(component index, "value" | "sin" | "cos") per feature of one
    observation; a lagged feature is refused (FeatureHistory reads those)."""
    parsed = parse_history_features(features, observation_names)
    for feature, (_, _, lag) in zip(features, parsed):
        if lag:
            raise ValueError(f"input '{feature}' reads a past observation; compute it over "
                             "an episode (demogym.data.features.FeatureHistory)")
    return [(index, kind) for index, kind, _ in parsed]


def _libm(f: Any, v: np.ndarray) -> np.ndarray:
    # libm's sin/cos (as std::sin/std::cos in C++); numpy's SIMD versions
    # differ in the last bit for about half the inputs
    flat = np.fromiter(map(f, v.ravel().tolist()), dtype=np.float64, count=v.size)
    return flat.reshape(v.shape)


def _apply(kind: str, v: np.ndarray) -> np.ndarray:
    return v if kind == "value" else _libm(math.sin if kind == "sin" else math.cos, v)


def compute_features(obs: np.ndarray, parsed: Sequence[Tuple[int, str]]) -> np.ndarray:
    """Features of observations (..., obs_dim) -> (..., len(parsed)), bit
    for bit as the C++ learners compute them."""
    obs = np.asarray(obs, dtype=np.float64)
    return np.stack([_apply(kind, obs[..., index]) for index, kind in parsed], axis=-1)


def episode_features(observations: np.ndarray,
                     parsed: Sequence[Tuple[int, str, int]]) -> np.ndarray:
    """Features at every row of one episode's observations (T, obs_dim) ->
    (T, len(parsed)): a feature k steps back reads row max(t - k, 0), as the
    C++ training does (ObservationFeatures::ComputeAt)."""
    obs = np.asarray(observations, dtype=np.float64)
    rows = np.arange(obs.shape[0])
    return np.stack([_apply(kind, obs[np.maximum(rows - lag, 0), index])
                     for index, kind, lag in parsed], axis=-1)


class FeatureHistory:
    """The features of a batch of episodes stepped together: call it with each
    step's observations (N, obs_dim) (or one (obs_dim,)); it keeps the last
    history_steps of them and returns the features (N, n) (or (n,)). reset()
    forgets the episodes; the next call fills the history with its
    observations (the padding rule), as the C++ PolicyController's Reset."""

    def __init__(self, parsed: Sequence[Tuple[int, str, int]]) -> None:
        self.parsed = list(parsed)
        self.steps = 1 + max([0] + [lag for _, _, lag in self.parsed])
        self._rows: Optional[np.ndarray] = None  # (steps, N, obs_dim), oldest first

    def reset(self) -> None:
        self._rows = None

    def __call__(self, obs: Any) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float64)
        batch = np.atleast_2d(obs)
        if self._rows is None or self._rows.shape[1:] != batch.shape:
            if self._rows is not None:
                raise ValueError(f"the history holds {self._rows.shape[1]} episodes of "
                                 f"{self._rows.shape[2]} values, given {batch.shape}; call "
                                 "reset() before another batch")
            self._rows = np.repeat(batch[None], self.steps, axis=0)
        else:
            self._rows = np.concatenate([self._rows[1:], batch[None]])
        newest = self.steps - 1
        out = np.stack([_apply(kind, self._rows[newest - lag][:, index])
                        for index, kind, lag in self.parsed], axis=-1)
        return out[0] if obs.ndim == 1 else out
