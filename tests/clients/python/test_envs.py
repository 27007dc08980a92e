"""demogym.make / make_vec against a real demogym-server: the checks of
Gymnasium's env_checker, NEXT_STEP autoreset, and bad input."""
import numpy as np
import pytest

import demogym
from demogym._proto import pb

ENV = "CartPoleSwingUp-v0"


@pytest.fixture
def env(endpoint):
    e = demogym.make(ENV, endpoint=endpoint, sensor_noise_deg=1)
    yield e
    e.close()


# ---------------------------------------------------------------- env_checker

def test_spaces_are_valid_boxes(env):
    for space, dim in ((env.observation_space, 4), (env.action_space, 1)):
        assert space.shape == (dim,) and space.dtype == np.float64
        assert np.all(space.low <= space.high)
        space.seed(0)
        assert space.contains(space.sample())
    assert np.isinf(env.observation_space.low[0]) and np.isinf(env.observation_space.high[0])
    assert env.observation_space.low[2] == 0.0 and env.observation_space.high[2] == 2 * np.pi
    assert env.action_space.low.tolist() == [-20.0] and env.action_space.high.tolist() == [20.0]


def test_spec_and_metadata(env):
    assert env.spec is None or (env.spec.id == "demogym/" + ENV and
                                not env.spec.nondeterministic)  # Gymnasium's EnvSpec
    spec = env.demogym_spec
    assert spec.id == ENV and spec.max_episode_steps == 3000 and spec.dt == 0.01
    assert env.max_episode_steps == 3000 and env.dt == 0.01
    assert env.demogym_spec.observation_names == ["x", "x_dot", "theta", "theta_dot"]
    assert spec.state_names == spec.observation_names and spec.state_dim == 4
    assert "bangbang-pd" in env.demogym_spec.teachers
    assert env.demogym_spec.options["sensor_noise_deg"] == 0.0  # the default
    assert isinstance(env.metadata, dict) and env.metadata["render_fps"] == 100
    assert env.unwrapped is env


def test_reset_returns_obs_in_space_and_info(env):
    result = env.reset(seed=1)
    assert isinstance(result, tuple) and len(result) == 2
    obs, info = result
    assert isinstance(obs, np.ndarray) and obs.dtype == np.float64
    assert env.observation_space.contains(obs)
    assert isinstance(info, dict)
    assert info["episode_seed"] == 1 and info["elapsed_steps"] == 0
    assert info["state"].shape == (4,) and "success" not in info


def test_reset_seeds_are_deterministic(env):
    a, _ = env.reset(seed=123)
    b, _ = env.reset(seed=123)
    c, _ = env.reset(seed=456)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_seedless_resets_continue_the_stream(endpoint):
    def first_obs(seed):
        with demogym.make(ENV, endpoint=endpoint, seed=seed) as e:
            return [e.reset()[0] for _ in range(3)]
    a, b, c = first_obs(7), first_obs(7), first_obs(8)
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not np.array_equal(a[0], a[1]) and not np.array_equal(a[0], c[0])


def test_reset_with_empty_options_and_initial_state(endpoint):
    with demogym.make(ENV, endpoint=endpoint) as e:
        e.reset(options={})
        start = [0.1, -0.2, 3.0, 0.5]
        obs, info = e.reset(seed=3, options={"initial_state": start})
        assert info["state"].tolist() == start
        assert np.allclose(obs, start)  # no noise; theta already in [0, 2pi)
        with pytest.raises(ValueError, match="4 values"):
            e.reset(options={"initial_state": [0.0, 1.0]})


def test_step_returns_the_five_tuple(env):
    env.reset(seed=5)
    result = env.step(np.array([1.0]))
    assert isinstance(result, tuple) and len(result) == 5
    obs, reward, terminated, truncated, info = result
    assert isinstance(obs, np.ndarray) and obs.shape == (4,) and obs.dtype == np.float64
    assert env.observation_space.contains(obs)
    assert type(reward) is float
    assert type(terminated) is bool and type(truncated) is bool
    assert truncated is False and terminated is False
    assert isinstance(info, dict) and info["elapsed_steps"] == 1
    assert info["applied_action"].tolist() == [1.0] and info["action_clipped"] is False


