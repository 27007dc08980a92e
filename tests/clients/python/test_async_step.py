"""Asynchronous vector steps (docs/design.md §3.8) with real server
processes: a vector env of batch_size-env slices, each its own server handle
with several Steps in flight, steps byte for byte as one handle of all envs,
whatever order the replies come in (a deliberately slow half: two servers
behind one client, one SIGSTOPped while both halves are in flight); a reply
lost to a stopped server is retried mid-flight and applied once; a server
killed with two slices in flight gives a clear error, no hang; bad env_ids
and a slice in flight are refused; double-buffered evaluation has the
outcomes of the synchronous loop. Every server started here is stopped in a
finally."""
import contextlib
import json
import os
import signal
import threading
import time
from typing import Any, Dict, Iterator, List, Tuple

import numpy as np
import pytest

import demogym
import demogym.benchmark.evaluation as evaluation
import demogym.double_buffer as double_buffer
import demogym.learning.policies as policies
from demogym.double_buffer import DoubleBuffer
from demogym.envs import AlreadyPendingCallError, NoAsyncCallError
from demogym.errors import ServerUnavailableError
from demogym.server import EmbeddedServer

ENV = "CartPoleSwingUp-v0"
OPTIONS = {"max_episode_steps": 15}  # episodes end (truncated) every 15 steps: autoresets


@contextlib.contextmanager
def servers(bin_dir: Any, count: int) -> Iterator[List[EmbeddedServer]]:
    started: List[EmbeddedServer] = []
    try:
        for _ in range(count):
            started.append(EmbeddedServer(bin_dir / "demogym-server"))
        yield started
    finally:
        for server in started:
            with contextlib.suppress(OSError):
                os.kill(server.process.pid, signal.SIGCONT)
            server.stop()


def stop(pid: int) -> None:
    """SIGSTOP, returning once every thread of `pid` is stopped (the signal
    takes effect asynchronously: a server may still answer a request sent
    just after kill())."""
    os.kill(pid, signal.SIGSTOP)
    deadline = time.monotonic() + 5.0
    while time.monotonic() < deadline:
        states = []
        for task in os.listdir(f"/proc/{pid}/task"):
            with contextlib.suppress(OSError):
                with open(f"/proc/{pid}/task/{task}/stat") as f:
                    states.append(f.read().rpartition(")")[2].split()[0])
        if states and all(state in "tT" for state in states):
            return
        time.sleep(0.001)
    raise AssertionError(f"process {pid} did not stop")


def actions(steps: int, n: int) -> np.ndarray:
    return np.random.default_rng(3).uniform(-20.0, 20.0, size=(steps, n, 1))


def same(a: Tuple[Any, ...], b: Tuple[Any, ...], where: str) -> None:
    """Two step results byte for byte: arrays and every info key's values."""
    for x, y, name in zip(a[:-1], b[:-1], ("obs", "rewards", "terminated", "truncated")):
        assert np.asarray(x).tobytes() == np.asarray(y).tobytes(), f"{where}: {name}"
    assert sorted(a[-1]) == sorted(b[-1]), where
    for key in a[-1]:
        assert np.asarray(a[-1][key]).tobytes() == np.asarray(b[-1][key]).tobytes(), \
            f"{where}: info {key}"


