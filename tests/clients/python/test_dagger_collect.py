"""DAgger collection from Python: collect(policy=MlpPolicy, beta=...) runs the
pupil server-side in the loop; acted_by on the episodes and in datasets; and
the statistics twin of core/statistics.h."""
import json
import math

import h5py
import numpy as np
import pytest

import demogym
from demogym import statistics
from demogym.errors import InvalidArgumentError

ENV = "CartPoleSwingUp-v0"
NOISE = dict(sensor_noise_deg=1.0, actuator_noise_power=0.1)


def pupil(env_id=ENV, layout=("x", "x_dot", "sin(theta)", "cos(theta)", "theta_dot"), seed=3):
    """A random tansig net that pushes hard (differs from the teacher)."""
    rng = np.random.default_rng(seed)
    sizes = [len(layout), 6, 1]
    n = sum(sizes[l] * (sizes[l - 1] + 1) for l in range(1, len(sizes)))
    return demogym.MlpPolicy(sizes, ["tansig", "purelin"], 3.0 * rng.normal(size=n),
                             env_id=env_id, observation_layout=list(layout),
                             action_layout=["force"])


def run(endpoint, **kwargs):
    args = dict(env_id=ENV, teacher="bangbang-pd", episodes=3, seed=5, init="random",
                duration_s=1.5, endpoint=endpoint, progress=False)
    args.update(kwargs)
    return demogym.collect(**args)


def test_beta_one_is_a_plain_collect(endpoint):
    plain = run(endpoint, **NOISE)
    mixed = run(endpoint, policy=pupil(), beta=1.0, **NOISE)
    for a, b in zip(plain, mixed):
        assert a.acted_by is None
        np.testing.assert_array_equal(b.acted_by, np.ones(b.steps, dtype=np.uint8))
        for field in ("observations", "actions", "teacher_actions", "rewards", "states"):
            np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    assert "beta" not in plain.metadata["demogym"]
    assert mixed.metadata["demogym"]["beta"] == 1.0
    assert mixed.metadata["demogym"]["pupil"]["layer_sizes"] == [5, 6, 1]


def test_beta_zero_executes_what_evaluate_remote_of_the_pupil_executes(endpoint):
    p = pupil()
    evaluated = demogym.evaluate_remote(p, ENV, protocol="grid36", seed=9, duration_s=1.5,
                                        endpoint=endpoint, return_trajectories=True, **NOISE)
    runs = evaluated["per_episode"]
    starts = np.array([r["initial_state"] for r in runs])
    demo = run(endpoint, policy=p, beta=0.0, episodes=36, seed=9, init="explicit",
               initial_states=starts, **NOISE)
    for r, e in zip(runs, demo):
        t = r["trajectory"]
        assert e.seed == t.seed
        np.testing.assert_array_equal(e.observations, t.observations)
        np.testing.assert_array_equal(e.actions, t.actions)
        np.testing.assert_array_equal(e.acted_by, np.zeros(e.steps, dtype=np.uint8))
        # Evaluate records the pupil's outputs; the demonstration the teacher's labels
        assert not np.array_equal(e.teacher_actions, t.teacher_actions)


def test_acted_by_names_the_applied_action_and_its_rate_is_near_beta(endpoint):
    # no actuator noise: applied = clip(teacher label) or clip(pupil(obs))
    p = pupil().bind(["x", "x_dot", "theta", "theta_dot"])
    beta = 0.3
    d = run(endpoint, policy=p, beta=beta, episodes=6, duration_s=2.0, sensor_noise_deg=1.0)
    steps = teacher = 0
    for e in d:
        by_teacher = np.clip(e.teacher_actions[:-1], -20, 20)
        by_pupil = np.clip(p.act(e.observations[:-1]), -20, 20)
        assert e.acted_by.shape == (e.steps,) and e.acted_by.dtype == np.uint8
        expected = np.where(e.acted_by[:, None] == 1, by_teacher, by_pupil)
        np.testing.assert_array_equal(e.actions, expected)
        assert (by_teacher != by_pupil).mean() > 0.9  # the check can tell them apart
        steps += e.steps
        teacher += int(e.acted_by.sum())
    assert abs(teacher / steps - beta) <= 4 * math.sqrt(beta * (1 - beta) / steps)