def test_same_seed_and_actions_give_equal_trajectories(endpoint):
    actions = np.random.default_rng(0).uniform(-20, 20, size=(100, 1))

    def rollout(seed):
        with demogym.make(ENV, endpoint=endpoint, sensor_noise_deg=1,
                          actuator_noise_power=0.1) as e:
            out = [e.reset(seed=seed)[0]]
            for a in actions:
                obs, reward, _, _, _ = e.step(a)
                out += [obs, reward]
            return out
    a, b, c = rollout(11), rollout(11), rollout(12)
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not all(np.array_equal(x, y) for x, y in zip(a, c))


def test_close_twice(endpoint):
    e = demogym.make(ENV, endpoint=endpoint)
    e.reset(seed=0)
    e.close()
    e.close()
    assert e.closed


def test_truncation_then_step_needs_reset(endpoint):
    with demogym.make(ENV, endpoint=endpoint, max_episode_steps=3) as e:
        assert e.demogym_spec.max_episode_steps == 3
        e.reset(seed=0)
        flags = [e.step([0.0])[3] for _ in range(3)]
        assert flags == [False, False, True]
        with pytest.raises(demogym.FailedPreconditionError, match="call Reset") as err:
            e.step([0.0])
        assert err.value.code == "FAILED_PRECONDITION"


def test_final_info_has_success(endpoint):
    with demogym.make(ENV, endpoint=endpoint, max_episode_steps=5) as e:
        e.reset(seed=0, options={"initial_state": [0.0, 0.0, 0.0, 0.0]})
        for _ in range(4):
            assert "success" not in e.step([0.0])[4]
        info = e.step([0.0])[4]
        assert info["success"] is True  # balanced upright at rest throughout


def test_label_with_teacher(endpoint):
    with demogym.make(ENV, endpoint=endpoint, label_with_teacher="bangbang-pd") as e:
        _, info = e.reset(seed=0)
        assert info["teacher_action"].shape == (1,)
        assert e.step([0.0])[4]["teacher_action"].shape == (1,)


def test_clipped_action_is_reported(env):
    env.reset(seed=0)
    info = env.step([50.0])[4]
    assert info["action_clipped"] is True and info["applied_action"].tolist() == [20.0]


# ---------------------------------------------------------------- bad input

def test_unknown_env_raises_with_the_servers_message(endpoint):
    with pytest.raises(demogym.NotFoundError) as err:
        demogym.make("NoSuchEnv-v0", endpoint=endpoint)
    assert err.value.code == "NOT_FOUND"
    assert "NoSuchEnv-v0" in str(err.value) and ENV in err.value.message


def test_bad_option_raises_invalid_argument(endpoint):
    with pytest.raises(demogym.InvalidArgumentError) as err:
        demogym.make(ENV, endpoint=endpoint, no_such_option=1.0)
    assert "no_such_option" in err.value.message


def test_wrong_action_shape_is_a_value_error(env):
    env.reset(seed=0)
    for bad in ([1.0, 2.0], np.zeros((1, 1)), []):
        with pytest.raises(ValueError, match=r"expected \(1,\)"):
            env.step(bad)
    obs, *_ = env.step(0.5)  # a scalar for a one-component action is fine
    assert obs.shape == (4,)


def test_wrong_action_count_is_refused_by_the_server(env):
    env.reset(seed=0)
    with pytest.raises(demogym.InvalidArgumentError, match="got 2") as err:
        env.client.call("step", pb.Step(handle=env.handle, actions=[1.0, 2.0]))
    assert err.value.code == "INVALID_ARGUMENT"


def test_nan_action_raises_with_the_servers_message(env):
    env.reset(seed=0)
    with pytest.raises(demogym.InvalidArgumentError, match="NaN") as err:
        env.step([np.nan])
    assert "force" in err.value.message and "finite" in err.value.message
    with pytest.raises(ValueError, match="infinite"):  # InvalidArgumentError is a ValueError
        env.step([np.inf])
    env.step([0.0])  # a refused request changes nothing


def test_step_before_reset(endpoint):
    with demogym.make(ENV, endpoint=endpoint) as e:
        with pytest.raises(demogym.FailedPreconditionError, match="Reset first"):
            e.step([0.0])


# ---------------------------------------------------------------- vector env

