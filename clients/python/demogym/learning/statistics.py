"""Small-sample statistics for success rates and scores across seeds and
tasks, the twin of core/statistics.h: the same definitions, the same
generator, the same resampling order and the same order of floating-point
operations, so a bootstrap interval here has the same bytes as in C++.

Single samples
- wilson_interval(k, n, z): the Wilson score interval of p^ = k / n,
  centre = (p^ + z^2/2n) / (1 + z^2/n),
  half = z / (1 + z^2/n) * sqrt(p^(1 - p^)/n + z^2/4n^2), clamped to [0, 1];
  z = 1.959964 is the 95 % interval (0/36 -> [0, 0.0964]).
- median, minimum, maximum of a sample.
- interquartile_mean(x): scipy.stats.trim_mean(x, 0.25): sort, drop
  floor(n/4) values at each end, mean the rest (n = 5: the middle 3).

Score matrices, rliable's (Agarwal et al. 2021) shape and definitions: a
matrix is (runs, tasks), scores[i, t] = run i (a seed) on task t.
- aggregate_mean: the mean over tasks of each task's mean over runs.
- aggregate_median: the median over tasks of each task's mean over runs.
- aggregate_iqm: trim_mean of all runs x tasks pooled, 25 % cut.
- aggregate_optimality_gap(gamma=1): gamma - mean(min(score, gamma)).
- probability_of_improvement(x, y): per task P(X > Y) + P(X = Y) / 2 =
  Mann-Whitney U / (n_x n_y), averaged over tasks.
- performance_profile(scores, taus): per tau the fraction of runs x tasks
  with score > tau; average_over_tasks=True: the fraction of tasks whose
  mean over runs is > tau.

Stratified bootstrap (rliable's library.StratifiedBootstrap: runs resampled
with replacement within each task, tasks kept). Replicate b of a matrix with
R runs and T tasks takes, for task t and slot i, run
    draw(seed, offset + (b T + t) R + i) mod R,
where draw(seed, k) is SplitMix64's (k+1)-th output from state `seed`:
    z = seed + (k + 1) 0x9E3779B97F4A7C15 (mod 2^64),
    z = (z ^ z >> 30) 0xBF58476D1CE4E5B9, z = (z ^ z >> 27) 0x94D049BB133111EB,
    draw = z ^ z >> 31
(the modulo's bias is below R / 2^64). offset is 0; for the two matrices of
a probability of improvement, y's draws follow all of x's
(offset = reps T R_x). Every learner of a dict uses the same seed, so adding
a learner changes no other learner's interval. Sums run in a fixed order:
over runs first (i ascending), then over tasks (t ascending); the IQM sums
its kept sorted values ascending.
The interval is read off the sorted replicates v_0 <= ... <= v_{B-1} at
levels q_lo, q_hi with h = (B - 1) q, j = floor(h), v_j + (h - j)(v_{j+1} - v_j)
(numpy's 'linear' percentile):
- method "percentile" (rliable's default): q = (1 -+ c) / 2.
- method "expanded" (the default; Hesterberg 2015's expanded percentile,
  docs/decisions.md "Bootstrap intervals"): q_lo = Phi(-sqrt(R / (R - 1))
  t_{(1 + c)/2, T (R - 1)}), q_hi = 1 - q_lo. It undoes the bootstrap's
  (R - 1)/R shrinkage of each task's variance and its normal (not Student)
  tails; with 5 runs per task the plain percentile covers 0.90-0.93 instead
  of 0.95. R is the smallest number of runs of the inputs; it needs R >= 2.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Callable, Dict, List, Mapping, Sequence, Tuple, Union

import numpy as np

Z95 = 1.959964  # two-sided 95 % normal quantile
Sample = Union[Sequence[float], np.ndarray]
METRICS = ("mean", "median", "iqm", "optimality_gap")
METHODS = ("expanded", "percentile")

_GAMMA = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)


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


# ---------------------------------------------------------------- generator

def bootstrap_draws(seed: int, start: int, count: int) -> np.ndarray:
    """draw(seed, k) for k = start .. start + count - 1 (uint64), SplitMix64."""
    k = np.arange(count, dtype=np.uint64) + np.uint64(start + 1)
    with np.errstate(over="ignore"):
        z = np.uint64(seed % 2**64) + k * _GAMMA
        z = (z ^ (z >> np.uint64(30))) * _MIX1
        z = (z ^ (z >> np.uint64(27))) * _MIX2
    return z ^ (z >> np.uint64(31))


def bootstrap_indices(seed: int, rep_start: int, reps: int, runs: int, tasks: int,
                      offset: int = 0) -> np.ndarray:
    """(reps, runs, tasks) run indices of replicates rep_start .. + reps."""
    first = offset + rep_start * tasks * runs
    draws = bootstrap_draws(seed, first, reps * tasks * runs) % np.uint64(runs)
    return draws.astype(np.intp).reshape(reps, tasks, runs).transpose(0, 2, 1)


# ------------------------------------------- statistics of replicate batches
# Each takes (b, runs, tasks) arrays and returns (b,) or (b, k) values, summing
# in the documented order; the point estimates are the same functions on b = 1.

def _ordered_sum(a: np.ndarray, axis: int) -> np.ndarray:
    """Left-to-right sum over `axis` (small), vectorised over the others."""
    a = np.moveaxis(a, axis, 0)
    total = a[0].copy()
    for row in a[1:]:
        total += row
    return total


def _task_means(s: np.ndarray) -> np.ndarray:
    return _ordered_sum(s, 1) / s.shape[1]


def _batch_mean(s: np.ndarray) -> np.ndarray:
    return _ordered_sum(_task_means(s), 1) / s.shape[2]


def _batch_median(s: np.ndarray) -> np.ndarray:
    m = np.sort(_task_means(s), axis=1)
    t = m.shape[1]
    return m[:, t // 2] if t % 2 else (m[:, t // 2 - 1] + m[:, t // 2]) / 2


def _batch_iqm(s: np.ndarray) -> np.ndarray:
    flat = np.sort(s.reshape(s.shape[0], -1), axis=1)
    n = flat.shape[1]
    cut = n // 4
    return _ordered_sum(flat[:, cut:n - cut], 1) / (n - 2 * cut)


def _batch_optimality_gap(s: np.ndarray, gamma: float) -> np.ndarray:
    clipped = np.minimum(s, gamma).transpose(0, 2, 1).reshape(s.shape[0], -1)  # task-major
    return gamma - _ordered_sum(clipped, 1) / clipped.shape[1]


def _batch_metrics(s: np.ndarray, metrics: Sequence[str], gamma: float) -> np.ndarray:
    columns = {"mean": lambda: _batch_mean(s), "median": lambda: _batch_median(s),
               "iqm": lambda: _batch_iqm(s),
               "optimality_gap": lambda: _batch_optimality_gap(s, gamma)}
    return np.stack([columns[m]() for m in metrics], axis=1)


def _comparisons(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """(R_x, R_y, T): 1 where x_i > y_j, 0.5 where equal, else 0."""
    xi, yj = x[:, None, :], y[None, :, :]
    return (xi > yj) + 0.5 * (xi == yj)


def _batch_improvement(c: np.ndarray, ix: np.ndarray, iy: np.ndarray) -> np.ndarray:
    """From comparisons c (R_x, R_y, T) and run indices ix (b, R_x, T), iy (b, R_y, T)."""
    tasks = np.arange(c.shape[2])
    rows = c[ix, :, tasks[None, None, :]]  # (b, R_x, T, R_y)
    picked = np.take_along_axis(rows, iy.transpose(0, 2, 1)[:, None, :, :], axis=3)
    u = picked.sum(axis=(1, 3))  # multiples of 1/2: exact in any order
    return _ordered_sum(u / (c.shape[0] * c.shape[1]), 1) / c.shape[2]


def _batch_profile(s: np.ndarray, taus: np.ndarray, average_over_tasks: bool) -> np.ndarray:
    values = _task_means(s) if average_over_tasks else s.reshape(s.shape[0], -1)
    return (values[:, :, None] > taus[None, None, :]).sum(axis=1) / values.shape[1]


# ------------------------------------------------------------------ inputs

def _matrix(scores: np.ndarray, what: str) -> np.ndarray:
    a = np.asarray(scores, dtype=np.float64)
    if a.ndim == 1:
        raise ValueError(f"{what}: scores must be a (runs, tasks) matrix, got a vector of "
                         f"{a.size}; for one task pass scores[:, None]")
    if a.ndim != 2 or a.shape[0] < 1 or a.shape[1] < 1:
        raise ValueError(f"{what}: scores must be a (runs, tasks) matrix with at least one run "
                         f"and one task, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{what}: scores must be finite, got NaN or infinity")
    return a


def _check_metrics(metrics: Sequence[str]) -> Tuple[str, ...]:
    metrics = (metrics,) if isinstance(metrics, str) else tuple(metrics)
    bad = [m for m in metrics if m not in METRICS]
    if bad or not metrics:
        raise ValueError(f"unknown aggregate {bad or metrics}: choose from {', '.join(METRICS)}")
    return metrics


# -------------------------------------------------------- point estimates

def aggregate_mean(scores: np.ndarray) -> float:
    return float(_batch_mean(_matrix(scores, "the mean")[None])[0])


def aggregate_median(scores: np.ndarray) -> float:
    return float(_batch_median(_matrix(scores, "the median")[None])[0])


def aggregate_iqm(scores: np.ndarray) -> float:
    return float(_batch_iqm(_matrix(scores, "the IQM")[None])[0])


def aggregate_optimality_gap(scores: np.ndarray, gamma: float = 1.0) -> float:
    return float(_batch_optimality_gap(_matrix(scores, "the optimality gap")[None], gamma)[0])


def _pair(x: np.ndarray, y: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    x = _matrix(x, "the probability of improvement (x)")
    y = _matrix(y, "the probability of improvement (y)")
    if x.shape[1] != y.shape[1]:
        raise ValueError(f"the probability of improvement compares the same tasks: x has "
                         f"{x.shape[1]} tasks, y has {y.shape[1]}")
    return x, y


def probability_of_improvement(x: np.ndarray, y: np.ndarray) -> float:
    """Mean over tasks of the Mann-Whitney U / (n_x n_y) of x over y (ties 1/2)."""
    x, y = _pair(x, y)
    ix = np.arange(x.shape[0])[None, :, None].repeat(x.shape[1], axis=2)
    iy = np.arange(y.shape[0])[None, :, None].repeat(y.shape[1], axis=2)
    return float(_batch_improvement(_comparisons(x, y), ix, iy)[0])


def performance_profile(scores: np.ndarray, taus: Sample,
                        average_over_tasks: bool = False) -> np.ndarray:
    taus = _sample(taus, "a performance profile")
    return _batch_profile(_matrix(scores, "a performance profile")[None], taus,
                          average_over_tasks)[0]


# -------------------------------------------------------------- intervals

def _student_t_two_sided(t: float, df: int) -> float:
    """P(|T| <= t) for Student's t with integer df (Abramowitz & Stegun 26.7.3-4)."""
    theta = math.atan(t / math.sqrt(df))
    s, c = math.sin(theta), math.cos(theta)
    c2 = c * c
    if df % 2 == 1:
        if df == 1:
            return 2.0 * theta / math.pi
        term = total = c
        for k in range(3, df - 1, 2):
            term = term * c2 * (k - 1) / k
            total += term
        return 2.0 * (theta + s * total) / math.pi
    term = total = 1.0
    for k in range(2, df - 1, 2):
        term = term * c2 * (k - 1) / k
        total += term
    return s * total


