"""demogym.data.features: named observation features as learners/features.cc."""
import math

import numpy as np
import pytest

from demogym.data.features import compute_features, parse_features

NAMES = ["x", "x_dot", "theta", "theta_dot"]


def test_components_and_sin_cos():
    parsed = parse_features(["theta", "sin(theta)", "cos(x)", "theta_dot"], NAMES)
    assert parsed == [(2, "value"), (2, "sin"), (0, "cos"), (3, "value")]
    obs = np.random.default_rng(0).normal(size=(50, 4))
    f = compute_features(obs, parsed)
    assert f.shape == (50, 4)
    assert np.array_equal(f[:, 0], obs[:, 2]) and np.array_equal(f[:, 3], obs[:, 3])
    assert f[:, 1].tolist() == [math.sin(v) for v in obs[:, 2]]  # libm, bit for bit
    assert f[:, 2].tolist() == [math.cos(v) for v in obs[:, 0]]
    assert compute_features(obs[0], parsed).shape == (4,)


@pytest.mark.parametrize("bad", ["phi", "sin()", "tan(theta)", "sin(theta"])
def test_unknown_features(bad):
    with pytest.raises(ValueError, match="not an observation component"):
        parse_features([bad], NAMES)