def test_acted_by_round_trips_through_datasets(endpoint, tmp_path):
    mixed = run(endpoint, policy=pupil(), beta=0.5, out=tmp_path / "mixed", **NOISE)
    back = demogym.load_dataset(tmp_path / "mixed")
    for a, b in zip(mixed, back):
        assert b.acted_by.dtype == np.uint8
        np.testing.assert_array_equal(a.acted_by, b.acted_by)
        np.testing.assert_array_equal(a.teacher_actions, b.teacher_actions)
    with h5py.File(tmp_path / "mixed" / "data" / "main_data.hdf5", "r") as f:
        acted = f["episode_0"]["infos"]["acted_by"]
        assert acted.dtype == np.uint8 and acted.shape == (mixed[0].steps,)
    meta = json.loads((tmp_path / "mixed" / "data" / "metadata.json").read_text())
    assert meta["demogym"]["beta"] == 0.5
    # a plain dataset has no acted_by, on disk or loaded
    run(endpoint, out=tmp_path / "plain", **NOISE)
    with h5py.File(tmp_path / "plain" / "data" / "main_data.hdf5", "r") as f:
        assert list(f["episode_0"]["infos"].keys()) == ["teacher_action"]
    assert all(e.acted_by is None for e in demogym.load_dataset(tmp_path / "plain"))


def test_bad_beta_and_bad_pupils_name_the_field(endpoint):
    for bad in (1.5, -0.1, float("nan")):
        with pytest.raises(InvalidArgumentError, match=r"beta must be a number in \[0, 1\]"):
            run(endpoint, policy=pupil(), beta=bad)
    with pytest.raises(InvalidArgumentError, match="beta .* needs a pupil"):
        run(endpoint, beta=0.5)
    furuta = pupil("FurutaSwingUp-v0", ("alpha", "alpha_dot", "beta", "beta_dot"))
    with pytest.raises(InvalidArgumentError, match="Demonstrate.pupil does not fit"):
        run(endpoint, policy=furuta, beta=0.5)
    with pytest.raises(InvalidArgumentError, match="Demonstrate.pupil does not fit"):
        run(endpoint, policy=pupil(layout=("x", "phi")), beta=0.5)
    with pytest.raises(TypeError, match="MlpPolicy"):  # callables: test_dagger_client.py
        run(endpoint, policy="policy.json", beta=0.5)


# the same hand values as tests/core/statistics_test.cc
def test_wilson_interval_hand_values():
    low, high = statistics.wilson_interval(0, 36)
    assert low == 0.0 and high == pytest.approx(0.096419, abs=5e-6)
    low, high = statistics.wilson_interval(35, 36)
    assert low == pytest.approx(0.858303, abs=5e-6) and high == pytest.approx(0.995080, abs=5e-6)
    low, high = statistics.wilson_interval(36, 36)
    assert low == pytest.approx(0.903581, abs=5e-6) and high == 1.0
    for bad in ((0, 0), (-1, 36), (37, 36)):
        with pytest.raises(ValueError):
            statistics.wilson_interval(*bad)


def test_median_min_max_iqm_hand_values():
    x = [7, 1, 3, 9, 5, 2, 8, 4]
    assert statistics.median(x) == 4.5
    assert statistics.minimum(x) == 1.0 and statistics.maximum(x) == 9.0
    assert statistics.interquartile_mean(x) == 4.75
    assert statistics.median([10, 0, 4, 6, 100]) == 6.0
    assert statistics.interquartile_mean([10, 0, 4, 6, 100]) == pytest.approx(20 / 3, rel=1e-15)
    assert statistics.interquartile_mean([1, 2, 6]) == 3.0
    for f in (statistics.median, statistics.minimum, statistics.maximum,
              statistics.interquartile_mean):
        with pytest.raises(ValueError):
            f([])


def test_iqm_is_scipys_trim_mean():
    stats = pytest.importorskip("scipy.stats")
    rng = np.random.default_rng(0)
    for n in range(1, 14):
        x = rng.normal(size=n)
        assert statistics.interquartile_mean(x) == pytest.approx(stats.trim_mean(x, 0.25),
                                                                 rel=1e-12)
