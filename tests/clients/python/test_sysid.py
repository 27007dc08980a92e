#!/usr/bin/python3
"""demogym.sysid: fit / validate through the C++ CLI, load_model."""
import json
import pathlib
from typing import Tuple

import numpy as np
import pytest

import demogym
from demogym.data import datasets
from demogym.learning import sysid
from demogym.spaces import Box

# y(t) = 1.5 y(t−1) − 0.7 y(t−2) + 0.5 u(t−1) + 0.3 u(t−2): poles |z| = √0.7
A1, A2, B1, B2 = 1.5, -0.7, 0.5, 0.3


def arx_episode(rng: np.random.Generator, steps: int, index: int) -> datasets.Episode:
    # piecewise-constant ±1 input, held 1..5 samples
    u = np.empty(steps)
    t = 0
    while t < steps:
        hold = int(rng.integers(1, 6))
        u[t:t + hold] = rng.choice([-1.0, 1.0])
        t += hold
    y = np.zeros(steps + 1)
    for t in range(2, steps + 1):
        y[t] = A1 * y[t - 1] + A2 * y[t - 2] + B1 * u[t - 1] + B2 * u[t - 2]
    return datasets.Episode(
        observations=y.reshape(-1, 1), actions=u.reshape(-1, 1), rewards=np.zeros(steps),
        terminations=np.zeros(steps, dtype=bool), truncations=np.zeros(steps, dtype=bool),
        teacher_actions=np.zeros((steps + 1, 1)), seed=index, initial_state=np.zeros(2),
        success=False, id=index)


def write_arx(path: pathlib.Path, episodes: int = 2, steps: int = 300) -> pathlib.Path:
    rng = np.random.default_rng(8)
    d = demogym.Dataset(
        dataset_id="test/arx-v0", env_id="", observation_space=Box(-1e3, 1e3, (1,)),
        action_space=Box(-1.0, 1.0, (1,)), metadata={},
        episodes=[arx_episode(rng, steps, i) for i in range(episodes)])
    d.metadata = datasets._metadata(d, {"observation_names": ["y"], "action_names": ["u"]})
    demogym.write_dataset(path, d)
    return path


@pytest.fixture(scope="module")
def arx(tmp_path_factory) -> pathlib.Path:
    return write_arx(tmp_path_factory.mktemp("arx") / "arx")


@pytest.fixture(scope="module")
def linear_nnarx(arx: pathlib.Path) -> Tuple[pathlib.Path, dict]:
    out = arx.parent / "nnarx.json"
    summary = sysid.fit(arx, model="nnarx", na=2, nb=2, hidden=0, epochs=50, out=out)
    return out, summary


def test_fit_returns_the_cli_summary(arx: pathlib.Path, linear_nnarx) -> None:
    out, summary = linear_nnarx
    assert pathlib.Path(summary["out"]) == out and out.is_file()
    assert summary["model"] == "nnarx"
    assert summary["inputs"] == ["u"] and summary["outputs"] == ["y"]
    assert summary["weights"] == 5  # linear: 2 y lags + 2 u lags + bias
    assert summary["total_samples"] == 600
    # the first 0.75: episode 0 and the start of episode 1, less t0 = 2 per record
    assert summary["estimation_samples"] == 450 - 2 * 2
    assert summary["stages"] and summary["stages"][-1]["mse_final_scaled"] < 1e-12


@pytest.mark.parametrize("model", ["nnarx", "lnu"])
def test_a_linear_model_recovers_the_arx_system(arx: pathlib.Path, model: str) -> None:
    out = arx.parent / f"{model}-fit.json"
    sysid.fit(arx, model=model, na=2, nb=2, hidden=0, epochs=50, out=out)
    report = sysid.validate(arx, out, k=5)
    assert report["split"] == 0.75 and report["k"] == 5
    val = report["validation"]
    assert val["samples"] == 150 - 2
    y_var = float(np.var(datasets.load_dataset(arx)[1].observations[150:300]))
    assert val["one_step"]["mse"][0] < 1e-10 * y_var
    assert val["one_step"]["r2"][0] == pytest.approx(1.0, abs=1e-9)
    # noise-free and exact: the free run is as good as the one-step prediction
    assert val["simulation"]["r2"][0] == pytest.approx(1.0, abs=1e-8)


def test_lnu_weights_are_the_known_coefficients(arx: pathlib.Path) -> None:
    out = arx.parent / "lnu-coefficients.json"
    sysid.fit(arx, model="lnu", na=2, nb=2, out=out)
    m = sysid.load_model(out)
    assert m["unit"] == "lnu" and m["structure"] == "arx"
    assert m["orders"]["na"] == 2 and m["orders"]["nb"] == 2
    w = np.asarray(m["networks"][0]["weights"])  # [bias, y(t−1), y(t−2), u(t−1), u(t−2)]
    sy = m["output_scaling"]["scale"][0]
    su = m["input_scaling"]["scale"][0]
    # scaled z = (x − offset)·scale: a_i are scale-free, b_j = w_j·su/sy
    np.testing.assert_allclose([w[1], w[2], w[3] * su / sy, w[4] * su / sy],
                               [A1, A2, B1, B2], atol=1e-7)


