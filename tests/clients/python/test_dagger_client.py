"""DAgger with any Python pupil: collect(policy=callable, beta=...) runs the
mixture client-side over an env made with label_with_teacher
(demogym.data.mixing) and returns the server-side episodes' fields."""
import json
import math

import numpy as np
import pytest

import demogym
from demogym.errors import InvalidArgumentError
from test_dagger_collect import NOISE, pupil

ENV = "CartPoleSwingUp-v0"
NAMES = ["x", "x_dot", "theta", "theta_dot"]  # the env's observation names
FIELDS = ("observations", "actions", "rewards", "terminations", "truncations",
          "teacher_actions", "states", "initial_state")


def run(endpoint, **kwargs):
    args = dict(env_id=ENV, teacher="bangbang-pd", episodes=3, seed=5, init="random",
                duration_s=1.5, endpoint=endpoint, progress=False)
    args.update(kwargs)
    return demogym.collect(**args)


def assert_same_episodes(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert (x.seed, x.id, x.success) == (y.seed, y.id, y.success)
        for field in FIELDS:
            u, v = getattr(x, field), getattr(y, field)
            assert u.shape == v.shape and u.dtype == v.dtype, field
            np.testing.assert_array_equal(u, v, err_msg=field)


@pytest.mark.parametrize("init", ["fixed", "random", "explicit"])
def test_beta_zero_client_side_is_the_server_side_pupil_bit_for_bit(endpoint, init):
    # MlpPolicy equals the C++ network bit for bit and the env's streams are
    # the episode seed's on both paths, so the trajectories are equal exactly
    p = pupil().bind(NAMES)
    extra = dict(initial_states=[[0.1, 0.0, 2.5, 0.3]]) if init == "explicit" else {}
    server = run(endpoint, policy=p, beta=0.0, init=init, **extra, **NOISE)
    client = run(endpoint, policy=lambda obs: p(obs), beta=0.0, init=init, **extra, **NOISE)
    assert_same_episodes(server, client)  # executed trajectory and the teacher's labels
    for e in client:
        assert e.acted_by.dtype == np.uint8
        np.testing.assert_array_equal(e.acted_by, np.zeros(e.steps, dtype=np.uint8))
        assert e.observations.shape == (e.steps + 1, 4)
        assert e.teacher_actions.shape == (e.steps + 1, 1)
        assert not np.array_equal(e.actions, np.clip(e.teacher_actions[:-1], -20, 20))
    if init == "fixed":
        np.testing.assert_array_equal(client[0].initial_state, [0.0, 0.0, math.pi, 0.0])


def test_beta_one_client_side_is_a_plain_collect(endpoint):
    plain = run(endpoint, **NOISE)
    mixed = run(endpoint, policy=pupil().bind(NAMES).act, beta=1.0, **NOISE)
    assert_same_episodes(plain, mixed)
    for e in mixed:
        np.testing.assert_array_equal(e.acted_by, np.ones(e.steps, dtype=np.uint8))
    assert mixed.metadata["demogym"]["beta"] == 1.0
    assert mixed.metadata["demogym"]["pupil"]["run"] == "client-side"


def test_the_mixture_follows_acted_by_and_a_seed_repeats_it(endpoint, tmp_path):
    # no actuator noise: applied = clip(teacher label) or clip(pupil(obs))
    p = pupil().bind(NAMES)
    calls = []

    def counting(obs):
        calls.append(obs)
        return p.act(obs)

    beta = 0.4
    d = run(endpoint, policy=counting, beta=beta, episodes=6, duration_s=2.0,
            sensor_noise_deg=1.0, out=tmp_path / "mixed")
    steps = teacher = 0
    for e in d:
        by_teacher = np.clip(e.teacher_actions[:-1], -20, 20)
        by_pupil = np.clip(p.act(e.observations[:-1]), -20, 20)
        np.testing.assert_array_equal(
            e.actions, np.where(e.acted_by[:, None] == 1, by_teacher, by_pupil))
        assert (by_teacher != by_pupil).mean() > 0.9  # the check can tell them apart
        # the Bernoulli draws: numpy's generator of the episode seed, one per step
        draws = np.random.default_rng(e.seed).random(e.steps)
        np.testing.assert_array_equal(e.acted_by, (draws < beta).astype(np.uint8))
        steps += e.steps
        teacher += int(e.acted_by.sum())
    # the pupil sees every observation, whoever acts: all six episodes at once
    assert sum(len(c) for c in calls) == steps and calls[0].shape == (6, 4)
    assert abs(teacher / steps - beta) <= 4 * math.sqrt(beta * (1 - beta) / steps)
    again = run(endpoint, policy=p.act, beta=beta, episodes=6, duration_s=2.0,
                sensor_noise_deg=1.0)
    assert_same_episodes(d, again)
    for a, b in zip(d, again):
        np.testing.assert_array_equal(a.acted_by, b.acted_by)
    other = run(endpoint, policy=p.act, beta=beta, episodes=1, seed=99, duration_s=2.0)
    assert not np.array_equal(other[0].acted_by[:50], d[0].acted_by[:50])
    # on disk as the server-side DAgger datasets
    back = demogym.load_dataset(tmp_path / "mixed")
    for a, b in zip(d, back):
        np.testing.assert_array_equal(a.acted_by, b.acted_by)
        np.testing.assert_array_equal(a.teacher_actions, b.teacher_actions)
    meta = json.loads((tmp_path / "mixed" / "data" / "metadata.json").read_text())
    assert meta["demogym"]["beta"] == beta
    assert meta["demogym"]["pupil"] == {"callable": counting.__qualname__, "run": "client-side"}


def test_bad_beta_and_bad_pupils_raise_value_errors(endpoint):
    for bad in (1.5, -0.1, float("nan"), "half", None):
        with pytest.raises(ValueError, match=r"beta must be a number in \[0, 1\]"):
            run(endpoint, policy=lambda obs: [0.0], beta=bad)
    with pytest.raises(ValueError, match="returned 2 action values"):
        run(endpoint, policy=lambda obs: [0.0, 1.0], beta=0.5)
    with pytest.raises(ValueError, match="non-finite action"):
        run(endpoint, policy=lambda obs: [math.nan], beta=1.0)
    with pytest.raises(TypeError, match="MlpPolicy .* or a callable"):
        run(endpoint, policy="policy.json", beta=0.5)
    with pytest.raises(InvalidArgumentError, match="max_episode_steps"):
        run(endpoint, policy=lambda obs: [0.0], beta=0.5, max_episode_steps=10)
    with pytest.raises(demogym.NotFoundError, match="unknown teacher 'no-such-teacher'"):
        run(endpoint, policy=lambda obs: [0.0], beta=0.5, teacher="no-such-teacher")
