"""demogym.collect / load_dataset / Dataset against `demogym collect`: the
same job gives the same episodes, on the wire and on disk."""
import json
import math

import h5py
import numpy as np
import pytest

import demogym
from demogym.server import EmbeddedServer

ENV = "CartPoleSwingUp-v0"
JOB = dict(seed=3, duration_s=2.0, sensor_noise_deg=1, actuator_noise_power=0.1)
ARRAYS = ("observations", "actions", "rewards", "terminations", "truncations",
          "teacher_actions", "initial_state")


def cli_collect(cli, endpoint, out, episodes=4, init="fixed"):
    cli("collect", ENV, "--teacher", "bangbang-pd", "--episodes", episodes, "--seed", 3,
        "--duration", 2, "--sensor-noise-deg", 1, "--actuator-noise-power", 0.1,
        "--init", init, "--out", out, "--endpoint", endpoint)


def assert_same_episodes(a, b):
    assert len(a.episodes) == len(b.episodes)
    for x, y in zip(a.episodes, b.episodes):
        for key in ARRAYS:
            u, v = getattr(x, key), getattr(y, key)
            assert u.dtype == v.dtype and np.array_equal(u, v), key
        assert (x.seed, x.success, x.steps, x.id) == (y.seed, y.success, y.steps, y.id)


def h5_layout(path):
    """Every object's kind, shape, dtype and attributes (values and dtypes)."""
    out = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            attrs = {k: (repr(obj.attrs[k]), str(obj.attrs.get_id(k).dtype)) for k in obj.attrs}
            entry = {"attrs": attrs}
            if isinstance(obj, h5py.Dataset):
                entry.update(shape=obj.shape, dtype=str(obj.dtype))
            out[name] = entry
        f.visititems(visit)
    return out


@pytest.fixture(scope="module")
def cli_dataset(cli, endpoint, tmp_path_factory):
    out = tmp_path_factory.mktemp("cli") / "t1"
    cli_collect(cli, endpoint, out)
    return out


def test_collect_returns_what_the_cli_writes(cli_dataset, endpoint):
    ours = demogym.collect(ENV, "bangbang-pd", 4, endpoint=endpoint, **JOB)
    theirs = demogym.load_dataset(cli_dataset)
    assert_same_episodes(ours, theirs)
    assert ours.metadata == theirs.metadata
    assert ours.dataset_id == theirs.dataset_id == "demogym/cartpoleswingup-bangbang-pd-v0"
    assert ours.env_id == theirs.env_id == ENV
    assert ours.observation_space == theirs.observation_space
    assert ours.action_space == theirs.action_space
    # the collected episodes also carry the true states
    e = ours.episodes[0]
    assert e.states.shape == (e.steps + 1, 4) and np.array_equal(e.states[0], e.initial_state)
    assert theirs.episodes[0].states is None


def test_loaded_dataset(cli_dataset):
    d = demogym.load_dataset(cli_dataset)
    assert d.total_episodes == len(d) == 4 and d.total_steps == 4 * 200
    assert d.observation_names == ["x", "x_dot", "theta", "theta_dot"]
    assert d.action_names == ["force"]
    assert d.metadata["demogym"]["env_options"] == {"sensor_noise_deg": 1.0,
                                                    "actuator_noise_power": 0.1}
    for i, e in enumerate(d):
        assert e.seed == 3 + i and e.id == i
        assert e.observations.shape == (201, 4) and e.observations.dtype == np.float64
        assert e.actions.shape == (200, 1) and e.teacher_actions.shape == (201, 1)
        assert e.rewards.shape == (200,) and e.terminations.dtype == np.bool_
        assert e.truncations.tolist() == [False] * 199 + [True]
        assert e.initial_state.tolist() == [0.0, 0.0, np.pi, 0.0]
        assert e.success is False
    assert np.isinf(d.observation_space.low[0]) and d.action_space.high.tolist() == [20.0]


def test_collect_out_writes_the_cli_layout(cli_dataset, endpoint, tmp_path):
    out = tmp_path / "py"
    demogym.collect(ENV, "bangbang-pd", 4, out=out, endpoint=endpoint, progress=False, **JOB)
    assert sorted(p.name for p in (out / "data").iterdir()) == ["main_data.hdf5", "metadata.json"]
    assert h5_layout(out / "data" / "main_data.hdf5") == \
        h5_layout(cli_dataset / "data" / "main_data.hdf5")
    assert (out / "data" / "metadata.json").read_text() == \
        (cli_dataset / "data" / "metadata.json").read_text()
    assert_same_episodes(demogym.load_dataset(out), demogym.load_dataset(cli_dataset))
    assert [p.name for p in tmp_path.iterdir()] == ["py"]  # no temp directories left


