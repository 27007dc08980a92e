"""Comparisons shared by the Python client tests (importable: conftest puts
this folder on sys.path)."""
import numpy as np
import pytest

EXACT = ("index", "seed", "initial_state", "success", "terminated", "steps")


def assert_same_outcomes(a, b, tol=1e-9):
    assert a["episodes"] == b["episodes"] and a["successes"] == b["successes"]
    assert a["success_rate"] == pytest.approx(b["success_rate"])
    for x, y in zip(a["per_episode"], b["per_episode"], strict=True):
        for key in EXACT:
            assert x[key] == y[key], (x["index"], key)
        assert x["total_reward"] == pytest.approx(y["total_reward"], rel=tol, abs=tol)
        assert np.allclose(x["final_window_mean"], y["final_window_mean"], rtol=tol, atol=tol)
