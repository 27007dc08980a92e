"""Writes tests/core/statistics_golden.json: score arrays and what the Python
statistics (clients/python/demogym/learning/statistics.py) make of them, every float
as C99 hex (float.hex) so the C++ test (tests/core/statistics_test.cc) can
check its own results bit for bit, and the Python test
(tests/clients/python/test_statistics.py) that this script still writes the
same file.

    /usr/bin/python3 scripts/statistics_golden.py [--check]
"""
from __future__ import annotations

import argparse
import json
import pathlib
import sys
from typing import Any, Dict, List

import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "clients" / "python"))
from demogym import statistics as st  # noqa: E402

GOLDEN = REPO / "tests" / "core" / "statistics_golden.json"


def hexes(a: Any) -> Any:
    return [hexes(v) for v in a] if np.ndim(a) else float(a).hex()


def golden() -> Dict[str, Any]:
    rng = np.random.default_rng(20240601)
    rates = rng.binomial(36, [0.3, 0.7, 0.9, 0.95, 0.5], size=(5, 5)) / 36
    normal = rng.normal(0.6, 0.3, size=(7, 4))
    other = rng.binomial(36, [0.35, 0.6, 0.9, 0.95, 0.55], size=(4, 5)) / 36
    cases: List[Dict[str, Any]] = []
    for name, scores, reps, seed, method, gamma in [
            ("rates 5x5", rates, 50000, 0, "expanded", 1.0),
            ("rates 5x5 percentile", rates, 2000, 7, "percentile", 1.0),
            ("normal 7x4", normal, 3000, 123456789012345, "expanded", 0.8)]:
        points, intervals = st.aggregate_estimates({"a": scores}, st.METRICS, reps=reps, seed=seed,
                                                   method=method, gamma=gamma)
        cases.append({"kind": "aggregate", "name": name, "scores": hexes(scores), "reps": reps,
                      "seed": str(seed), "method": method, "gamma": gamma.hex(),
                      "metrics": list(st.METRICS), "points": hexes(points["a"]),
                      "intervals": hexes(intervals["a"])})
    for name, x, y, reps, seed, method in [("rates 5x5 vs 4x5", rates, other, 5000, 3, "expanded"),
                                           ("same", rates, rates, 2000, 1, "percentile")]:
        points, intervals = st.probability_of_improvement_estimates(
            {"p": (x, y)}, reps=reps, seed=seed, method=method)
        cases.append({"kind": "improvement", "name": name, "x": hexes(x), "y": hexes(y),
                      "reps": reps, "seed": str(seed), "method": method,
                      "point": hexes(points["p"]), "interval": hexes(intervals["p"])})
    taus = np.linspace(0.0, 1.0, 11)
    for average in (False, True):
        profiles, intervals = st.performance_profiles({"a": rates}, taus, reps=2000, seed=5,
                                                      average_over_tasks=average)
        cases.append({"kind": "profile", "scores": hexes(rates), "taus": hexes(taus),
                      "average_over_tasks": average, "reps": 2000, "seed": "5",
                      "method": "expanded", "points": hexes(profiles["a"]),
                      "intervals": hexes(intervals["a"])})
    successes, episodes = [30, 33, 28, 36, 31], [36, 36, 36, 36, 35]
    cell = st.summarize_cell(successes, episodes, reps=10000, seed=11)
    cases.append({"kind": "cell", "successes": successes, "episodes": episodes, "reps": 10000,
                  "seed": "11", "rates": hexes(cell.rates), "mean": hexes(cell.mean),
                  "median": hexes(cell.median), "iqm": hexes(cell.iqm),
                  "wilson95": hexes(cell.wilson95), "mean_ci": hexes(cell.mean_ci),
                  "iqm_ci": hexes(cell.iqm_ci)})
    draws = st.bootstrap_draws(2**64 - 5, 10**12, 4)
    cases.append({"kind": "draws", "seed": str(2**64 - 5), "start": str(10**12),
                  "draws": [str(int(d)) for d in draws]})
    for runs, tasks, confidence in [(5, 1, 0.95), (5, 5, 0.95), (10, 3, 0.9), (2, 1, 0.99)]:
        cases.append({"kind": "levels", "runs": runs, "tasks": tasks,
                      "confidence": confidence.hex(),
                      "levels": hexes(st.interval_levels(confidence, "expanded", runs, tasks))})
    return {"note": "written by scripts/statistics_golden.py; floats are C99 hex", "cases": cases}


def text() -> str:
    return json.dumps(golden(), indent=1) + "\n"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare instead of writing")
    if parser.parse_args().check:
        same = GOLDEN.read_text() == text()
        print("same bytes" if same else f"{GOLDEN} differs from what the statistics give now")
        return 0 if same else 1
    GOLDEN.write_text(text())
    print(f"wrote {GOLDEN}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