@pytest.mark.parametrize("batch_size", [4, 2, 1])
def test_step_async_is_one_handle_byte_for_byte(endpoint: str, batch_size: int) -> None:
    """8 envs as 8 / batch_size slices (seed + k·M each) against one handle
    of 8: reset without a seed, with one, per-env seeds and initial states, then 40
    steps with NEXT_STEP autoresets, by step_async/step_wait and by step.
    About 1 s."""
    with demogym.make_vec(ENV, 8, endpoint=endpoint, seed=9, **OPTIONS) as one, \
            demogym.make_vec(ENV, 8, endpoint=endpoint, seed=9, batch_size=batch_size,
                             **OPTIONS) as sliced:
        assert sliced.num_slices == 8 // batch_size and sliced.batch_size == batch_size
        states = np.random.default_rng(1).uniform(-0.2, 0.2, (8, one.demogym_spec.state_dim))
        # first seedless: the Make seeds' streams (slice k: seed + k·M)
        for seed, options in ((None, None), (5, None),
                              (list(range(30, 38)), {"initial_states": states}), (None, None)):
            if seed == 5:  # Gymnasium's asynchronous reset
                sliced.reset_async(seed=seed, options=options)
                got = sliced.reset_wait()
            else:
                got = sliced.reset(seed=seed, options=options)
            same(one.reset(seed=seed, options=options), got, f"reset {seed}")
            for t, a in enumerate(actions(40, 8)):
                if t % 2:
                    sliced.step_async(a)
                    got = sliced.step_wait()
                else:
                    got = sliced.step(a)
                same(one.step(a), got, f"step {t}")


def test_slow_half_two_servers(bin_dir) -> None:
    """Slice 0 on server A, slice 1 on server B (one client, "A,B"); A is
    SIGSTOPped before each send and resumed 50 ms after B's reply, so B's
    half always arrives first: recv() gives slice 1 then 0, step_wait
    reorders, and every value is that of one handle on one server.
    About 2 s."""
    with servers(bin_dir, 2) as (a, b):
        ref = demogym.make_vec(ENV, 8, endpoint=a.endpoint, seed=4, **OPTIONS)
        env = demogym.make_vec(ENV, 8, endpoint=f"{a.endpoint},{b.endpoint}", seed=4,
                               batch_size=4, **OPTIONS)
        try:
            assert [h >> 48 for h in env._handles] == [0, 1]  # one half on each server
            same(ref.reset(seed=2), env.reset(seed=2), "reset")
            for t, act in enumerate(actions(20, 8)):
                stop(a.process.pid)
                try:
                    if t % 2:
                        env.send(act[::-1], np.arange(8)[::-1])  # any order of env_ids
                        first = env.recv()
                        assert first[-1]["env_id"].tolist() == [4, 5, 6, 7], t
                        time.sleep(0.05)
                        os.kill(a.process.pid, signal.SIGCONT)
                        second = env.recv()
                        assert second[-1]["env_id"].tolist() == [0, 1, 2, 3], t
                        expected = ref.step(act)
                        for part in (first, second):
                            ids = part[-1]["env_id"]
                            for x, y in zip(part[:4], expected[:4]):
                                assert x.tobytes() == y[ids].tobytes(), t
                            assert part[-1]["state"].tobytes() == \
                                expected[-1]["state"][ids].tobytes()
                    else:
                        env.step_async(act)
                        threading.Timer(0.05, os.kill, (a.process.pid, signal.SIGCONT)).start()
                        got = env.step_wait()
                        same(got, ref.step(act), f"step {t}")
                finally:
                    os.kill(a.process.pid, signal.SIGCONT)
        finally:
            ref.close()
            env.close()


def test_retry_mid_flight_applies_once(bin_dir) -> None:
    """Both halves in flight to a SIGSTOPped server until the 0.25 s
    timeout has passed: the client reopens its socket and re-sends both
    requests with their ids; resumed, the server's reply cache answers each
    once, so the steps after are still those of a reference env. About 1 s."""
    with servers(bin_dir, 1) as (server,):
        ref = demogym.make_vec(ENV, 8, endpoint=server.endpoint, seed=6, **OPTIONS)
        env = demogym.make_vec(ENV, 8, endpoint=server.endpoint, seed=6, batch_size=4,
                               timeout_s=0.25, **OPTIONS)
        try:
            same(ref.reset(seed=1), env.reset(seed=1), "reset")
            steps = actions(6, 8)
            same(ref.step(steps[0]), env.step(steps[0]), "step 0")
            socket = env.client._peers[0].socket
            stop(server.process.pid)
            env.step_async(steps[1])
            while env.client._tries[0] < 2:  # wait (as step_wait does) until the first retry
                env.client._pump()
            assert env.client._peers[0].socket is not socket, "the socket was not reopened"
            assert len(env.client._pending) == 2, "both halves re-sent, in flight"
            os.kill(server.process.pid, signal.SIGCONT)
            got = env.step_wait()  # before ref.step, which the stopped server would delay
            same(ref.step(steps[1]), got, "step 1 (retried)")
            for t in range(2, 6):
                same(ref.step(steps[t]), env.step(steps[t]), f"step {t}")
        finally:
            ref.close()
            env.close()


