"""Pickled envs (what Ray, multiprocessing with spawn and checkpoints need):
pickle.loads(pickle.dumps(env)) re-makes the env from its id, options and
constructor arguments on a new connection; reset with the same seed, it
steps to the same values as the original."""
import multiprocessing
import operator
import pickle

import numpy as np
import pytest

import demogym

ENV = "CartPoleSwingUp-v0"


def _rollout(env, seed: int, actions: np.ndarray):
    obs, info = env.reset(seed=seed)
    out = [(obs, info["state"])]
    for action in actions:
        obs, reward, terminated, truncated, info = env.step(action)
        out.append((obs, reward, terminated, truncated, info["state"]))
        if terminated or truncated:
            break
    return out


def _assert_same(a, b) -> None:
    assert len(a) == len(b)
    for x, y in zip(a, b):
        for u, v in zip(x, y):
            np.testing.assert_array_equal(u, v)


@pytest.mark.parametrize("where", ["endpoint", "embedded"])
def test_pickled_env_steps_as_the_original(endpoint, where):
    given = {"endpoint": endpoint} if where == "endpoint" else {}
    env = demogym.make(ENV, seed=3, sensor_noise_deg=1, actuator_noise_power=0.1,
                       max_episode_steps=50, **given)
    actions = np.random.default_rng(0).uniform(-20, 20, (60, 1))
    try:
        env.reset(seed=1)
        env.step([5.0])
        copy = pickle.loads(pickle.dumps(env))
        try:
            assert type(copy) is demogym.RemoteEnv and copy is not env
            assert copy.options == env.options == {"sensor_noise_deg": 1,
                                                   "actuator_noise_power": 0.1,
                                                   "max_episode_steps": 50}
            assert copy.spec == env.spec or copy.spec is None
            assert copy.client is not env.client
            if where == "endpoint":
                assert copy.endpoint == endpoint
            else:
                assert copy.endpoint == env.endpoint  # this process's embedded server
            original = _rollout(env, 123, actions)
            assert len(original) == 51 and original[-1][3]  # truncated at max_episode_steps
            _assert_same(original, _rollout(copy, 123, actions))
        finally:
            copy.close()
    finally:
        env.close()


def test_pickled_vector_env_steps_as_the_original(endpoint):
    venv = demogym.make_vec(ENV, 3, endpoint=endpoint, seed=2, sensor_noise_deg=1,
                            max_episode_steps=20)
    copy = pickle.loads(pickle.dumps(venv))
    try:
        assert type(copy) is demogym.RemoteVectorEnv and copy.num_envs == 3
        assert copy.options == venv.options and copy.endpoint == endpoint
        assert copy.handle != venv.handle
        actions = np.random.default_rng(1).uniform(-20, 20, (45, 3, 1))  # two autoresets
        a, b = venv.reset(seed=7), copy.reset(seed=7)
        np.testing.assert_array_equal(a[0], b[0])
        for action in actions:
            x, y = venv.step(action), copy.step(action)
            for u, v in zip(x[:4], y[:4]):
                np.testing.assert_array_equal(u, v)
            np.testing.assert_array_equal(x[4]["state"], y[4]["state"])
    finally:
        venv.close()
        copy.close()


def test_a_closed_env_pickles_too(endpoint):
    """The pickle holds the recipe, not the connection."""
    env = demogym.make(ENV, endpoint=endpoint, sensor_noise_deg=2)
    env.close()
    copy = pickle.loads(pickle.dumps(env))
    try:
        obs, _ = copy.reset(seed=0)
        assert obs.shape == (4,) and copy.options == {"sensor_noise_deg": 2}
    finally:
        copy.close()


def test_spawned_process_remakes_the_env(endpoint):
    """multiprocessing with spawn pickles the env into a fresh interpreter,
    which reaches the same server."""
    env = demogym.make(ENV, endpoint=endpoint, sensor_noise_deg=1)
    try:
        expected, _ = env.reset(seed=11)
        with multiprocessing.get_context("spawn").Pool(1) as pool:
            got, info = pool.apply(operator.methodcaller("reset", seed=11), (env,))
        np.testing.assert_array_equal(got, expected)
        assert info["episode_seed"] == 11
    finally:
        env.close()