def student_t_quantile(p: float, df: int) -> float:
    """The p-quantile (p >= 0.5) of Student's t, by bisection of its CDF."""
    if not 0.5 <= p < 1 or df < 1:
        raise ValueError(f"student_t_quantile needs 0.5 <= p < 1 and df >= 1, got {p}, {df}")
    target = 2.0 * p - 1.0
    low, high = 0.0, 1.0
    while _student_t_two_sided(high, df) < target:
        high *= 2.0
    for _ in range(200):
        middle = 0.5 * (low + high)
        if middle == low or middle == high:
            break
        if _student_t_two_sided(middle, df) < target:
            low = middle
        else:
            high = middle
    return high


def interval_levels(confidence: float, method: str, runs: int, tasks: int) -> Tuple[float, float]:
    """(q_lo, q_hi), the levels at which the sorted replicates are read."""
    if not 0 < confidence < 1:
        raise ValueError(f"the confidence must be in (0, 1), got {confidence}")
    if method == "percentile":
        return (1.0 - confidence) / 2.0, (1.0 + confidence) / 2.0
    if method != "expanded":
        raise ValueError(f"unknown interval method {method!r}: choose from {', '.join(METHODS)}")
    if runs < 2:
        raise ValueError("the expanded interval needs at least 2 runs per task; with one run use "
                         "method='percentile'")
    t = student_t_quantile((1.0 + confidence) / 2.0, tasks * (runs - 1))
    x = -math.sqrt(runs / (runs - 1)) * t
    tail = 0.5 * math.erfc(-x / math.sqrt(2.0))
    return tail, 1.0 - tail