def test_server_killed_with_two_slices_in_flight(bin_dir) -> None:
    """SIGKILL while both halves are in flight: step_wait raises
    ServerUnavailableError naming the server within the tries (3 x 0.2 s),
    the env refuses to go on and closes at once. About 1 s."""
    with servers(bin_dir, 1) as (server,):
        env = demogym.make_vec(ENV, 8, endpoint=server.endpoint, seed=6, batch_size=4,
                               timeout_s=0.2)
        try:
            env.reset(seed=1)
            stop(server.process.pid)
            env.step_async(np.zeros((8, 1)))
            os.kill(server.process.pid, signal.SIGKILL)
            start = time.monotonic()
            with pytest.raises(ServerUnavailableError, match=server.endpoint.replace(".", r"\.")):
                env.step_wait()
            assert time.monotonic() - start < 2.0
            with pytest.raises(ServerUnavailableError, match="unusable"):
                env.step(np.zeros((8, 1)))
        finally:
            start = time.monotonic()
            env.close()
            assert time.monotonic() - start < 1.5


def test_bad_env_ids_and_slices_in_flight(endpoint: str) -> None:
    """send() takes whole slices not in flight; the Gymnasium errors for a
    wait without a call and a call while one is pending. Under 1 s."""
    with demogym.make_vec(ENV, 8, endpoint=endpoint, batch_size=4) as env:
        env.reset(seed=0)
        a = np.zeros((4, 1))
        for ids, match in (([0, 1, 2], "whole slices"), ([0, 1, 2, 8], r"in 0\.\.7"),
                           ([0, 0, 1, 2], "whole slices"), ([], "non-empty"),
                           ([0.0, 1.0, 2.0, 3.0], "env indices")):
            with pytest.raises(ValueError, match=match):
                env.send(a[:max(1, len(ids))], ids)
        with pytest.raises(ValueError, match="expected"):
            env.send(np.zeros((3, 1)), [4, 5, 6, 7])
        with pytest.raises(NoAsyncCallError, match="send"):
            env.recv()
        with pytest.raises(NoAsyncCallError, match="step_async"):
            env.step_wait()
        with pytest.raises(NoAsyncCallError, match="reset_async"):
            env.reset_wait()
        env.reset_async(seed=0)
        for call in (lambda: env.send(a, [0, 1, 2, 3]), env.recv):
            with pytest.raises(AlreadyPendingCallError, match="reset_wait"):
                call()
        with pytest.raises(NoAsyncCallError, match="step_async"):  # as AsyncVectorEnv
            env.step_wait()
        assert env.reset_wait()[0].shape == (8, 4)
        env.send(a, [4, 5, 6, 7])
        with pytest.raises(ValueError, match=r"slices \[1\].*in flight"):
            env.send(a, [7, 6, 5, 4])
        for call in (lambda: env.step_async(np.zeros((8, 1))), lambda: env.reset(seed=1),
                     lambda: env.step(np.zeros((8, 1)))):
            with pytest.raises(AlreadyPendingCallError, match="in flight"):
                call()
        assert env.recv()[-1]["env_id"].tolist() == [4, 5, 6, 7]
        env.step_async(np.zeros((8, 1)))
        with pytest.raises(AlreadyPendingCallError):
            env.step_async(np.zeros((8, 1)))
        with pytest.raises(AlreadyPendingCallError, match="step_wait"):
            env.recv()
        assert env.step_wait()[0].shape == (8, 4)
    for bad in (3, 0, 9, True):
        with pytest.raises(ValueError, match="batch_size"):
            demogym.make_vec(ENV, 8, endpoint=endpoint, batch_size=bad)


