"""Box spaces: gymnasium.spaces.Box when gymnasium is importable, else a small
stand-in with the same attributes (low, high, shape, dtype, sample(),
contains(), seed())."""
from __future__ import annotations

from typing import Any, List, Optional, Sequence, Tuple

import numpy as np

try:  # pragma: no cover - depends on the system
    import gymnasium
    from gymnasium.spaces import Box as _GymBox
    HAVE_GYMNASIUM = True
except ImportError:
    gymnasium = None
    _GymBox = None
    HAVE_GYMNASIUM = False


class _Box:
    """A float Box [low, high] of one shape, as gymnasium.spaces.Box."""

    def __init__(self, low: Any, high: Any, shape: Optional[Sequence[int]] = None,
                 dtype: Any = np.float64, seed: Optional[int] = None) -> None:
        self.dtype = np.dtype(dtype)
        if shape is None:
            shape = np.shape(low) if np.ndim(low) > 0 else np.shape(high)
        self._shape: Tuple[int, ...] = tuple(int(n) for n in shape)
        self.low = np.broadcast_to(np.asarray(low, dtype=self.dtype), self._shape).copy()
        self.high = np.broadcast_to(np.asarray(high, dtype=self.dtype), self._shape).copy()
        if np.any(self.low > self.high):
            raise ValueError(f"Box low {self.low} exceeds high {self.high}")
        self.bounded_below = np.isfinite(self.low)
        self.bounded_above = np.isfinite(self.high)
        self._np_random: Optional[np.random.Generator] = None
        if seed is not None:
            self.seed(seed)

    @property
    def shape(self) -> Tuple[int, ...]:
        return self._shape

    @property
    def np_random(self) -> np.random.Generator:
        if self._np_random is None:
            self.seed()
        assert self._np_random is not None
        return self._np_random

    def seed(self, seed: Optional[int] = None) -> List[Optional[int]]:
        self._np_random = np.random.default_rng(seed)
        return [seed]

    def is_bounded(self, manner: str = "both") -> bool:
        below, above = bool(self.bounded_below.all()), bool(self.bounded_above.all())
        if manner == "both":
            return below and above
        if manner == "below":
            return below
        if manner == "above":
            return above
        raise ValueError(f"manner is not in {{'below', 'above', 'both'}}, got {manner!r}")

    def sample(self) -> np.ndarray:
        """Uniform on bounded components, normal on unbounded ones, shifted
        exponential on half-bounded ones (as Gymnasium samples)."""
        rng = self.np_random
        out = np.empty(self._shape, dtype=self.dtype)
        both = self.bounded_below & self.bounded_above
        low_only = self.bounded_below & ~self.bounded_above
        high_only = ~self.bounded_below & self.bounded_above
        neither = ~self.bounded_below & ~self.bounded_above
        out[neither] = rng.normal(size=int(neither.sum()))
        out[low_only] = self.low[low_only] + rng.exponential(size=int(low_only.sum()))
        out[high_only] = self.high[high_only] - rng.exponential(size=int(high_only.sum()))
        out[both] = rng.uniform(self.low[both], self.high[both])
        return out

    def contains(self, x: Any) -> bool:
        if not isinstance(x, np.ndarray):
            try:
                x = np.asarray(x, dtype=self.dtype)
            except (ValueError, TypeError):
                return False
        return bool(np.can_cast(x.dtype, self.dtype) and x.shape == self._shape and
                    np.all(x >= self.low) and np.all(x <= self.high))

    def __contains__(self, x: Any) -> bool:
        return self.contains(x)

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, _Box) and self._shape == other._shape and
                self.dtype == other.dtype and np.array_equal(self.low, other.low) and
                np.array_equal(self.high, other.high))

    def __repr__(self) -> str:
        return f"Box({self.low}, {self.high}, {self._shape}, {self.dtype})"


Box: Any = _GymBox if HAVE_GYMNASIUM else _Box


def box(low: Sequence[float], high: Sequence[float]) -> Any:
    """A float64 Box of shape (len(low),)."""
    lo = np.asarray(low, dtype=np.float64)
    hi = np.asarray(high, dtype=np.float64)
    return Box(low=lo, high=hi, shape=lo.shape, dtype=np.float64)


def batch_box(space: Any, n: int) -> Any:
    """The Box of n stacked samples of `space` (shape (n, *space.shape))."""
    low = np.tile(np.asarray(space.low)[None], (n,) + (1,) * len(space.shape))
    high = np.tile(np.asarray(space.high)[None], (n,) + (1,) * len(space.shape))
    return Box(low=low, high=high, shape=low.shape, dtype=np.float64)


def box_from_minari(text: str) -> Any:
    """A Box from Minari's space serialization (a JSON string; "inf"/"-inf"
    stand for infinite bounds)."""
    import json

    space = json.loads(text)
    if space.get("type") != "Box":
        raise ValueError(f"only Box spaces are supported, got {space.get('type')!r}")

    def numbers(values: Sequence[Any]) -> np.ndarray:
        return np.array([float(v) for v in values], dtype=space.get("dtype", "float64"))

    low, high = numbers(space["low"]), numbers(space["high"])
    return Box(low=low, high=high, shape=tuple(space["shape"]), dtype=low.dtype)


def box_to_minari(space: Any) -> str:
    """Minari's space serialization of a float64 Box, as the C++ writer prints
    it (17 significant digits, infinite bounds as "inf"/"-inf" strings)."""

    def numbers(values: np.ndarray) -> str:
        out = []
        for v in np.asarray(values, dtype=np.float64).ravel():
            if np.isinf(v):
                out.append('"inf"' if v > 0 else '"-inf"')
            else:
                out.append(_format_double(float(v)))
        return "[" + ", ".join(out) + "]"

    shape = ", ".join(str(n) for n in space.shape)
    return (f'{{"type": "Box", "dtype": "float64", "shape": [{shape}], '
            f'"low": {numbers(space.low)}, "high": {numbers(space.high)}}}')


def _format_double(v: float) -> str:
    """std::ostream << v with precision(17) (%.17g)."""
    return "%.17g" % v
