#!/usr/bin/python3
"""demogym.report renders every picture of a tiny experiment run."""
import json
import os
import pathlib
import struct
import subprocess
import sys

import numpy as np
import pytest

import demogym.client

from demogym import report

BIN = pathlib.Path(os.environ.get("DEMOGYM_BIN_DIR",
                                  pathlib.Path(__file__).resolve().parents[3] / "build" / "bin"))


def png_size(path: pathlib.Path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    width, height = struct.unpack(">II", data[16:24])
    return width, height, len(data)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> pathlib.Path:
    out = tmp_path_factory.mktemp("run") / "t1-e3"
    subprocess.run([str(BIN / "demogym"), "experiment", "cartpole-t1-e3", "--epochs", "5",
                    "--out", str(out)], check=True, capture_output=True, timeout=300)
    return out


def test_every_picture_is_rendered(run_dir):
    paths = report.render(run_dir)
    names = {p.name for p in paths} - {"executions.mp4"}  # the MP4 where ffmpeg exists
    assert names == set(report.FIGURES) | {"index.md", report.VIDEO}
    for name, (w_in, h_in) in report.FIGURES.items():
        width, height, size = png_size(run_dir / name)
        assert (width, height) == (w_in * report.DPI, h_in * report.DPI), name
        assert size > 10_000, f"{name} looks empty ({size} bytes)"
    index = (run_dir / "index.md").read_text()
    assert "| cartpole-t1-e3 |" in index
    for name in report.FIGURES:
        assert f"]({name})" in index


def test_results_have_the_kind_and_the_grid36_trajectories(run_dir):
    results = json.loads((run_dir / "results.json").read_text())
    assert results["kind"] == "imitation"
    names = results["env"]["state_names"]
    assert names == ["x", "x_dot", "theta", "theta_dot"]
    grid = results["evaluations"]["grid36"]
    assert grid["episodes"] == len(grid["per_episode"]) == 36
    assert grid["successes"] == sum(e["success"] for e in grid["per_episode"])
    for e in grid["per_episode"]:
        states = np.asarray(e["trajectory"]["states"])
        actions = np.asarray(e["trajectory"]["actions"])
        assert states.shape == (e["steps"] + 1, len(names))
        assert actions.shape == (e["steps"], 1)
        np.testing.assert_allclose(states[0], e["initial_state"], rtol=1e-6, atol=1e-12)
        assert np.all(np.abs(actions) <= 20.0 + 1e-9)  # the force limit
    # random:100,7 keeps its outcomes without trajectories
    assert "trajectory" not in results["evaluations"]["random:100,7"]["per_episode"][0]
    # the teacher's map: values of bangbang-pd over (theta, theta_dot) at x = x_dot = 0
    m = results["teacher_map"]
    assert (m["teacher"], m["x"]["name"], m["y"]["name"]) == ("bangbang-pd", "theta", "theta_dot")
    assert m["state"] == {"x": 0.0, "x_dot": 0.0}
    values = np.asarray(m["values"])
    assert values.shape == (len(m["y"]["values"]), len(m["x"]["values"]))
    assert np.ptp(values) > 1.0


def test_the_report_needs_no_server(run_dir, muscle_bc_run, monkeypatch):
    """Every picture comes from results.json, the dataset and the policy: no
    client is made and no server is started."""
    def no_client(*args, **kwargs):
        raise AssertionError("the report made a client")
    monkeypatch.setattr(demogym.client.Client, "__init__", no_client)
    monkeypatch.setenv("DEMOGYM_SERVER", "/nonexistent/demogym-server")
    for run, figures in ((run_dir, report.FIGURES), (muscle_bc_run, report.MUSCLE_FIGURES)):
        for name in figures:
            (run / name).unlink(missing_ok=True)
        names = {p.name for p in report.render(run)} - {"executions.mp4"}
        assert names == set(figures) | {"index.md", report.VIDEO}
    # and as the command scripts/main.sh runs, with the server pointing nowhere
    env = dict(os.environ, DEMOGYM_SERVER="/nonexistent/demogym-server",
               PYTHONPATH=str(pathlib.Path(report.__file__).resolve().parents[2]))
    done = subprocess.run([sys.executable, "-m", "demogym.report", str(run_dir)], env=env,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert str(run_dir / "io_maps.png") in done.stdout.split()


def test_missing_run_is_a_usage_error(tmp_path, capsys):
    assert report.main([str(tmp_path)]) == 2
    assert "no results.json" in capsys.readouterr().err


# ---------------------------------------------------------------- Muscle arm

def test_muscle_run_gets_its_own_pictures(muscle_bc_run):
    paths = report.render(muscle_bc_run)
    names = {p.name for p in paths} - {"executions.mp4"}
    assert names == set(report.MUSCLE_FIGURES) | {"index.md", report.VIDEO}
    for name, (w_in, h_in) in report.MUSCLE_FIGURES.items():
        width, height, size = png_size(muscle_bc_run / name)
        assert (width, height) == (w_in * report.DPI, h_in * report.DPI), name
        assert size > 10_000, f"{name} looks empty ({size} bytes)"
    index = (muscle_bc_run / "index.md").read_text()
    assert "| muscle-bc |" in index
    for name in report.MUSCLE_FIGURES:
        assert f"]({name})" in index


def test_pwm_signature_of_an_excitation_dataset(tmp_path, cli, capsys):
    data = tmp_path / "mlprs"
    cli("collect", "MuscleArmReach-v0", "--teacher", "muscle-mlprs", "--episodes", 1,
        "--duration", 30, "--out", data)
    assert report.main([str(data)]) == 0
    assert str(data / "pwm_signature.png") in capsys.readouterr().out
    w_in, h_in = report.PWM_FIGURES["pwm_signature.png"]
    width, height, size = png_size(data / "pwm_signature.png")
    assert (width, height) == (w_in * report.DPI, h_in * report.DPI)
    assert size > 20_000
    assert "](pwm_signature.png)" in (data / "index.md").read_text()
    # the signature in numbers: theta follows the pressure difference (which
    # the PWM integrates from u) better than u itself
    episode = report.load_dataset(data).episodes[0]
    stats = report.pwm_statistics(episode.actions[:, 0], episode.observations)
    assert abs(stats["corr_theta_dp"]) > abs(stats["corr_theta_u"])
    assert stats["best_lag_steps"] >= 1


def test_a_dataset_of_another_env_is_a_usage_error(tmp_path, cli, capsys):
    data = tmp_path / "cp"
    cli("collect", "CartPoleSwingUp-v0", "--teacher", "bangbang-pd", "--episodes", 1,
        "--duration", 1, "--out", data)
    assert report.main([str(data)]) == 2
    assert "MuscleArmReach-v0 only" in capsys.readouterr().err
    assert not (data / "pwm_signature.png").exists()
