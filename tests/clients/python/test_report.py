#!/usr/bin/python3
"""demogym.report renders every picture of a tiny experiment run."""
import os
import pathlib
import struct
import subprocess

import pytest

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
    names = {p.name for p in paths}
    assert names == set(report.FIGURES) | {"index.md"}
    for name, (w_in, h_in) in report.FIGURES.items():
        width, height, size = png_size(run_dir / name)
        assert (width, height) == (w_in * report.DPI, h_in * report.DPI), name
        assert size > 10_000, f"{name} looks empty ({size} bytes)"
    index = (run_dir / "index.md").read_text()
    assert "| cartpole-t1-e3 |" in index
    for name in report.FIGURES:
        assert f"]({name})" in index


def test_missing_run_is_a_usage_error(tmp_path, capsys):
    assert report.main([str(tmp_path)]) == 2
    assert "no results.json" in capsys.readouterr().err


# ---------------------------------------------------------------- Muscle arm (issue 7)

def test_muscle_run_gets_its_own_pictures(muscle_bc_run):
    paths = report.render(muscle_bc_run)
    assert {p.name for p in paths} == set(report.MUSCLE_FIGURES) | {"index.md"}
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