def outcomes(endpoint: str, monkeypatch: Any, sync: bool) -> Dict[str, Any]:
    """demogym.evaluate and the benchmark's client-side evaluation of two
    callables (batched, per observation) with halves (sync=False) or the
    synchronous one-handle loop (sync=True)."""
    rng = np.random.default_rng(2)
    w = rng.normal(size=(4, 1))

    def batched(obs: np.ndarray) -> np.ndarray:
        return np.tanh(obs @ w) * 10.0

    split = (lambda n, stateful=False: n) if sync else double_buffer.halves
    monkeypatch.setattr(double_buffer, "halves", split)
    # halves even where one handle is faster
    monkeypatch.setattr(double_buffer, "double_buffer_pays", lambda endpoint: True)
    return {
        "evaluate": demogym.evaluate(batched, ENV, protocol="random:6,3", duration_s=1.0,
                                     endpoint=endpoint, sensor_noise_deg=1.0),
        "evaluate_per_obs": demogym.evaluate(lambda o: batched(o[None])[0], ENV,
                                             protocol="random:4,8", duration_s=0.5,
                                             endpoint=endpoint),
        "run_protocol": evaluation.run_protocol(batched, ENV, {"sensor_noise_deg": 1.0,
                                                               "max_episode_steps": 60},
                                                "random:6,3", endpoint)}


def test_double_buffered_evaluation_has_the_synchronous_outcomes(endpoint: str,
                                                                 monkeypatch) -> None:
    """Every per-episode field of demogym.evaluate and run_protocol, as JSON
    bytes, with two halves and with the synchronous loop. About 2 s."""
    halves = outcomes(endpoint, monkeypatch, sync=False)
    sync = outcomes(endpoint, monkeypatch, sync=True)
    assert json.dumps(halves, sort_keys=True) == json.dumps(sync, sort_keys=True)
    assert 0 < sum(e["steps"] for e in halves["run_protocol"]["per_episode"])


def test_double_buffer_pays_only_with_a_core_to_overlap_on() -> None:
    """Halves unless the server is on this machine and it has <= 2 cores."""
    for local in ("tcp://127.0.0.1:5555", "tcp://localhost:7", "tcp://[::1]:9",
                  "ipc:///tmp/demogym.sock", "inproc://server"):
        assert not double_buffer.double_buffer_pays(local, cores=2), local
        assert not double_buffer.double_buffer_pays(local, cores=1), local
        assert double_buffer.double_buffer_pays(local, cores=3), local
    for remote in ("tcp://10.0.0.5:5555", "tcp://gpu-node-3:5555", "tcp://127host:1"):
        assert double_buffer.double_buffer_pays(remote, cores=2), remote


def test_protocol_evaluation_steps_one_handle_where_halves_do_not_pay(
        endpoint: str, monkeypatch) -> None:
    """run_protocol and demogym.evaluate make one handle of all the
    protocol's envs on a local server of a 2-core machine, two halves with
    4 cores: the batch_size each vector env was made with. About 1 s."""
    made: List[Tuple[int, int]] = []

    class Recording(demogym.envs.RemoteVectorEnv):
        def __init__(self, env_id: str, num_envs: int, **kwargs: Any) -> None:
            made.append((num_envs, kwargs["batch_size"]))
            super().__init__(env_id, num_envs, **kwargs)

    monkeypatch.setattr(evaluation, "RemoteVectorEnv", Recording)
    monkeypatch.setattr(policies, "RemoteVectorEnv", Recording)
    for cores, expected in ((2, [(6, 6), (6, 6)]), (4, [(6, 3), (6, 3)])):
        monkeypatch.setattr(double_buffer.os, "sched_getaffinity", lambda pid: set(range(cores)))
        made.clear()
        evaluation.run_protocol(lambda o: np.zeros((len(o), 1)), ENV, {"max_episode_steps": 5},
                                "random:6,3", endpoint)
        demogym.evaluate(lambda o: np.zeros((len(o), 1)), ENV, protocol="random:6,3",
                         duration_s=0.05, endpoint=endpoint)
        assert made == expected, (cores, made)