def _read_sorted(v: np.ndarray, q: float) -> np.ndarray:
    """Linear-interpolated level q of v sorted along axis 0."""
    h = (v.shape[0] - 1) * q
    j = math.floor(h)
    if j >= v.shape[0] - 1:
        return v[-1].copy()
    return v[j] + (h - j) * (v[j + 1] - v[j])


def _interval(replicates: np.ndarray, levels: Tuple[float, float]) -> np.ndarray:
    v = np.sort(replicates, axis=0)
    return np.stack([_read_sorted(v, levels[0]), _read_sorted(v, levels[1])])


def _check_reps(reps: int, chunk: int) -> None:
    if int(reps) < 1 or int(chunk) < 1:
        raise ValueError(f"the bootstrap needs reps >= 1 and chunk >= 1, got {reps}, {chunk}")


def bootstrap_replicates(scores: Sequence[np.ndarray],
                         statistic: Callable[..., np.ndarray], reps: int, seed: int,
                         chunk: int = 4096) -> np.ndarray:
    """(reps, k): statistic(s_1, ix_1, ..., s_n, ix_n) on chunks of replicates,
    where s_a is matrix a resampled (b, R_a, T) and ix_a its run indices; matrix
    a's draws start after those of matrices 0 .. a - 1."""
    _check_reps(reps, chunk)
    out: List[np.ndarray] = []
    for start in range(0, reps, chunk):
        b = min(chunk, reps - start)
        args = []
        offset = 0
        for a in scores:
            runs, tasks = a.shape
            ix = bootstrap_indices(seed, start, b, runs, tasks, offset)
            args += [a[ix, np.arange(tasks)[None, None, :]], ix]
            offset += reps * tasks * runs
        out.append(np.asarray(statistic(*args)).reshape(b, -1))
    return np.concatenate(out, axis=0)


