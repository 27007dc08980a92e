"""Conformance checks of demogym against the real Gymnasium, run by
test_gymnasium_conformance.py in a subprocess that imports Gymnasium first
(the test process itself may run without it). `python3 gymnasium_checks.py
NAME ENDPOINT` runs the check NAME against the server at ENDPOINT."""
import sys
import warnings
from typing import Any, Callable, Dict, List

import gymnasium
import numpy as np
from gymnasium.envs.registration import EnvSpec
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AsyncVectorEnv, AutoresetMode, SyncVectorEnv

import demogym
from demogym.registration import BUILTIN_ENVS

CARTPOLE = "CartPoleSwingUp-v0"
GYM_CARTPOLE = "demogym/" + CARTPOLE


def _quiet_check_env(env: Any) -> None:
    """check_env, its advice about unbounded observation spaces and
    asymmetric action bounds silenced (the envs' spaces are physical).
    The render check runs: check_env re-makes the env in every listed
    render mode (rgb_array; human only where a window can be shown)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*(infinity|symmetric and normalized).*")
        check_env(env)


def check_env_every_env(endpoint: str) -> None:
    """check_env on every env the server lists, made by demogym.make and by
    gymnasium.make; env.spec is Gymnasium's, demogym_spec demogym's."""
    ids = sorted(demogym.list_envs(endpoint))
    assert ids, "the server lists no env"
    for env_id in ids:
        with demogym.make(env_id, endpoint=endpoint, seed=5) as env:
            assert isinstance(env.spec, EnvSpec)
            assert env.spec.id == "demogym/" + env_id and env.spec.nondeterministic is False
            assert env.spec.entry_point == "demogym.envs:RemoteEnv"
            assert env.spec.kwargs == {"env_id": env_id, "endpoint": endpoint, "seed": 5}
            assert env.spec.max_episode_steps == env.demogym_spec.max_episode_steps
            assert env.demogym_spec.id == env_id and env.unwrapped is env
            _quiet_check_env(env)
        made = gymnasium.make("demogym/" + env_id, endpoint=endpoint)
        try:
            _quiet_check_env(made.unwrapped)
        finally:
            made.close()


def check_registry_matches_server(endpoint: str) -> None:
    """The static table of registered ids is the server's ListEnvs."""
    specs = demogym.list_envs(endpoint)
    assert {i: s.max_episode_steps for i, s in specs.items()} == BUILTIN_ENVS
    for env_id, steps in BUILTIN_ENVS.items():
        spec = gymnasium.spec("demogym/" + env_id)
        assert spec.entry_point == "demogym.envs:RemoteEnv"
        assert spec.vector_entry_point == "demogym.envs:RemoteVectorEnv"
        assert spec.max_episode_steps == steps and spec.kwargs == {"env_id": env_id}
    demogym.registration.register_envs()  # a second time is a no-op


def _wrapper_chain(env: Any) -> List[str]:
    names = []
    while isinstance(env, gymnasium.Wrapper):
        names.append(type(env).__name__)
        env = env.env
    return names + [type(env).__name__]


def check_make_and_make_vec(endpoint: str) -> None:
    """gymnasium.make / make_vec by the registered id, options passed through."""
    env = gymnasium.make(GYM_CARTPOLE, endpoint=endpoint, sensor_noise_deg=1)
    try:
        assert _wrapper_chain(env) == ["TimeLimit", "OrderEnforcing", "PassiveEnvChecker",
                                       "RemoteEnv"]
        assert env.unwrapped.options == {"sensor_noise_deg": 1}
        assert env.unwrapped.endpoint == endpoint
        assert env.spec.kwargs["sensor_noise_deg"] == 1 and env.spec.max_episode_steps == 3000
        obs, info = env.reset(seed=3)
        assert obs.shape == (4,) and info["episode_seed"] == 3
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs) and isinstance(reward, float)
    finally:
        env.close()
    # make's max_episode_steps is TimeLimit's
    env = gymnasium.make(GYM_CARTPOLE, max_episode_steps=7, endpoint=endpoint)
    try:
        env.reset(seed=1)
        ends = [env.step(np.zeros(1))[3] for _ in range(7)]
        assert ends == [False] * 6 + [True]
    finally:
        env.close()
    # the default vectorization is demogym's one-message vector env
    vec = gymnasium.make_vec(GYM_CARTPOLE, num_envs=3, endpoint=endpoint, max_episode_steps=50)
    try:
        assert isinstance(vec, demogym.RemoteVectorEnv) and vec.num_envs == 3
        assert vec.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
        obs, _ = vec.reset(seed=4)
        assert obs.shape == (3, 4)
        assert vec.step(np.zeros((3, 1)))[0].shape == (3, 4)
    finally:
        vec.close()
    for mode, cls in (("sync", SyncVectorEnv), ("async", AsyncVectorEnv)):
        vec = gymnasium.make_vec(GYM_CARTPOLE, num_envs=2, vectorization_mode=mode,
                                 endpoint=endpoint)
        try:
            assert isinstance(vec, cls)
            obs, _ = vec.reset(seed=4)
            assert obs.shape == (2, 4)
            vec.step(np.zeros((2, 1)))
        finally:
            vec.close()