def test_double_buffer_left_early_leaves_the_env_usable(endpoint: str) -> None:
    """Breaking out of DoubleBuffer.run reads the half still in flight; the
    halves' steps are one handle's. Under 1 s."""
    with demogym.make_vec(ENV, 8, endpoint=endpoint, seed=3, batch_size=4, **OPTIONS) as env, \
            demogym.make_vec(ENV, 8, endpoint=endpoint, seed=3, **OPTIONS) as ref:
        obs, _ = env.reset(seed=0)
        ref_obs, _ = ref.reset(seed=0)
        policy = lambda o: np.clip(o[:, :1] * 30.0, -20, 20)  # noqa: E731
        loop = DoubleBuffer(env, policy)
        got: Dict[int, List[np.ndarray]] = {0: [], 1: []}
        for half in loop.run(obs):
            got[int(half.env_ids[0]) // 4].append(half.obs)
            if len(got[0]) + len(got[1]) == 10:
                break
        assert env.reset(seed=1)[0].shape == (8, 4)
        for t in range(max(len(got[0]), len(got[1]))):
            ref_obs = ref.step(policy(ref_obs))[0]
            for k in (0, 1):
                if t < len(got[k]):
                    assert got[k][t].tobytes() == ref_obs[4 * k:4 * k + 4].tobytes(), (t, k)


def test_double_buffer_stop_after_sends_before_yielding(endpoint: str) -> None:
    """With stop_after, a half's next Step is in flight when its step is
    yielded (the caller's work overlaps it), a half whose stop_after is True
    gets no Step after that one, and the steps are one handle's. Under 1 s."""
    with demogym.make_vec(ENV, 8, endpoint=endpoint, seed=3, batch_size=4, **OPTIONS) as env, \
            demogym.make_vec(ENV, 8, endpoint=endpoint, seed=3, **OPTIONS) as ref:
        obs, _ = env.reset(seed=0)
        ref_obs, _ = ref.reset(seed=0)
        policy = lambda o: np.clip(o[:, :1] * 30.0, -20, 20)  # noqa: E731
        got: Dict[int, List[np.ndarray]] = {0: [], 1: []}
        in_flight: Dict[int, List[bool]] = {0: [], 1: []}
        last = {0: 5, 1: 8}  # each half's last step

        def stop_after(step: Any) -> bool:
            k = int(step.env_ids[0]) // 4
            return len(got[k]) + 1 == last[k]

        for half in DoubleBuffer(env, policy).run(obs, stop_after=stop_after):
            k = int(half.env_ids[0]) // 4
            got[k].append(half.obs)
            in_flight[k].append(env._in_flight[k] is not None)
        assert {k: len(v) for k, v in got.items()} == last
        assert in_flight == {k: [True] * (n - 1) + [False] for k, n in last.items()}
        for t in range(8):
            ref_obs = ref.step(policy(ref_obs))[0]
            for k in (0, 1):
                if t < len(got[k]):
                    assert got[k][t].tobytes() == ref_obs[4 * k:4 * k + 4].tobytes(), (t, k)


def test_pickled_copy_keeps_its_slices(endpoint: str) -> None:
    """pickle re-makes the env with its batch_size; reset alike, it steps
    alike. Under 1 s."""
    import pickle
    with demogym.make_vec(ENV, 6, endpoint=endpoint, seed=3, batch_size=3) as env:
        copy = pickle.loads(pickle.dumps(env))
        try:
            assert (copy.batch_size, copy.num_slices) == (3, 2)
            same(env.reset(seed=1), copy.reset(seed=1), "reset")
            for t, a in enumerate(actions(5, 6)):
                same(env.step(a), copy.step(a), f"step {t}")
        finally:
            copy.close()
