#!/usr/bin/python3
"""A dataset written by `demogym collect`, read back with h5py as Minari would.

Checks the on-disk layout of docs/design.md §6 exactly: the groups and datasets of each
episode, their shapes and dtypes, the group attributes, metadata.json and the
space strings in Minari's serialization; and that the same seeds give the same
dataset.
"""
import json
import os
import pathlib
import subprocess

import h5py
import numpy as np
import pytest

BIN = pathlib.Path(os.environ.get("DEMOGYM_BIN_DIR",
                                  pathlib.Path(__file__).resolve().parents[2] / "build" / "bin"))


def collect(out: pathlib.Path, seed: int = 3) -> None:
    subprocess.run(
        [str(BIN / "demogym"), "collect", "CartPoleSwingUp-v0", "--teacher", "bangbang-pd",
         "--episodes", "3", "--duration", "1.5", "--sensor-noise-deg", "1",
         "--actuator-noise-power", "0.1", "--seed", str(seed), "--out", str(out)],
        check=True, capture_output=True, timeout=120)


def deserialize_box(text: str):
    """Minari's space deserialization of a Box (minari.serialization)."""
    space = json.loads(text)
    assert space["type"] == "Box"
    low = np.array(space["low"], dtype=space["dtype"])
    high = np.array(space["high"], dtype=space["dtype"])
    assert list(low.shape) == space["shape"] == list(high.shape)
    return low, high


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> pathlib.Path:
    out = tmp_path_factory.mktemp("ds") / "cartpole"
    collect(out)
    return out


def test_files_and_metadata(dataset):
    data = dataset / "data"
    assert sorted(p.name for p in data.iterdir()) == ["main_data.hdf5", "metadata.json"]
    meta = json.loads((data / "metadata.json").read_text())
    for key in ("dataset_id", "total_episodes", "total_steps", "data_format",
                "observation_space", "action_space", "minari_version", "demogym"):
        assert key in meta, key
    assert meta["data_format"] == "hdf5"
    assert meta["total_episodes"] == 3
    assert meta["total_steps"] == 3 * 150
    assert meta["dataset_id"] == "demogym/cartpoleswingup-bangbang-pd-v0"
    assert isinstance(meta["observation_space"], str)
    assert isinstance(meta["action_space"], str)
    low, high = deserialize_box(meta["observation_space"])
    assert low.shape == (4,) and np.isinf(low[0]) and low[2] == 0.0
    assert high[2] == pytest.approx(2 * np.pi)
    a_low, a_high = deserialize_box(meta["action_space"])
    assert a_low.tolist() == [-20.0] and a_high.tolist() == [20.0]
    prov = meta["demogym"]
    assert prov["env_id"] == "CartPoleSwingUp-v0"
    assert prov["teacher"] == "bangbang-pd"
    assert prov["env_options"] == {"sensor_noise_deg": 1.0, "actuator_noise_power": 0.1}


def test_episode_groups(dataset):
    with h5py.File(dataset / "data" / "main_data.hdf5", "r") as f:
        assert sorted(f.keys()) == ["episode_0", "episode_1", "episode_2"]
        for i in range(3):
            g = f[f"episode_{i}"]
            assert sorted(g.keys()) == ["actions", "infos", "observations", "rewards",
                                        "terminations", "truncations"]
            assert g.attrs["id"] == i
            assert g.attrs["total_steps"] == 150
            assert g.attrs["seed"] == 3 + i
            assert g["observations"].shape == (151, 4) and g["observations"].dtype == np.float64
            assert g["actions"].shape == (150, 1) and g["actions"].dtype == np.float64
            assert g["rewards"].shape == (150,)
            assert g["terminations"].dtype == np.bool_ and g["truncations"].dtype == np.bool_
            assert not g["terminations"][()].any()
            assert g["truncations"][()].tolist() == [False] * 149 + [True]
            assert list(g["infos"].keys()) == ["teacher_action"]
            assert g["infos"]["teacher_action"].shape == (151, 1)
            # applied actions = teacher's actions + the held disturbance
            diff = g["actions"][()] - g["infos"]["teacher_action"][:150]
            assert np.allclose(diff[:100], diff[0]) and abs(diff[0, 0]) > 0


def test_same_seeds_same_dataset(dataset, tmp_path):
    twin = tmp_path / "twin"
    collect(twin)
    other = tmp_path / "other"
    collect(other, seed=4)
    with h5py.File(dataset / "data" / "main_data.hdf5", "r") as a, \
            h5py.File(twin / "data" / "main_data.hdf5", "r") as b, \
            h5py.File(other / "data" / "main_data.hdf5", "r") as c:
        for i in range(3):
            for key in ("observations", "actions", "rewards"):
                assert np.array_equal(a[f"episode_{i}/{key}"][()], b[f"episode_{i}/{key}"][()])
        assert not np.array_equal(a["episode_0/observations"][()],
                                  c["episode_0/observations"][()])