def check_wrappers(endpoint: str) -> None:
    """Gymnasium's common wrappers over demogym.make."""
    from gymnasium.wrappers import (ClipAction, NormalizeObservation, PassiveEnvChecker,
                                    RecordEpisodeStatistics, RescaleAction, TimeLimit)
    base = demogym.make(CARTPOLE, endpoint=endpoint)
    # ClipAction to RescaleAction's [-1, 1] (ClipAction's own space is unbounded)
    env = RecordEpisodeStatistics(NormalizeObservation(TimeLimit(ClipAction(RescaleAction(
        PassiveEnvChecker(base), -1.0, 1.0)), max_episode_steps=25)))
    try:
        env.reset(seed=2)
        steps, info, truncated = 0, {}, False
        while not truncated:
            _, _, terminated, truncated, info = env.step(np.array([2.0]))  # clipped to 1
            steps += 1
            assert not terminated
            truncated = truncated or terminated
        assert steps == 25 and info["episode"]["l"] == 25
        # RescaleAction(ClipAction(2.0)) = the env's high bound
        assert info["applied_action"].tolist() == [20.0]
    finally:
        env.close()
    assert base.closed


def _actions(n: int, steps: int) -> np.ndarray:
    return np.random.default_rng(11).uniform(-20.0, 20.0, size=(steps, n, 1))


def _roll(vec: Any, actions: np.ndarray) -> Dict[str, np.ndarray]:
    obs, _ = vec.reset(seed=[21 + i for i in range(vec.num_envs)])
    out: Dict[str, List[np.ndarray]] = {"obs": [obs], "reward": [], "terminated": [],
                                        "truncated": []}
    for a in actions:
        obs, reward, terminated, truncated, _ = vec.step(a)
        for key, value in (("obs", obs), ("reward", reward), ("terminated", terminated),
                           ("truncated", truncated)):
            out[key].append(np.asarray(value))
    return {k: np.stack(v) for k, v in out.items()}


def _compare_to_sync(endpoint: str, ours: Any, make_one: Callable[[int], Callable[[], Any]],
                     steps: int, other_cls: Any = SyncVectorEnv) -> None:
    n = ours.num_envs
    other = other_cls([make_one(i) for i in range(n)])
    try:
        actions = _actions(n, steps)
        a, b = _roll(ours, actions), _roll(other, actions)
        episodes = int(b["terminated"].sum() + b["truncated"].sum())
        assert episodes >= 2 * n, f"only {episodes} episodes ended in {steps} steps"
        for key in a:
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    finally:
        ours.close()
        other.close()


def check_autoreset_matches_sync(endpoint: str) -> None:
    """RemoteVectorEnv's NEXT_STEP autoreset step for step as Gymnasium's
    SyncVectorEnv of the same envs (same seeds, same actions), with 1 and 3
    envs, 300 steps, episodes ending by truncation."""
    for n in (3, 1):
        ours = demogym.make_vec(CARTPOLE, n, endpoint=endpoint, seed=100,
                                max_episode_steps=40)
        _compare_to_sync(endpoint, ours, lambda i: lambda: demogym.make(
            CARTPOLE, endpoint=endpoint, seed=100 + i, max_episode_steps=40), 300)