def aggregate_estimates(score_dict: Mapping[str, np.ndarray],
                        metrics: Union[str, Sequence[str]] = METRICS, *, reps: int = 50000,
                        confidence: float = 0.95, seed: int = 0, method: str = "expanded",
                        gamma: float = 1.0, chunk: int = 4096
                        ) -> Tuple[Dict[str, np.ndarray], Dict[str, np.ndarray]]:
    """rliable's get_interval_estimates for the named aggregates: per learner
    the point estimates (k,) and their stratified bootstrap intervals (2, k)."""
    metrics = _check_metrics(metrics)
    points, intervals = {}, {}
    for key, scores in score_dict.items():
        s = _matrix(scores, f"learner {key!r}")
        levels = interval_levels(confidence, method, s.shape[0], s.shape[1])
        points[key] = _batch_metrics(s[None], metrics, gamma)[0]
        replicates = bootstrap_replicates([s], lambda r, _: _batch_metrics(r, metrics, gamma),
                                          reps, seed, chunk)
        intervals[key] = _interval(replicates, levels)
    return points, intervals


def improvement_pairs(score_dict: Mapping[str, np.ndarray]
                      ) -> Dict[str, Tuple[np.ndarray, np.ndarray]]:
    """{'X,Y': (scores X, scores Y)} for every ordered pair of distinct learners."""
    return {f"{x},{y}": (score_dict[x], score_dict[y])
            for x in score_dict for y in score_dict if x != y}


def probability_of_improvement_estimates(
        pairs: Mapping[str, Tuple[np.ndarray, np.ndarray]], *, reps: int = 50000,
        confidence: float = 0.95, seed: int = 0, method: str = "expanded", chunk: int = 4096
) -> Tuple[Dict[str, float], Dict[str, np.ndarray]]:
    """Per pair 'X,Y' the probability of improvement of X over Y and its
    interval (2,), x and y resampled independently within each task."""
    points, intervals = {}, {}
    for key, (x, y) in pairs.items():
        x, y = _pair(x, y)
        c = _comparisons(x, y)
        levels = interval_levels(confidence, method, min(x.shape[0], y.shape[0]), x.shape[1])
        points[key] = probability_of_improvement(x, y)
        replicates = bootstrap_replicates(
            [x, y], lambda _x, ix, _y, iy: _batch_improvement(c, ix, iy), reps, seed, chunk)
        intervals[key] = _interval(replicates, levels)[:, 0]
    return points, intervals


