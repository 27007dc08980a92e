#!/usr/bin/python3
"""demogym.report draws a DAgger run: success against
teacher-labelled samples round by round, the BC runs beside it."""
import copy
import json
import pathlib
import struct
import sys

import numpy as np
import pytest

from demogym import report

ROUNDS = {
    "kind": "dagger", "env_id": "CartPoleSwingUp-v0", "teacher": "bangbang-pd",
    "beta_schedule": "linear:3", "inputs": ["x", "x_dot", "sin(theta)", "cos(theta)", "theta_dot"],
    "hidden": [5], "target": "teacher", "validation_protocol_first_seed": 500000,
    "rounds": [
        {"round": r, "beta": beta, "episodes": episodes, "samples": samples,
         "teacher_labelled_samples": labelled, "train_mse": mse,
         "validation": {"protocol": "random:20,500000", "successes": val, "episodes": 20},
         "grid36": {"successes": grid, "episodes": 36}, "seconds": 10.0 + r,
         "policy": f"round_{r}/policy.json", "dataset": f"round_{r}/dataset"}
        for r, beta, episodes, samples, labelled, mse, val, grid in [
            (0, 1.0, 2, 10000, 10000, 0.8, 4, 9),
            (1, 2 / 3, 5, 10000, 20000, 0.5, 11, 20),
            (2, 1 / 3, 5, 10000, 30000, 0.4, 17, 31),
            (3, 0.0, 5, 10000, 40000, 0.35, 16, 33)]],
    "chosen_round": 2, "chosen_by": "validation"}
BC = ["cartpole-t2-fixed5", "cartpole-t2-rand5", "cartpole-t2-rand10"]


def png_size(path: pathlib.Path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    width, height = struct.unpack(">II", data[16:24])
    return width, height, len(data)


def write(path: pathlib.Path, content) -> pathlib.Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(content, indent=1))
    return path


@pytest.fixture()
def experiment_dir(tmp_path) -> pathlib.Path:
    """A DAgger experiment's run dir beside one of its three BC runs."""
    run = tmp_path / "cartpole-dagger"
    write(run / "results.json", {"kind": "dagger", "experiment": "cartpole-dagger",
                                 "rounds": ROUNDS, "chosen_round": 2, "bc_experiments": BC,
                                 "row": {"grid36": "31/36", "samples": 30000}})
    write(tmp_path / "cartpole-t2-fixed5" / "results.json", {
        "kind": "imitation", "row": {"samples": 25000, "grid36": "12/36"},
        "evaluations": {"grid36": {"episodes": 36, "successes": 12, "success_rate": 1 / 3}}})
    # a run dir without results.json is missing too
    (tmp_path / "cartpole-t2-rand10").mkdir()
    return run


def test_the_dagger_picture_and_index_name_the_bc_points(experiment_dir, run_python):
    result = run_python(f"import sys; from demogym.report import main; "
                        f"sys.exit(main([{str(experiment_dir)!r}]))", timeout=120)
    assert result.returncode == 0, result.stderr
    assert str(experiment_dir / "dagger.png") in result.stdout.split()
    width, height, size = png_size(experiment_dir / "dagger.png")
    w_in, h_in = report.DAGGER_FIGURES["dagger.png"]
    assert (width, height) == (w_in * report.DPI, h_in * report.DPI)
    assert size > 20_000, f"dagger.png looks empty ({size} bytes)"
    index = (experiment_dir / "index.md").read_text()
    assert index.startswith("# cartpole-dagger")
    assert "cartpole-t2-fixed5 (25000 samples, grid36 12/36)" in index
    assert "BC runs missing" in index
    missing = index.split("BC runs missing", 1)[1].splitlines()[0]
    assert "cartpole-t2-rand5" in missing and "cartpole-t2-rand10" in missing
    assert "cartpole-t2-fixed5" not in missing
    assert "Chosen: round 2 (by validation)" in index
    assert "| 2 | 0.3333 | 5 | 10000 | 30000 | 0.4 | 17/20 | 31/36 | 12 |" in index
    assert "](dagger.png)" in index


def test_a_plain_dagger_run_has_rounds_json_only(tmp_path):
    run = tmp_path / "out"
    write(run / "rounds.json", ROUNDS)
    paths = report.render(run)
    assert [p.name for p in paths] == ["dagger.png", "index.md"]
    assert png_size(run / "dagger.png")[:2] == (900, 550)
    index = (run / "index.md").read_text()
    assert index.startswith("# DAgger: CartPoleSwingUp-v0")
    # without BC runs to compare, the page says nothing about them
    assert "BC" not in index and "bc_experiments" not in index and "results.json" not in index
    assert report.main([str(run)]) == 0


def test_rounds_list_in_results_and_missing_outcomes(tmp_path):
    # results.json with the rounds list itself; a round without a grid36 outcome
    doc = copy.deepcopy(ROUNDS)
    doc["rounds"][1]["grid36"] = None
    run = tmp_path / "run"
    write(run / "results.json", dict(doc, bc_experiments=["nowhere"]))
    report.render(run)
    index = (run / "index.md").read_text()
    assert "| 1 | 0.6667 | 5 | 10000 | 20000 | 0.5 | 11/20 | – |" in index
    assert "BC runs missing (no ../NAME/results.json with a grid36 outcome): nowhere." in index
    write(run / "results.json", {"kind": "dagger", "rounds": []})
    with pytest.raises(report.ReportError, match="no rounds"):
        report.render(run)


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-q"]))


def test_an_experiment_run_with_grid36_trajectories_gets_its_video(tmp_path):
    # `demogym experiment` DAgger runs record grid36's trajectories and the env's dt
    from PIL import Image
    run = tmp_path / "run"
    steps = 200
    theta = np.linspace(np.pi, 0.0, steps + 1)
    states = np.stack([np.linspace(0, 1, steps + 1), np.zeros(steps + 1), theta,
                       np.zeros(steps + 1)], axis=1)
    per_episode = [{"initial_state": states[0].tolist(), "success": k != 1,
                    "final_window_mean": [0.0, 0.0],
                    "trajectory": {"states": states.tolist(), "actions": [[0.0]] * steps}}
                   for k in range(3)]
    write(run / "results.json", {
        "kind": "dagger", "experiment": "cartpole-dagger", "rounds": ROUNDS, "chosen_round": 2,
        "env_id": "CartPoleSwingUp-v0", "env": {"dt": 0.01},
        "evaluations": {"grid36": {"episodes": 3, "successes": 2, "per_episode": per_episode}}})
    names = [p.name for p in report.render(run)]
    assert names == ["dagger.png", report.VIDEO, "index.md"]
    with Image.open(run / report.VIDEO) as gif:
        assert gif.n_frames >= 3 * 20  # 3 episodes of 2 s at 10 frames a second
    assert f"]({report.VIDEO})" in (run / "index.md").read_text()
