"""demogym.statistics against rliable's own metrics (Agarwal et al. 2021; the
peers' unchanged copy of rliable.metrics and the profile definitions of its
library.py) on random score arrays, the golden file the C++ twin checks bit
for bit, and the seeded bootstrap's reproducibility, errors, speed and coverage."""
import ast
import importlib
import math
import pathlib
import sys
from typing import Callable, Dict

import numpy as np
import pytest

from demogym import statistics as st

REPO = pathlib.Path(__file__).resolve().parents[3]
_NAME = pathlib.Path("shared") / "peers" / "rliable-1.2.0"
RLIABLE = next((d / _NAME for d in REPO.parents if (d / _NAME / "rliable").is_dir()), None)


@pytest.fixture(scope="module")
def metrics():
    pytest.importorskip("scipy.stats")
    if RLIABLE is None:
        pytest.skip(f"rliable's sources are not at ../{_NAME} beside the checkout")
    sys.path.insert(0, str(RLIABLE))
    try:
        return importlib.import_module("rliable.metrics")
    finally:
        sys.path.remove(str(RLIABLE))


def random_matrices(count: int, seed: int = 0):
    """Continuous scores and success rates k/36 (with ties), 1-9 runs, 1-6 tasks."""
    rng = np.random.default_rng(seed)
    for n in range(count):
        runs, tasks = rng.integers(1, 10), rng.integers(1, 7)
        if n % 2:
            yield rng.binomial(36, rng.random(tasks), size=(runs, tasks)) / 36
        else:
            yield rng.normal(0.7, 0.4, size=(runs, tasks))


def test_point_estimates_equal_rliables(metrics):
    worst = 0.0
    rng = np.random.default_rng(1)
    for x in random_matrices(300):
        # another learner on the same tasks, other runs, ties with x likely
        y = rng.binomial(36, rng.random(x.shape[1]), size=(rng.integers(1, 10), x.shape[1])) / 36
        if rng.random() < 0.5:
            y = np.vstack([y, x[:1]])
        pairs = [(st.aggregate_mean(x), metrics.aggregate_mean(x)),
                 (st.aggregate_median(x), metrics.aggregate_median(x)),
                 (st.aggregate_iqm(x), metrics.aggregate_iqm(x)),
                 (st.aggregate_optimality_gap(x), metrics.aggregate_optimality_gap(x)),
                 (st.aggregate_optimality_gap(x, 0.8), metrics.aggregate_optimality_gap(x, 0.8)),
                 (st.probability_of_improvement(x, y), metrics.probability_of_improvement(x, y)),
                 (st.probability_of_improvement(y, x), metrics.probability_of_improvement(y, x)),
                 (st.probability_of_improvement(x, x), metrics.probability_of_improvement(x, x))]
        worst = max(worst, max(abs(ours - theirs) for ours, theirs in pairs))
    assert worst <= 1e-12


def rliable_profile_functions() -> Dict[str, Callable]:
    """run_score_deviation and mean_score_deviation from rliable's library.py
    (which needs arch and absl to import), compiled from its source."""
    if RLIABLE is None:
        pytest.skip(f"rliable's sources are not at ../{_NAME} beside the checkout")
    tree = ast.parse((RLIABLE / "rliable" / "library.py").read_text())
    wanted = [node for node in tree.body if isinstance(node, ast.FunctionDef)
              and node.name in ("run_score_deviation", "mean_score_deviation")]
    assert len(wanted) == 2
    namespace = {"np": np, "Float": float}
    exec(compile(ast.Module(body=wanted, type_ignores=[]), "library.py", "exec"), namespace)
    return namespace


def test_performance_profiles_equal_rliables_definitions():
    rliable = rliable_profile_functions()
    taus = np.linspace(-0.5, 1.5, 41)
    for x in random_matrices(100, seed=2):
        ours = st.performance_profile(x, taus)
        ours_tasks = st.performance_profile(x, taus, average_over_tasks=True)
        for k, tau in enumerate(taus):
            assert ours[k] == pytest.approx(rliable["run_score_deviation"](x, tau), abs=1e-12)
            assert ours_tasks[k] == pytest.approx(rliable["mean_score_deviation"](x, tau),
                                                  abs=1e-12)