def performance_profiles(score_dict: Mapping[str, np.ndarray], taus: Sample, *,
                         average_over_tasks: bool = False, reps: int = 2000,
                         confidence: float = 0.95, seed: int = 0, method: str = "expanded",
                         chunk: int = 4096) -> Tuple[Dict[str, np.ndarray], Dict[str, np.ndarray]]:
    """rliable's create_performance_profile: per learner the profile (n_tau,)
    and its interval (2, n_tau); reps defaults to rliable's 2000."""
    taus = _sample(taus, "a performance profile")
    profiles, intervals = {}, {}
    for key, scores in score_dict.items():
        s = _matrix(scores, f"learner {key!r}")
        levels = interval_levels(confidence, method, s.shape[0], s.shape[1])
        profiles[key] = _batch_profile(s[None], taus, average_over_tasks)[0]
        replicates = bootstrap_replicates(
            [s], lambda r, _: _batch_profile(r, taus, average_over_tasks), reps, seed, chunk)
        intervals[key] = _interval(replicates, levels)
    return profiles, intervals


def sample_efficiency_curves(score_dict: Mapping[str, Sequence[np.ndarray]],
                             metric: str = "iqm", **options
                             ) -> Tuple[Dict[str, np.ndarray], Dict[str, np.ndarray]]:
    """Per learner a list of (runs, tasks) matrices, one per budget: the
    aggregate per budget (n_budgets,) and its interval (2, n_budgets); each
    budget is bootstrapped as aggregate_estimates does (same seed)."""
    metric = _check_metrics(metric)
    if len(metric) != 1:
        raise ValueError("a sample-efficiency curve takes one aggregate")
    points, intervals = {}, {}
    for key, budgets in score_dict.items():
        per_budget = [aggregate_estimates({key: s}, metric, **options) for s in budgets]
        if not per_budget:
            raise ValueError(f"learner {key!r} has no budgets")
        points[key] = np.array([p[key][0] for p, _ in per_budget])
        intervals[key] = np.stack([i[key][:, 0] for _, i in per_budget], axis=1)
    return points, intervals


@dataclasses.dataclass
class CellSummary:
    """One (task, learner, budget): success rate per seed and their summaries;
    the intervals are (low, high)."""
    rates: np.ndarray
    mean: float
    median: float
    iqm: float
    successes: int
    episodes: int
    wilson95: Tuple[float, float]  # of all episodes pooled
    mean_ci: Tuple[float, float]  # stratified bootstrap over seeds
    iqm_ci: Tuple[float, float]


def summarize_cell(successes: Sample, episodes: Union[int, Sample], *, reps: int = 50000,
                   confidence: float = 0.95, seed: int = 0, method: str = "expanded"
                   ) -> CellSummary:
    """successes[s] of episodes (one count, or one per seed) for each seed s."""
    k = np.asarray(successes)
    n = np.broadcast_to(np.asarray(episodes), k.shape) if k.ndim == 1 else None
    if n is None or k.size == 0 or not (np.all(k == np.round(k)) and np.all(n == np.round(n))):
        raise ValueError("a cell needs a non-empty list of success counts (one per seed) and "
                         "the episodes per seed (whole numbers)")
    k, n = k.astype(np.int64), n.astype(np.int64)
    if np.any(n < 1) or np.any(k < 0) or np.any(k > n):
        raise ValueError(f"a cell needs 0 <= successes <= episodes >= 1 per seed, got "
                         f"{k.tolist()} of {n.tolist()}")
    rates = k / n
    points, intervals = aggregate_estimates({"cell": rates[:, None]}, ("mean", "iqm"), reps=reps,
                                            confidence=confidence, seed=seed, method=method)
    ci = intervals["cell"]
    return CellSummary(rates=rates, mean=float(points["cell"][0]), median=median(rates),
                       iqm=float(points["cell"][1]), successes=int(k.sum()),
                       episodes=int(n.sum()), wilson95=wilson_interval(k.sum(), n.sum()),
                       mean_ci=(float(ci[0, 0]), float(ci[1, 0])),
                       iqm_ci=(float(ci[0, 1]), float(ci[1, 1])))
