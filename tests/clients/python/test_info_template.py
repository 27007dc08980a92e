"""The layout-template reader of many envs' Infos
(demogym._info_template.template_columns): the same columns as the Protobuf
runtime's parser when every Info has env 0's layout, and the field-by-field
reader (demogym._info_readers.vector_columns) when one does not."""
from __future__ import annotations

from typing import Any, Callable, Dict, List, Optional, Tuple

import numpy as np
import pytest


def _reply(rng: np.random.Generator, n: int, kind: str, width: int,
           edit: Optional[Callable[[Any, int], None]] = None) -> bytes:
    """A reply of n envs whose Infos share one layout (bools, seeds of 9 or
    10 bytes, steps of 1 or 2 bytes, state of `width` doubles, teacher and
    applied actions), with `edit(info, i)` applied to each."""
    from demogym._proto import pb
    reply = pb.Reply(request_id=int(rng.integers(1, 2**40)))
    body = getattr(reply, kind)
    body.obs.extend(rng.normal(size=3 * n).tolist())
    if kind == "step":
        body.rewards.extend(rng.normal(size=n).tolist())
        body.terminated.extend((rng.random(n) < 0.3).tolist())
        body.truncated.extend((rng.random(n) < 0.3).tolist())
    for i in range(n):
        info = body.infos.add()
        info.action_clipped = info.has_success = True
        info.success = True  # a false bool is not written: its presence is its value
        info.episode_seed = int(rng.integers(2**56, 2**63)) * int(rng.choice([1, 2]))
        info.elapsed_steps = int(rng.choice([3, 200]))
        info.state.extend(rng.normal(size=width).tolist())
        info.teacher_action.extend(rng.normal(size=2).tolist())
        info.applied_action.append(float(rng.normal()))
        if edit is not None:
            edit(info, i)
    return reply.SerializeToString()


def _plain(info: Any, i: int) -> None:
    """Only seed, steps and state, as the CartPole envs send them."""
    info.action_clipped = info.has_success = info.success = False
    info.ClearField("teacher_action")
    info.ClearField("applied_action")


def _check(buf: bytes, kind: str) -> None:
    from demogym import _reply_reader
    from demogym._proto import pb
    fast = _reply_reader.Reply()
    fast.ParseFromString(buf)
    ours = getattr(fast, kind)
    slow = _reply_reader._slow_batch(getattr(pb.Reply.FromString(buf), kind), kind)
    assert list(ours.columns) == list(slow.columns)
    for key, (values, mask) in ours.columns.items():
        assert values.dtype == slow.columns[key][0].dtype, key
        assert values.shape == slow.columns[key][0].shape, key
        assert np.array_equal(values, slow.columns[key][0]), key
        assert np.array_equal(ours.infos()["_" + key], slow.infos()["_" + key]), key
        assert values.flags.writeable, key


EDITS: Dict[str, Optional[Callable[[Any, int], None]]] = {
    "uniform": None,
    "plain": _plain,
    "autoreset in all": lambda info, i: setattr(info, "autoreset", True),
    "no seeds": lambda info, i: setattr(info, "episode_seed", 0),
    "no steps": lambda info, i: setattr(info, "elapsed_steps", 0),
    "seed 0 in env 0": lambda info, i: setattr(info, "episode_seed", i),
    "steps 0 in env 9": lambda info, i: setattr(info, "elapsed_steps", i != 9),
}
# layouts that differ from env 0's in one env (the 7th): the template is refused
MISMATCHES: Dict[str, Callable[[Any, int], None]] = {
    "extra bool": lambda info, i: setattr(info, "autoreset", i == 7),
    "missing bool": lambda info, i: setattr(info, "action_clipped", i != 7),
    "extra bool after no bools": lambda info, i: _plain(info, i) or
    setattr(info, "autoreset", i == 7),
    "longer state": lambda info, i: info.state.append(1.0) if i == 7 else None,
    "missing teacher": lambda info, i: info.ClearField("teacher_action") if i == 7 else None,
}


def _spy_template(monkeypatch: pytest.MonkeyPatch) -> List[bool]:
    """Whether each call of template_columns read the Infos (else fell back)."""
    from demogym import _info_readers
    used: List[bool] = []
    real = _info_readers.template_columns
    monkeypatch.setattr(_info_readers, "template_columns",
                        lambda *a: used.append((r := real(*a)) is not None) or r)
    return used