def test_golden_file_for_the_cpp_twin_is_what_python_writes():
    sys.path.insert(0, str(REPO / "scripts"))
    try:
        golden = importlib.import_module("statistics_golden")
    finally:
        sys.path.remove(str(REPO / "scripts"))
    assert golden.GOLDEN.read_text() == golden.text(), (
        "tests/core/statistics_golden.json is stale: /usr/bin/python3 scripts/statistics_golden.py")


def test_generator_is_splitmix64_by_hand():
    # SplitMix64 from state 0: the reference outputs of Vigna's splitmix64.c
    assert [int(d) for d in st.bootstrap_draws(0, 0, 3)] == [
        0xE220A8397B1DCDAF, 0x6E789E6AA1B965F4, 0x06C45D188009454F]
    # counter-based: any window of the stream is the same numbers
    assert st.bootstrap_draws(9, 5, 3).tobytes() == st.bootstrap_draws(9, 0, 8)[5:].tobytes()
    ix = st.bootstrap_indices(9, 0, 2, 3, 2)  # (b T + t) R + i
    draws = st.bootstrap_draws(9, 0, 12) % np.uint64(3)
    assert ix[1, 2, 0] == draws[(1 * 2 + 0) * 3 + 2] and ix[0, 1, 1] == draws[(0 + 1) * 3 + 1]


def test_bootstrap_is_reproducible_byte_for_byte():
    rng = np.random.default_rng(3)
    scores = {"a": rng.random((5, 5)), "b": rng.random((5, 5))}
    points, first = st.aggregate_estimates(scores, reps=3000, seed=42)
    _, again = st.aggregate_estimates(scores, reps=3000, seed=42, chunk=7)  # any chunking
    _, alone = st.aggregate_estimates({"b": scores["b"]}, reps=3000, seed=42)
    _, other = st.aggregate_estimates(scores, reps=3000, seed=43)
    for key in scores:
        assert first[key].tobytes() == again[key].tobytes()
        assert np.all(first[key][0] < points[key]) and np.all(points[key] < first[key][1])
        assert not np.any(first[key] == other[key])
    assert alone["b"].tobytes() == first["b"].tobytes()  # learners do not share draws
    pairs = st.improvement_pairs(scores)
    assert sorted(pairs) == ["a,b", "b,a"]
    p1, i1 = st.probability_of_improvement_estimates(pairs, reps=3000, seed=1)
    _, i2 = st.probability_of_improvement_estimates(pairs, reps=3000, seed=1, chunk=100)
    _, i3 = st.probability_of_improvement_estimates(pairs, reps=3000, seed=2)
    assert p1["a,b"] == pytest.approx(1 - p1["b,a"], abs=1e-15)
    assert i1["a,b"].tobytes() == i2["a,b"].tobytes() and i1["a,b"].tobytes() != i3["a,b"].tobytes()


def test_percentile_reads_numpys_linear_percentile():
    rng = np.random.default_rng(4)
    scores = rng.random((6, 3))
    _, ours = st.aggregate_estimates({"a": scores}, "mean", reps=999, seed=5, method="percentile")
    draws = st.bootstrap_replicates([scores], lambda s, _: st._batch_mean(s), 999, 5)[:, 0]
    assert ours["a"][:, 0] == pytest.approx(np.percentile(draws, [2.5, 97.5]), abs=1e-15)