def test_overwrite_is_atomic_and_complete(endpoint, tmp_path):
    out = tmp_path / "d"
    demogym.collect(ENV, "bangbang-pd", 2, out=out, endpoint=endpoint, progress=False, **JOB)
    (tmp_path / "d.partial-999999").mkdir()  # a crashed writer's leftovers
    demogym.collect(ENV, "bangbang-pd", 3, out=out, endpoint=endpoint, progress=False,
                    duration_s=1.0, force=True)  # without force: refused (test_python_api.py)
    d = demogym.load_dataset(out)
    assert d.total_episodes == 3 and d.total_steps == 300
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d"]


def test_random_init_and_the_cli(cli, endpoint, tmp_path):
    cli_collect(cli, endpoint, tmp_path / "r", episodes=2, init="random")
    ours = demogym.collect(ENV, "bangbang-pd", 2, endpoint=endpoint, init="random",
                           progress=False, **JOB)
    assert_same_episodes(ours, demogym.load_dataset(tmp_path / "r"))
    assert ours.episodes[0].initial_state.tolist() != [0.0, 0.0, np.pi, 0.0]


def test_explicit_initial_states(endpoint):
    states = [[0.0, 0.0, 3.0, 0.0], [0.0, 0.0, 2.0, 0.0]]
    d = demogym.collect(ENV, "bangbang-pd", 2, endpoint=endpoint, init="explicit",
                        initial_states=states, duration_s=0.5, progress=False)
    assert [e.initial_state.tolist() for e in d] == states


def test_jobs_are_split_within_the_servers_limits(bin_dir, endpoint, capsys):
    """A server with --max-episodes 2 gets requests of at most 2 episodes; the
    split job gives the episodes of one request."""
    small = EmbeddedServer(bin_dir / "demogym-server", extra_args=["--max-episodes", "2"])
    try:
        split = demogym.collect(ENV, "bangbang-pd", 5, endpoint=small.endpoint, **JOB)
    finally:
        small.stop()
    progress = capsys.readouterr().err
    assert "demonstrate: 2/5 episodes" in progress and "demonstrate: 5/5 episodes" in progress
    whole = demogym.collect(ENV, "bangbang-pd", 5, endpoint=endpoint, progress=False, **JOB)
    assert_same_episodes(split, whole)
    assert [e.seed for e in split] == [3, 4, 5, 6, 7]


def test_to_transitions(cli_dataset):
    d = demogym.load_dataset(cli_dataset)
    obs, acts = d.to_transitions()
    assert obs.shape == (800, 4) and acts.shape == (800, 1)
    assert np.array_equal(obs[:200], d.episodes[0].observations[:200])
    assert np.array_equal(obs[200:400], d.episodes[1].observations[:200])
    assert np.array_equal(acts[:200], d.episodes[0].actions)
    x, t = d.to_transitions(inputs=["sin(theta)", "theta_dot"], target="teacher")
    assert x.shape == (800, 2)
    assert np.array_equal(x[:, 0], [math.sin(v) for v in obs[:, 2]])  # libm, as the C++ side
    assert np.array_equal(x[:, 1], obs[:, 3])
    assert np.array_equal(t[:200], d.episodes[0].teacher_actions[:200])
    with pytest.raises(ValueError, match="not an observation component"):
        d.to_transitions(inputs=["sin(phi)"])


def test_bad_jobs_and_paths(endpoint, tmp_path):
    with pytest.raises(demogym.NotFoundError, match="NoSuchEnv"):
        demogym.collect("NoSuchEnv-v0", "bangbang-pd", 1, endpoint=endpoint)
    with pytest.raises(demogym.DemogymError) as err:
        demogym.collect(ENV, "no-such-teacher", 1, endpoint=endpoint, progress=False)
    assert "no-such-teacher" in err.value.message
    with pytest.raises(ValueError, match="episodes"):
        demogym.collect(ENV, "bangbang-pd", 0, endpoint=endpoint)
    # a missing parent folder is created (test_python_api.py has the refusals)
    demogym.collect(ENV, "bangbang-pd", 1, out=tmp_path / "no" / "such", endpoint=endpoint,
                    duration_s=0.1, progress=False)
    assert demogym.load_dataset(tmp_path / "no" / "such").total_episodes == 1
    with pytest.raises(demogym.NotFoundError, match="does not exist"):
        demogym.load_dataset(tmp_path / "missing")
    (tmp_path / "empty").mkdir()
    with pytest.raises(demogym.InvalidArgumentError, match="not a Minari-layout dataset"):
        demogym.load_dataset(tmp_path / "empty")


def test_metadata_space_strings_are_minaris(cli_dataset):
    meta = json.loads((cli_dataset / "data" / "metadata.json").read_text())
    space = json.loads(meta["observation_space"])
    assert space["type"] == "Box" and space["shape"] == [4] and space["low"][0] == "-inf"
    d = demogym.load_dataset(cli_dataset)
    assert demogym.spaces.box_to_minari(d.observation_space) == meta["observation_space"]
