"""demogym.dagger runs the C++ CLI's `demogym dagger ... --json` and returns
rounds.json's table. Skipped only while the CLI has no dagger
command at all."""
import json
import subprocess

import pytest

import demogym
from demogym.learning import dagger as dagger_module
from demogym.errors import InvalidArgumentError

ENV = "CartPoleSwingUp-v0"
DOCUMENT_KEYS = {"kind", "env_id", "teacher", "beta_schedule", "inputs", "hidden", "target",
                 "validation_protocol_first_seed", "rounds", "chosen_round", "chosen_by"}


@pytest.fixture(scope="module")
def has_dagger(bin_dir) -> None:
    help_run = subprocess.run([str(bin_dir / "demogym"), "dagger", "--help"],
                              capture_output=True, text=True, timeout=30)
    if help_run.returncode != 0 and "unknown command" in help_run.stderr:
        pytest.skip("this demogym CLI has no dagger command yet")


def test_a_short_run_returns_the_rounds_table(has_dagger, tmp_path):
    out = tmp_path / "dagger"
    run = demogym.dagger(ENV, teacher="bangbang-pd", out=out, init_episodes=1, init="random",
                         rounds=2, episodes_per_round=1, duration_s=2.0, beta="linear:2",
                         hidden=(3,), epochs=3, restarts=1, seed=4, progress=False,
                         timeout_s=600)
    assert isinstance(run, demogym.DaggerResult)
    assert run.out == out
    assert set(run.document) == DOCUMENT_KEYS
    assert run.document["kind"] == "dagger" and run.document["env_id"] == ENV
    assert run.document["teacher"] == "bangbang-pd"
    assert [r["round"] for r in run.rounds] == [0, 1, 2]
    for r in run.rounds:
        assert set(r) == set(dagger_module.ROUND_KEYS)
        assert set(r["validation"]) == {"protocol", "successes", "episodes"}
        assert set(r["grid36"]) == {"successes", "episodes"}
        assert 0 <= r["grid36"]["successes"] <= r["grid36"]["episodes"] == 36
        assert 0.0 <= r["beta"] <= 1.0
    assert [r["beta"] for r in run.rounds][1:] == [0.5, 0.0]  # linear:2
    labelled = [r["teacher_labelled_samples"] for r in run.rounds]
    assert labelled == sorted(labelled) and labelled[0] > 0  # the data aggregates
    assert run.chosen_round in (0, 1, 2) and run.chosen["round"] == run.chosen_round
    # the document is OUT/rounds.json, the chosen policy OUT/policy.json
    assert json.loads((out / "rounds.json").read_text()) == run.document
    assert run.policy_path.is_file()
    demogym.MlpPolicy.load(run.policy_path)


def test_flags_errors_map_onto_demogym_errors(has_dagger, tmp_path):
    with pytest.raises(InvalidArgumentError, match="unknown flag '--no-such-flag'"):
        demogym.dagger(ENV, teacher="bangbang-pd", out=tmp_path / "x", no_such_flag=1,
                       progress=False)
    with pytest.raises((demogym.NotFoundError, InvalidArgumentError), match="NoSuchEnv-v0"):
        demogym.dagger("NoSuchEnv-v0", teacher="bangbang-pd", out=tmp_path / "y", rounds=1,
                       progress=False)


def test_arguments_are_checked_before_the_cli_runs(tmp_path):
    for bad in ("linear:0", "exp:2", 1.5, "half", True):
        with pytest.raises(ValueError, match="beta must be a schedule"):
            demogym.dagger(ENV, teacher="bangbang-pd", out=tmp_path, beta=bad)
    with pytest.raises(InvalidArgumentError, match="init_data .* not both"):
        demogym.dagger(ENV, teacher="bangbang-pd", out=tmp_path, init_data=tmp_path,
                       init_episodes=2)
    with pytest.raises(InvalidArgumentError, match="rounds must be an int"):
        demogym.dagger(ENV, teacher="bangbang-pd", out=tmp_path, rounds=-1)
    with pytest.raises(InvalidArgumentError, match="--duration"):
        demogym.dagger(ENV, teacher="bangbang-pd", out=tmp_path, duration=5)
    args = dagger_module.dagger_args(ENV, "bangbang-pd", "OUT", init_episodes=2, init="random",
                            rounds=3, episodes_per_round=5, duration_s=20, beta=0.5,
                            hidden=(5, 3), epochs=10, inputs=["x", "sin(theta)"],
                            target="teacher", restarts=2, seed=7, sensor_noise_deg=1,
                            actuator_noise_power=0.1, options={"pole_mass": 0.2},
                            teacher_options={"gain": 2}, validation_episodes=4,
                            no_grid36=True, round_epochs=None)
    assert args == [ENV, "--teacher", "bangbang-pd", "--init-episodes", "2", "--init", "random",
                    "--rounds", "3", "--episodes-per-round", "5", "--duration", "20.0",
                    "--beta", "0.5", "--hidden", "5,3", "--epochs", "10", "--inputs",
                    "x,sin(theta)", "--target", "teacher", "--restarts", "2", "--seed", "7",
                    "--sensor-noise-deg", "1.0", "--actuator-noise-power", "0.1", "--out", "OUT",
                    "--validation-episodes", "4", "--no-grid36", "--option", "pole_mass=0.2",
                    "--teacher-option", "gain=2"]


def test_the_clis_progress_is_passed_on_as_it_runs(tmp_path, capsys):
    # the runner demogym.dagger uses, on a command that exists already
    from demogym._cli import run_cli
    args = [ENV, "--teacher", "bangbang-pd", "--episodes", "2", "--duration", "0.5",
            "--out", str(tmp_path / "d")]
    quiet = run_cli("collect", args, timeout_s=120)
    assert capsys.readouterr().err == ""
    loud = run_cli("collect", args + ["--force"], timeout_s=120, echo_stderr=True)
    assert "demonstrate" in capsys.readouterr().err
    assert loud == quiet