def test_student_t_quantile_and_expanded_levels():
    stats = pytest.importorskip("scipy.stats")
    for df in (1, 2, 3, 4, 7, 20, 60):
        for p in (0.9, 0.975, 0.995):
            assert stats.t.cdf(st.student_t_quantile(p, df), df) == pytest.approx(p, abs=1e-14)
    low, high = st.interval_levels(0.95, "expanded", 5, 5)
    t = stats.t.ppf(0.975, 20)
    assert low == pytest.approx(stats.norm.cdf(-math.sqrt(5 / 4) * t), rel=1e-9)
    assert high == 1 - low
    assert st.interval_levels(0.95, "percentile", 1, 1) == pytest.approx((0.025, 0.975))


def test_cell_summary_by_hand():
    cell = st.summarize_cell([30, 33, 28, 36, 31], 36, reps=4000, seed=1)
    assert cell.rates.tolist() == [30 / 36, 33 / 36, 28 / 36, 1.0, 31 / 36]
    assert cell.median == 31 / 36
    assert cell.mean == pytest.approx(158 / 180, abs=1e-15)
    assert cell.iqm == pytest.approx((30 + 31 + 33) / 108, abs=1e-15)  # drops 28 and 36
    assert (cell.successes, cell.episodes) == (158, 180)
    assert cell.wilson95 == st.wilson_interval(158, 180)
    assert 28 / 36 <= cell.mean_ci[0] < cell.mean < cell.mean_ci[1] <= 1.0


def test_sample_efficiency_curve_is_the_aggregate_per_budget():
    rng = np.random.default_rng(6)
    budgets = [rng.binomial(36, p, size=(5, 4)) / 36 for p in (0.3, 0.6, 0.9)]
    points, intervals = st.sample_efficiency_curves({"bc": budgets}, "iqm", reps=2000, seed=3)
    assert points["bc"].shape == (3,) and intervals["bc"].shape == (2, 3)
    for k, scores in enumerate(budgets):
        p, i = st.aggregate_estimates({"bc": scores}, "iqm", reps=2000, seed=3)
        assert points["bc"][k] == p["bc"][0]
        assert intervals["bc"][:, k].tobytes() == i["bc"][:, 0].tobytes()
    assert np.all(np.diff(points["bc"]) > 0)


def test_bad_input_names_the_problem():
    with pytest.raises(ValueError, match="vector of 5; for one task pass"):
        st.aggregate_mean(np.ones(5))
    with pytest.raises(ValueError, match="finite"):
        st.aggregate_iqm(np.array([[0.5, np.nan]]))
    with pytest.raises(ValueError, match="x has 2 tasks, y has 3"):
        st.probability_of_improvement(np.ones((4, 2)), np.ones((4, 3)))
    with pytest.raises(ValueError, match="unknown aggregate"):
        st.aggregate_estimates({"a": np.ones((3, 2))}, "average")
    with pytest.raises(ValueError, match="at least 2 runs per task"):
        st.aggregate_estimates({"a": np.ones((1, 2))}, "mean")
    with pytest.raises(ValueError, match="unknown interval method"):
        st.aggregate_estimates({"a": np.ones((3, 2))}, "mean", method="bca")
    with pytest.raises(ValueError, match="0 <= successes <= episodes"):
        st.summarize_cell([3, 40], 36)


def test_expanded_interval_covers_on_bernoulli_runs():
    """A small version of the C++ coverage measurement (tests/core/statistics_test.cc)."""
    rng = np.random.default_rng(8)
    trials, covered, covered_percentile = 150, 0, 0
    for trial in range(trials):
        scores = rng.binomial(36, 0.7, size=(5, 5)) / 36
        _, expanded = st.aggregate_estimates({"a": scores}, "mean", reps=2000, seed=trial)
        _, percentile = st.aggregate_estimates({"a": scores}, "mean", reps=2000, seed=trial,
                                               method="percentile")
        covered += expanded["a"][0, 0] <= 0.7 <= expanded["a"][1, 0]
        covered_percentile += percentile["a"][0, 0] <= 0.7 <= percentile["a"][1, 0]
    assert 0.90 <= covered / trials <= 0.99
    assert covered_percentile < covered