def test_vector_env_shapes(endpoint):
    with demogym.make_vec(ENV, 3, endpoint=endpoint, sensor_noise_deg=1) as v:
        assert v.num_envs == 3
        assert v.single_observation_space.shape == (4,) and v.single_action_space.shape == (1,)
        assert v.observation_space.shape == (3, 4) and v.action_space.shape == (3, 1)
        assert v.metadata["autoreset_mode"] == demogym.envs.NEXT_STEP
        if not demogym.HAVE_GYMNASIUM:
            assert v.metadata["autoreset_mode"] == "next_step"
        obs, infos = v.reset(seed=5)
        assert obs.shape == (3, 4) and obs.dtype == np.float64
        assert infos["episode_seed"].tolist() == [5, 6, 7] and infos["_episode_seed"].all()
        assert infos["state"].shape == (3, 4)
        obs, rewards, terminated, truncated, infos = v.step(np.zeros((3, 1)))
        assert obs.shape == (3, 4) and v.observation_space.contains(obs)
        assert rewards.shape == (3,) and rewards.dtype == np.float64
        assert terminated.dtype == bool and truncated.dtype == bool
        assert not terminated.any() and not truncated.any()
        assert infos["elapsed_steps"].tolist() == [1, 1, 1]
        v.step(np.zeros(3))  # (n,) for a one-component action
        with pytest.raises(ValueError, match=r"expected \(3, 1\)"):
            v.step(np.zeros((2, 1)))
        with pytest.raises(ValueError):
            v.reset(seed=[1, 2])


def test_vector_env_equals_single_envs(endpoint):
    actions = np.random.default_rng(1).uniform(-5, 5, size=(20, 3, 1))
    with demogym.make_vec(ENV, 3, endpoint=endpoint, sensor_noise_deg=1) as v:
        obs, _ = v.reset(seed=[10, 20, 30])
        vector = [obs]
        for a in actions:
            vector.append(v.step(a)[0])
    for i, seed in enumerate((10, 20, 30)):
        with demogym.make(ENV, endpoint=endpoint, sensor_noise_deg=1) as e:
            single = [e.reset(seed=seed)[0]]
            for a in actions:
                single.append(e.step(a[i])[0])
        assert all(np.array_equal(x[i], y) for x, y in zip(vector, single))


def test_vector_reset_initial_states(endpoint):
    with demogym.make_vec(ENV, 2, endpoint=endpoint) as v:
        _, infos = v.reset(seed=0, options={"initial_state": [0.0, 0.0, 1.0, 0.0]})
        assert infos["state"].tolist() == [[0.0, 0.0, 1.0, 0.0]] * 2
        states = [[0.0, 0.0, 1.0, 0.0], [0.5, 0.0, 2.0, 0.0]]
        _, infos = v.reset(seed=0, options={"initial_states": states})
        assert infos["state"].tolist() == states


@pytest.mark.parametrize("num_envs", [1, 3])
def test_vector_next_step_autoreset(endpoint, num_envs):
    """Episodes of 3 steps: step 3 truncates, step 4 resets (reward 0, flags
    False, info autoreset, a new episode seed, elapsed_steps 0), step 5 runs."""
    n = num_envs
    with demogym.make_vec(ENV, n, endpoint=endpoint, seed=9, max_episode_steps=3) as v:
        obs, infos = v.reset()
        first_seeds = infos["episode_seed"].copy()
        zeros = np.zeros((n, 1))
        for k in (1, 2):
            _, _, term, trunc, infos = v.step(zeros)
            assert not trunc.any() and not term.any() and "autoreset" not in infos
        _, _, term, trunc, infos = v.step(zeros)
        assert trunc.all() and not term.any()
        assert infos["elapsed_steps"].tolist() == [3] * n
        obs, rewards, term, trunc, infos = v.step(np.full((n, 1), 7.0))
        assert infos["autoreset"].all() and infos["_autoreset"].all()
        assert rewards.tolist() == [0.0] * n and not term.any() and not trunc.any()
        assert infos["elapsed_steps"].tolist() == [0] * n
        assert not np.any(infos["episode_seed"] == first_seeds)
        assert np.array_equal(obs, infos["state"])  # a fresh start (no noise): obs = state
        reset_obs, reset_seeds = obs, infos["episode_seed"]
        _, _, _, _, infos = v.step(zeros)
        assert "autoreset" not in infos and infos["elapsed_steps"].tolist() == [1] * n
    # the autoreset episode is the one a second seedless reset starts
    with demogym.make_vec(ENV, n, endpoint=endpoint, seed=9, max_episode_steps=3) as w:
        w.reset()
        obs2, infos2 = w.reset()
        assert np.array_equal(obs2, reset_obs)
        assert infos2["episode_seed"].tolist() == reset_seeds.tolist()


def test_vector_close_twice(endpoint):
    v = demogym.make_vec(ENV, 2, endpoint=endpoint)
    v.close()
    v.close()
    assert v.closed
