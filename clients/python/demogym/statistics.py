"""Small-sample statistics for success rates and scores across seeds, the
twin of core/statistics.h (same definitions, same numbers).

- wilson_interval(k, n, z): the Wilson score interval of p^ = k / n,
  centre = (p^ + z^2/2n) / (1 + z^2/n),
  half = z / (1 + z^2/n) * sqrt(p^(1 - p^)/n + z^2/4n^2), clamped to [0, 1];
  z = 1.959964 is the 95 % interval (0/36 -> [0, 0.0964]).
- median, minimum, maximum of a sample.
- interquartile_mean(x): the mean of the middle 50 % as rliable (Agarwal et
  al. 2021, metrics.aggregate_iqm) computes it, scipy.stats.trim_mean(x,
  0.25): sort, drop floor(n/4) values at each end, mean the rest (n = 5: the
  middle 3; n < 4: the plain mean).
Each raises ValueError for an empty sample, wilson_interval for n < 1 or k
outside [0, n]."""
from __future__ import annotations

import math
from typing import Sequence, Tuple, Union

import numpy as np

Z95 = 1.959964  # two-sided 95 % normal quantile
Sample = Union[Sequence[float], np.ndarray]


def wilson_interval(successes: int, trials: int, z: float = Z95) -> Tuple[float, float]:
    """(low, high) of the Wilson score interval for `successes` of `trials`."""
    k, n = int(successes), int(trials)
    if n < 1 or not 0 <= k <= n:
        raise ValueError(f"the Wilson interval needs trials >= 1 and 0 <= successes <= trials, "
                         f"got {k} of {n}")
    if not (z > 0 and math.isfinite(z)):
        raise ValueError(f"the Wilson interval needs a positive finite z, got {z}")
    p, z2 = k / n, z * z
    denominator = 1.0 + z2 / n
    centre = (p + z2 / (2.0 * n)) / denominator
    half = z / denominator * math.sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n))
    # k = 0 and k = n touch the bounds exactly (up to rounding)
    low = 0.0 if k == 0 else max(0.0, centre - half)
    high = 1.0 if k == n else min(1.0, centre + half)
    return low, high


def _sample(x: Sample, what: str) -> np.ndarray:
    a = np.asarray(x, dtype=np.float64).ravel()
    if a.size == 0:
        raise ValueError(f"{what} of an empty sample is undefined")
    return a


def median(x: Sample) -> float:
    return float(np.median(_sample(x, "the median")))


def minimum(x: Sample) -> float:
    return float(np.min(_sample(x, "the minimum")))


def maximum(x: Sample) -> float:
    return float(np.max(_sample(x, "the maximum")))


def interquartile_mean(x: Sample) -> float:
    """scipy.stats.trim_mean(x, 0.25): drop floor(n/4) at each end, mean the rest."""
    a = np.sort(_sample(x, "the interquartile mean"))
    cut = a.size // 4
    return float(np.mean(a[cut:a.size - cut]))