@pytest.mark.parametrize("name", list(EDITS))
def test_template_reads_uniform_layouts(name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    used = _spy_template(monkeypatch)
    rng = np.random.default_rng(7)
    for n, kind, width in [(65, "step", 4), (300, "reset", 4), (256, "step", 20)]:
        buf = _reply(rng, n, kind, width, EDITS[name])
        _check(buf, kind)
        _check(buf, kind)  # the varints' layout of the last reply again
    assert used == [True] * 6


@pytest.mark.parametrize("name", list(MISMATCHES))
def test_template_mismatch_falls_back(name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    used = _spy_template(monkeypatch)
    rng = np.random.default_rng(11)
    for n, kind, width in [(100, "step", 4), (256, "step", 20)]:
        _check(_reply(rng, n, kind, width, MISMATCHES[name]), kind)
    assert used == [False, False]


def test_template_without_state_or_in_another_layout() -> None:
    """Env 0 without a state, or with its fields out of order: no template."""
    from demogym import _info_template
    from demogym._proto import pb
    info = pb.Info(episode_seed=5, elapsed_steps=2)
    buf = info.SerializeToString()
    assert _info_template.template(buf, 0, len(buf)) is None
    info.state.extend([1.0, 2.0])
    buf = info.SerializeToString()
    assert _info_template.template(buf, 0, len(buf)) is not None
    swapped = buf[2:] + buf[:2]  # the seed after the state
    assert _info_template.template(swapped, 0, len(swapped)) is None


def test_split_reused_only_where_the_records_are_the_same(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """Two replies of the same size whose records split differently (env 3's
    seed a byte longer, env 4's steps a byte shorter): each is read right,
    the last split is reused only for the same layout."""
    from demogym import _reply_reader
    found: List[int] = []
    real = _reply_reader._info_run
    monkeypatch.setattr(_reply_reader, "_info_run", lambda *a: found.append(1) or real(*a))
    monkeypatch.setattr(_reply_reader, "_LAST_SPLIT", [])

    def make(seed3: int, steps4: int) -> bytes:
        def edit(info: Any, i: int) -> None:
            _plain(info, i)
            info.episode_seed, info.elapsed_steps = (i + 1, 5) if i not in (3, 4) else \
                ((seed3, 5) if i == 3 else (i, steps4))
        return _reply(np.random.default_rng(5), 200, "step", 4, edit)

    a, b = make(5, 200), make(300, 5)
    assert len(a) == len(b) and a != b
    for buf in (a, b, a, a, b):
        _check(buf, "step")
    assert len(found) == 4  # split found for a, b, a, b; the second a in a row reused it


def test_varints_layout_reused_only_where_it_is_the_same(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """Replies of the same split: new varint values in the same bytes reuse
    the last layout; env 3's steps (2 bytes, no seed) turned into a seed of
    2 bytes (no steps) are read again."""
    from demogym import _info_template, _reply_reader
    kept: List[int] = []
    real = _info_template._remember_middle
    monkeypatch.setattr(_info_template, "_remember_middle",
                        lambda *a: kept.append(1) or real(*a))
    monkeypatch.setattr(_info_template, "_LAST_MIDDLE", [])
    monkeypatch.setattr(_reply_reader, "_LAST_SPLIT", [])

    def make(offset: int, env3: Tuple[int, int]) -> bytes:
        def edit(info: Any, i: int) -> None:
            _plain(info, i)
            info.episode_seed, info.elapsed_steps = env3 if i == 3 else \
                (2**20 + i + offset, 7 + offset)
        return _reply(np.random.default_rng(offset), 150, "step", 4, edit)

    a, a2, b = make(0, (0, 200)), make(1, (0, 201)), make(0, (300, 0))
    for buf in (a, a2, b, a, a2):
        _check(buf, "step")
    assert len(kept) == 3  # a; b; a again: a2 after a reused the layout


def _states_both_ways(buf: bytes, kind: str, envs: np.ndarray) -> Tuple[Any, List[List[float]]]:
    """(template_states of `envs`, their states as the Protobuf runtime reads them)."""
    from demogym import _info_template, _reply_reader
    from demogym._proto import pb
    fast = _reply_reader.Reply()
    fast.ParseFromString(buf)
    starts, ends = (np.asarray(a, dtype=np.int64)[envs]
                    for a in getattr(fast, kind)._info_spans)
    infos = getattr(pb.Reply.FromString(buf), kind).infos
    return (_info_template.template_states(buf, starts, ends),
            [list(infos[int(i)].state) for i in envs])


@pytest.mark.parametrize("name", list(EDITS))
def test_template_states_of_a_few_envs(name: str) -> None:
    """The states of some envs (the protocol loop's final window) read with
    one strided view, fresh and writable, equal to the runtime's."""
    rng = np.random.default_rng(5)
    for n, kind, width in [(65, "step", 4), (256, "step", 20), (300, "reset", 4)]:
        envs = rng.permutation(n)[:7]
        got, expected = _states_both_ways(_reply(rng, n, kind, width, EDITS[name]), kind, envs)
        assert got is not None and got.flags.writeable and got.dtype == np.float64
        assert np.array_equal(got, expected)


@pytest.mark.parametrize("name", ["longer state", "missing teacher"])
def test_template_states_refused_where_an_env_differs(name: str) -> None:
    """Env 7's packed doubles differ from the first env's: None (states()
    then reads env by env), whichever env comes first."""
    rng = np.random.default_rng(13)
    buf = _reply(rng, 100, "step", 4, MISMATCHES[name])
    for envs in (np.array([3, 7, 9]), np.array([7, 3])):
        got, _ = _states_both_ways(buf, "step", envs)
        assert got is None, envs
    got, expected = _states_both_ways(buf, "step", np.array([3, 9]))
    assert got is not None and np.array_equal(got, expected)