def check_async_vector_env(endpoint: str) -> None:
    """AsyncVectorEnv over demogym.make (env_fns cloudpickled to forked
    workers), with an endpoint and with each worker's own embedded server;
    the same observations as demogym's vector env."""
    ours = demogym.make_vec(CARTPOLE, 2, endpoint=endpoint, seed=7, max_episode_steps=30)
    _compare_to_sync(endpoint, ours, lambda i: lambda: demogym.make(
        CARTPOLE, endpoint=endpoint, seed=7 + i, max_episode_steps=30), 100,
        other_cls=AsyncVectorEnv)
    # the forked workers see this process's embedded server and start their own
    ours = demogym.make_vec(CARTPOLE, 2, seed=7, max_episode_steps=30)
    _compare_to_sync(endpoint, ours, lambda i: lambda: demogym.make(
        CARTPOLE, seed=7 + i, max_episode_steps=30), 100, other_cls=AsyncVectorEnv)


def _roll_async(vec: Any, actions: np.ndarray) -> Dict[str, np.ndarray]:
    """_roll by reset_async / reset_wait and step_async / step_wait, as code
    written for AsyncVectorEnv does."""
    vec.reset_async(seed=[21 + i for i in range(vec.num_envs)])
    obs, _ = vec.reset_wait()
    out: Dict[str, List[np.ndarray]] = {"obs": [obs], "reward": [], "terminated": [],
                                        "truncated": []}
    for a in actions:
        vec.step_async(a)
        obs, reward, terminated, truncated, _ = vec.step_wait()
        for key, value in (("obs", obs), ("reward", reward), ("terminated", terminated),
                           ("truncated", truncated)):
            out[key].append(np.asarray(value))
    return {k: np.stack(v) for k, v in out.items()}


def check_step_async_matches_gymnasium(endpoint: str) -> None:
    """make_vec(4, batch_size=2) (two slices in flight) by reset_async /
    reset_wait and step_async / step_wait against Gymnasium's AsyncVectorEnv and SyncVectorEnv of
    demogym.make envs with the same seeds and actions: the same values step
    for step through NEXT_STEP autoresets; Gymnasium's own errors for
    step_wait without step_async and step_async twice."""
    from gymnasium.error import AlreadyPendingCallError, NoAsyncCallError
    ours = demogym.make_vec(CARTPOLE, 4, endpoint=endpoint, seed=100, batch_size=2,
                            max_episode_steps=40)
    try:
        assert ours.num_slices == 2
        ours.reset(seed=0)
        try:
            ours.step_wait()
            raise AssertionError("step_wait without step_async did not raise")
        except NoAsyncCallError:
            pass
        ours.step_async(np.zeros((4, 1)))
        try:
            ours.step_async(np.zeros((4, 1)))
            raise AssertionError("step_async twice did not raise")
        except AlreadyPendingCallError:
            pass
        ours.step_wait()
        actions = _actions(4, 200)
        a = _roll_async(ours, actions)
    finally:
        ours.close()
    make_one = lambda i: lambda: demogym.make(  # noqa: E731
        CARTPOLE, endpoint=endpoint, seed=100 + i, max_episode_steps=40)
    for cls, roll in ((AsyncVectorEnv, _roll_async), (SyncVectorEnv, _roll)):
        other = cls([make_one(i) for i in range(4)])
        try:
            b = roll(other, actions)
        finally:
            other.close()
        assert int(b["truncated"].sum()) >= 8, "too few episodes ended"
        for key in a:
            np.testing.assert_array_equal(a[key], b[key], err_msg=f"{cls.__name__} {key}")


