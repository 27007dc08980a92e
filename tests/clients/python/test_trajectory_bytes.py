"""Trajectories through the server are byte-identical to the ones recorded on
main before the Python client's decoding was rewritten:
for every registered env, a fixed seed and action sequence through
demogym.make, a 3-env make_vec (read env by env) and a 70-env make_vec (read
all envs at once, with teacher labels), with short episodes so that
truncation and NEXT_STEP autoreset happen; one SHA-256 over the bytes of the
observations, rewards, flags and the infos' true states, episode seeds and
elapsed steps.

An env without a golden digest (a new one) is skipped with a note. To
regenerate after an intended change of results (say why in the commit):
    PYTHONPATH=clients/python /usr/bin/python3 tests/clients/python/test_trajectory_bytes.py
prints GOLDEN for the envs of build/bin/demogym-server.
"""
import hashlib
import os
import pathlib
from typing import Any, Dict

import numpy as np

# digests recorded from main at 25b9028 (the old protobuf-object decoding)
GOLDEN: Dict[str, str] = {
    "CartPoleSwingUp-v0": "094906fa7a3f7109b24fe0eff67801f524d8e371b3bceb306fea87aad1e4c8c0",
    "CartPoleSwingUpHome-v0": "8bb31d71f3772a23c4c9cd6a5009c2d9d6aa840473e541f1c0cfa44c380c2517",
    "FurutaSwingUp-v0": "a468881317f1a68b44d503a6a141803ace2b2f256d39560145153538e61176b4",
    "MuscleArmReach-v0": "966328ef519c689ad495b375cab1352f278e74aef5c411673feb26e78c602177",
    # recorded when FlexArm-v0 landed, with the new decoding, whose
    # digests of the four envs above equal main's; re-recorded when FlexArm-v0
    # moved from Bullet's semi-implicit Euler at 0.2 ms to velocity Verlet at 0.4 ms
    "FlexArm-v0": "25d457a4d12ca365a8759e312fa85bd2831b175cacc35d27f4004df9c4b53d8c",
}

STEPS = 20
EPISODE_STEPS = 12  # max_episode_steps: a truncation and an autoreset in every run


def _feed(h: Any, *arrays: Any) -> None:
    for a in arrays:
        h.update(np.ascontiguousarray(a).tobytes())


def _actions(spec: Any, n: int) -> np.ndarray:
    """Fixed actions, a fifth of them outside the box (clipped by the server)."""
    low, high = spec.action_space.low, spec.action_space.high
    span = high - low
    rng = np.random.default_rng(7)
    return rng.uniform(low - 0.1 * span, high + 0.1 * span, size=(STEPS, n, len(low)))


def digest(env_id: str, endpoint: str) -> str:
    import demogym
    h = hashlib.sha256()
    options = {"max_episode_steps": EPISODE_STEPS, "sensor_noise_deg": 1.0}
    with demogym.make(env_id, endpoint=endpoint, seed=5, **options) as env:
        obs, info = env.reset(seed=5)
        _feed(h, obs, info["state"], np.uint64(info["episode_seed"]))
        for a in _actions(env.demogym_spec, 1)[:, 0]:
            obs, reward, terminated, truncated, info = env.step(a)
            _feed(h, obs, np.float64(reward), np.bool_(terminated), np.bool_(truncated),
                  info["state"], np.int64(info["elapsed_steps"]))
            if terminated or truncated:
                obs, info = env.reset()
                _feed(h, obs, np.uint64(info["episode_seed"]))
    teacher = demogym.list_envs(endpoint)[env_id].teachers[0]
    for n, label in ((3, None), (70, teacher)):
        with demogym.make_vec(env_id, n, endpoint=endpoint, seed=9, label_with_teacher=label,
                              **options) as envs:
            obs, infos = envs.reset(seed=9)
            _feed(h, obs, infos["state"], infos["episode_seed"])
            for a in _actions(envs.demogym_spec, n):
                obs, rewards, terminated, truncated, infos = envs.step(a)
                _feed(h, obs, rewards, terminated, truncated, infos["state"],
                      infos["episode_seed"], infos["elapsed_steps"])
                if label:
                    _feed(h, infos["teacher_action"], infos["_teacher_action"])
    return h.hexdigest()


def test_trajectories_are_byte_identical(endpoint: str) -> None:
    import demogym
    env_ids = sorted(demogym.list_envs(endpoint))
    covered = [e for e in env_ids if e in GOLDEN]
    missing = [e for e in env_ids if e not in GOLDEN]
    print(f"trajectory bytes: covered {', '.join(covered)}")
    if missing:
        print(f"trajectory bytes: no golden digest for {', '.join(missing)} (skipped; "
              "regenerate GOLDEN as the module docstring says)")
    assert covered, "no env has a golden digest"
    mismatched = {e: d for e in covered if (d := digest(e, endpoint)) != GOLDEN[e]}
    assert not mismatched, f"trajectories changed: {mismatched}"


