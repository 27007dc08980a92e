"""demogym.spaces: the stand-in Box (used when gymnasium is missing) and
Minari's space strings."""
import numpy as np
import pytest

from demogym import spaces
from demogym.spaces import _Box


def test_box_attributes_sample_contains_seed():
    low = np.array([-np.inf, -1.0, 0.0, -np.inf])
    high = np.array([np.inf, 1.0, np.inf, 5.0])
    box = _Box(low, high, shape=(4,), dtype=np.float64)
    assert box.shape == (4,) and box.dtype == np.float64
    assert np.array_equal(box.low, low) and np.array_equal(box.high, high)
    assert not box.is_bounded() and _Box([-1.0], [1.0]).is_bounded()
    assert box.seed(3) == [3]
    samples = [box.sample() for _ in range(200)]
    assert all(box.contains(s) and s in box for s in samples)
    box.seed(3)
    assert np.array_equal(box.sample(), samples[0])
    assert not box.contains(np.zeros(3))
    assert not box.contains(np.array([0.0, 2.0, 0.0, 0.0]))
    assert not box.contains(np.array([0.0, 0.0, -1.0, 0.0]))
    assert not box.contains("abc")
    assert box.contains([0.0, 0.5, 1.0, 1.0])  # lists are converted
    assert box == _Box(low, high) and box != _Box([-1.0], [1.0])
    with pytest.raises(ValueError):
        _Box([1.0], [0.0])


def test_module_box_is_gymnasiums_when_available():
    if spaces.HAVE_GYMNASIUM:
        import gymnasium
        assert spaces.Box is gymnasium.spaces.Box
    else:
        assert spaces.Box is _Box


def test_minari_strings_round_trip():
    box = spaces.box([-np.inf, 0.0], [np.inf, 2 * np.pi])
    text = spaces.box_to_minari(box)
    assert text == ('{"type": "Box", "dtype": "float64", "shape": [2], "low": ["-inf", 0], '
                    '"high": ["inf", 6.2831853071795862]}')
    back = spaces.box_from_minari(text)
    assert np.array_equal(back.low, box.low) and np.array_equal(back.high, box.high)
    with pytest.raises(ValueError, match="Box"):
        spaces.box_from_minari('{"type": "Discrete", "n": 3}')


def test_batch_box():
    b = spaces.batch_box(spaces.box([-1.0, -2.0], [1.0, 2.0]), 3)
    assert b.shape == (3, 2) and b.high.tolist() == [[1.0, 2.0]] * 3