def test_k1_equals_one_step(arx: pathlib.Path, linear_nnarx) -> None:
    out, _ = linear_nnarx
    report = sysid.validate(arx, out, k=1)
    for part in ("estimation", "validation"):
        assert report[part]["k_step"]["mse"] == report[part]["one_step"]["mse"]
    corr = report["correlation"]
    assert corr["max_lag"] == 20 and corr["outputs"][0]["output"] == "y"


def test_validate_split_and_max_lag(arx: pathlib.Path, linear_nnarx) -> None:
    out, _ = linear_nnarx
    report = sysid.validate(arx, out, split=0.5, max_lag=5)
    assert report["split"] == 0.5
    assert report["validation"]["samples"] == 300 - 2
    assert report["correlation"]["max_lag"] == 5


def test_load_model_checks_the_format(tmp_path: pathlib.Path, linear_nnarx) -> None:
    out, _ = linear_nnarx
    m = sysid.load_model(out)
    assert m["format"] == "demogym-sysid-model" and m["inputs"] == ["u"]
    policy = tmp_path / "policy.json"
    policy.write_text(json.dumps({"format": "demogym-mlp-policy", "layers": []}))
    with pytest.raises(demogym.InvalidArgumentError, match="demogym-sysid-model"):
        sysid.load_model(policy)
    with pytest.raises(demogym.NotFoundError, match="does not exist"):
        sysid.load_model(tmp_path / "none.json")
    (tmp_path / "bad.json").write_text("{")
    with pytest.raises(demogym.InvalidArgumentError, match="not JSON"):
        sysid.load_model(tmp_path / "bad.json")


def test_a_missing_dataset_raises_not_found(tmp_path: pathlib.Path) -> None:
    with pytest.raises(demogym.NotFoundError, match="does not exist"):
        sysid.fit(tmp_path / "nothing", na=2, nb=2, out=tmp_path / "m.json")
    assert not (tmp_path / "m.json").exists()


def test_lags_longer_than_the_records_raise(tmp_path: pathlib.Path) -> None:
    short = write_arx(tmp_path / "short", episodes=1, steps=20)
    with pytest.raises(demogym.InvalidArgumentError, match="longer than the lags"):
        sysid.fit(short, na=30, nb=2, out=tmp_path / "m.json")


def test_bad_arguments_raise_with_the_cli_message(arx: pathlib.Path,
                                                  tmp_path: pathlib.Path, linear_nnarx) -> None:
    with pytest.raises(demogym.InvalidArgumentError, match="no column 'theta'"):
        sysid.fit(arx, na=2, nb=2, outputs=["theta"], out=tmp_path / "m.json")
    with pytest.raises(demogym.InvalidArgumentError, match="model"):
        sysid.fit(arx, model="narmax", na=2, nb=2, out=tmp_path / "m.json")
    with pytest.raises(demogym.InvalidArgumentError, match="na must be"):
        sysid.fit(arx, na=-1, nb=2, out=tmp_path / "m.json")
    with pytest.raises(demogym.InvalidArgumentError, match="split"):
        sysid.validate(arx, linear_nnarx[0], split=1.5)
    with pytest.raises(demogym.NotFoundError):
        sysid.validate(arx, tmp_path / "none.json")


def test_the_cli_binary_is_found_beside_the_server(monkeypatch, bin_dir: pathlib.Path) -> None:
    monkeypatch.delenv("DEMOGYM_CLI", raising=False)
    monkeypatch.setenv("DEMOGYM_SERVER", str(bin_dir / "demogym-server"))
    assert sysid.cli_binary() == bin_dir / "demogym"
    # a DEMOGYM_CLI that names no binary is an error, not a silent fall-through
    monkeypatch.setenv("DEMOGYM_CLI", str(bin_dir / "no-such-binary"))
    with pytest.raises(demogym.ServerUnavailableError,
                       match="DEMOGYM_CLI=.*no-such-binary is not an executable file"):
        sysid.cli_binary()


def test_the_cli_binary_is_found_on_path(monkeypatch, tmp_path, bin_dir: pathlib.Path) -> None:
    """An installed CLI, reached only through PATH (no DEMOGYM_* set, not from a checkout)."""
    from demogym import server
    for name in ("DEMOGYM_CLI", "DEMOGYM_SERVER"):
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setattr(server, "IN_CHECKOUT", False)
    (tmp_path / "demogym").symlink_to(bin_dir / "demogym")
    monkeypatch.setenv("PATH", str(tmp_path))
    assert sysid.cli_binary() == tmp_path / "demogym"
    monkeypatch.setenv("PATH", str(tmp_path / "none"))
    monkeypatch.setattr(server, "SYSTEM_BIN_DIRS", ())
    monkeypatch.setattr(server.sys, "prefix", str(tmp_path / "prefix"))
    monkeypatch.setattr(server.sysconfig, "get_path", lambda name: str(tmp_path / "scripts"))
    with pytest.raises(demogym.ServerUnavailableError) as err:
        sysid.cli_binary()
    assert "no demogym binary found" in str(err.value) and "DEMOGYM_CLI=" in str(err.value)
    assert "cmake --install build" in str(err.value) and "endpoint=" not in str(err.value)