def _synthetic_reply(rng: np.random.Generator, n: int, kind: str) -> bytes:
    """A Step or Reset reply of n envs with every Info field in some envs,
    states of 4 or 20 doubles (a 2-byte length) and, in a quarter of the
    replies, one env's state longer than the others'."""
    from demogym._proto import pb
    reply = pb.Reply(request_id=int(rng.integers(1, 2**40)))
    body = getattr(reply, kind)
    width = int(rng.choice([4, 20]))
    body.obs.extend(rng.normal(size=3 * n).tolist())
    if kind == "step":
        body.rewards.extend(rng.normal(size=n).tolist())
        body.terminated.extend((rng.random(n) < 0.3).tolist())
        body.truncated.extend((rng.random(n) < 0.3).tolist())
    ragged = int(rng.integers(n)) if n and rng.random() < 0.25 else -1
    for i in range(n):
        info = body.infos.add()
        info.action_clipped, info.autoreset = bool(rng.random() < 0.3), bool(rng.random() < 0.2)
        info.has_success = bool(rng.random() < 0.3)
        info.success = info.has_success and bool(rng.random() < 0.5)
        info.episode_seed = int(rng.choice([0, 5, 300, 2**63 + 5]))
        info.elapsed_steps = int(rng.choice([0, 1, 200, 70000]))
        info.state.extend(rng.normal(size=width + int(i == ragged)).tolist())
        if rng.random() < 0.5:
            info.teacher_action.extend(rng.normal(size=2).tolist())
        if rng.random() < 0.5:
            info.applied_action.append(float(rng.normal()))
    return reply.SerializeToString()


def test_reply_reading_matches_protobuf() -> None:
    """demogym._reply_reader reads Step/Reset replies (env by env and all at once) as
    the Protobuf runtime does, including the layouts it leaves to it."""
    from demogym import _reply_reader
    from demogym._proto import pb
    rng = np.random.default_rng(3)
    for n in [0, 1, 2, 5, 64, 65, 100, 300] * 4:
        kind = "step" if rng.random() < 0.7 else "reset"
        buf = _synthetic_reply(rng, n, kind)
        fast = _reply_reader.Reply()
        fast.ParseFromString(buf)
        ours = getattr(fast, kind)
        slow = _reply_reader._slow_batch(getattr(pb.Reply.FromString(buf), kind), kind)
        assert fast.request_id == pb.Reply.FromString(buf).request_id
        for name in ("obs", "rewards", "terminated", "truncated"):
            a, b = getattr(ours, name), getattr(slow, name)
            assert (a is None and b is None) or (a.dtype == b.dtype and np.array_equal(a, b))
        assert list(ours.columns) == list(slow.columns)
        for key, (values, mask) in ours.columns.items():
            assert values.dtype == slow.columns[key][0].dtype
            assert np.array_equal(values, slow.columns[key][0]), key
            assert np.array_equal(ours.infos()["_" + key], slow.infos()["_" + key]), key
        if n == 1:  # RemoteEnv's info dict
            a, b = ours.info(0), slow.info(0)
            assert list(a) == list(b) and all(type(a[k]) is type(b[k]) and
                                              np.array_equal(a[k], b[k]) for k in a)
        # a reply read afresh: one env's info and the envs' states before any column
        fresh = _reply_reader.Reply()
        fresh.ParseFromString(buf)
        lazy = getattr(fresh, kind)
        states = slow.columns["state"][0]
        widths = {len(i.state) for i in getattr(pb.Reply.FromString(buf), kind).infos}
        if n and len(widths) == 1:  # not ragged: every env's info as protobuf's
            for i in rng.permutation(n)[:5]:
                a, b = lazy.info(int(i)), slow.info(int(i))
                assert list(a) == list(b) and all(type(a[k]) is type(b[k]) and
                                                  np.array_equal(a[k], b[k]) for k in a)
            envs = rng.permutation(n)[:3]
            assert lazy.states(envs).dtype == np.float64 and lazy.states(envs).flags.writeable
            assert np.array_equal(lazy.states(envs), states[envs])


if __name__ == "__main__":
    here = pathlib.Path(__file__).resolve()
    os.environ.setdefault("DEMOGYM_SERVER", str(here.parents[3] / "build" / "bin" /
                                                "demogym-server"))
    from demogym.server import EmbeddedServer, server_binary
    import demogym
    server = EmbeddedServer(server_binary())
    try:
        print("GOLDEN = {")
        for env_id in sorted(demogym.list_envs(server.endpoint)):
            print(f'    "{env_id}": "{digest(env_id, server.endpoint)}",')
        print("}")
    finally:
        server.stop()