def check_send_recv_matches_sync(endpoint: str) -> None:
    """EnvPool's send / recv on make_vec(6, batch_size=2) (three slices),
    double-buffered (each slice re-sent as soon as it is received, so the
    slices run at different paces), each env's t-th action actions[t, i]:
    every env's observations, rewards and flags are those of Gymnasium's
    SyncVectorEnv of the same envs, NEXT_STEP autoresets included;
    info['env_id'] names the slice's envs."""
    n, steps = 6, 120
    actions = _actions(n, steps + 1)
    ours = demogym.make_vec(CARTPOLE, n, endpoint=endpoint, seed=100, batch_size=2,
                            max_episode_steps=25)
    got: Dict[int, List[tuple]] = {i: [] for i in range(n)}
    try:
        obs, _ = ours.reset(seed=[21 + i for i in range(n)])
        count = np.zeros(n, dtype=int)
        for k in range(3):
            ids = np.array([2 * k + 1, 2 * k])  # env_ids in any order within the slice
            ours.send(actions[0, ids], ids)
        while count.min() < steps:
            o, r, term, trunc, info = ours.recv()
            ids = info["env_id"]
            assert ids.dtype == np.int32 and ids.tolist() in ([0, 1], [2, 3], [4, 5])
            for j, i in enumerate(ids):
                got[int(i)].append((o[j].tobytes(), r[j], term[j], trunc[j]))
            count[ids] += 1
            if count[ids].max() < steps:
                ours.send(actions[count[ids], ids], ids)
        while any(r is not None for r in ours._in_flight):
            ours.recv()
    finally:
        ours.close()
    other = SyncVectorEnv([lambda i=i: demogym.make(CARTPOLE, endpoint=endpoint, seed=100 + i,
                                                    max_episode_steps=25) for i in range(n)])
    try:
        other.reset(seed=[21 + i for i in range(n)])
        want: Dict[int, List[tuple]] = {i: [] for i in range(n)}
        for t in range(steps):
            o, r, term, trunc, _ = other.step(actions[t])
            for i in range(n):
                want[i].append((o[i].tobytes(), r[i], term[i], trunc[i]))
    finally:
        other.close()
    assert sum(w[3] for i in range(n) for w in want[i]) >= 2 * n, "too few episodes ended"
    for i in range(n):
        assert got[i][:steps] == want[i], f"env {i}"


def _same_rollout(a: Any, b: Any, seed: int, steps: int) -> None:
    """a and b reset with `seed` and step the same actions to the same values."""
    first, second = a.reset(seed=seed), b.reset(seed=seed)
    assert np.array_equal(first[0], second[0]), (first[0], second[0])
    actions = np.random.default_rng(seed).uniform(-1, 1, (steps,) + a.action_space.shape)
    for action in actions:
        x, y = a.step(action), b.step(action)
        assert all(np.array_equal(u, v) for u, v in zip(x[:4], y[:4])), (x, y)


def check_pickle(endpoint: str) -> None:
    """pickle.loads(pickle.dumps(env)) of gymnasium.make's wrapped env (with
    an endpoint, and on the embedded server) and of gymnasium.make_vec's
    vector env: the copy is a new env of the same spec and options on a new
    connection, stepping as the original from the same seed."""
    import pickle
    for kwargs in ({"endpoint": endpoint}, {}):
        env = gymnasium.make(GYM_CARTPOLE, sensor_noise_deg=1, max_episode_steps=40, **kwargs)
        env.reset(seed=1)
        env.step(env.action_space.sample())  # mid-episode: the copy starts afresh
        copy = pickle.loads(pickle.dumps(env))
        try:
            assert copy.spec == env.spec and copy.unwrapped.options == env.unwrapped.options
            assert copy.unwrapped.client is not env.unwrapped.client
            if kwargs:
                assert copy.unwrapped.endpoint == endpoint
            assert copy.unwrapped.handle != env.unwrapped.handle or not kwargs
            _same_rollout(env, copy, seed=9, steps=60)  # past the 40-step TimeLimit
        finally:
            env.close()
            copy.close()
    venv = gymnasium.make_vec(GYM_CARTPOLE, num_envs=3, endpoint=endpoint, sensor_noise_deg=1)
    copy = pickle.loads(pickle.dumps(venv))
    try:
        assert copy.num_envs == 3 and copy.unwrapped.options == venv.unwrapped.options
        _same_rollout(venv, copy, seed=4, steps=30)
    finally:
        venv.close()
        copy.close()


CHECKS = {name: f for name, f in globals().items() if name.startswith("check_")
          and callable(f) and name != "check_env"}

if __name__ == "__main__":
    CHECKS[sys.argv[1]](sys.argv[2])
    print("ok", sys.argv[1])
