"""demogym.report.benchmark's parts that need no run (the whole page of a
real run is the ctest benchmark_page, tests/report/page_check.py): the
outcome map's angles from the envs' grids, the maps of runs unpacked from an
archive (their starts asked of the env, through the embedded server), the
robustness section with and without the "robustness" key, and a missing
summary's message."""
import base64
import io
import pathlib
import re

import numpy as np
import pytest
from PIL import Image

from demogym.report import ReportError, benchmark


def decoded(uri: str) -> Image.Image:
    assert uri.startswith("data:image/png;base64,")
    return Image.open(io.BytesIO(base64.b64decode(uri.split(",", 1)[1])))


def test_the_grids_sweep_is_the_angle_around_the_circle():
    # cart-pole / Furuta: [0, 0, k * 10 deg, 0]; muscle arm: its reach target (index 4)
    pendulum = np.zeros((36, 4))
    pendulum[:, 2] = np.arange(36) * np.pi / 18
    angle, name = benchmark.start_angles(pendulum)
    np.testing.assert_array_equal(angle, pendulum[:, 2])
    assert name == "state component 2 of the start"
    muscle = np.tile([0.1, 0.0, 3.0, 3.0, 0.0], (36, 1))
    muscle[:, 4] = np.deg2rad(np.linspace(-50, 50, 36))
    angle, name = benchmark.start_angles(muscle)
    assert name == "state component 4 of the start" and np.isclose(angle.max(), np.deg2rad(50))
    # FlexArm's 6 x 6 targets (the last two components): each start a place of its own
    flex = np.zeros((36, 8))
    flex[:, 6] = np.repeat(np.linspace(-1.0, 1.0, 6), 6)
    flex[:, 7] = np.tile(np.linspace(-0.5, 0.5, 6), 6)
    angle, name = benchmark.start_angles(flex)
    np.testing.assert_allclose(angle, np.arange(36) * np.pi / 18)
    assert name == "the start's place in the grid, 10° each"


def robustness(learners):
    axes = {"pole-mass": {"values": [0.05, 0.1], "success_mean": [1.0, 0.5], "score": 0.75},
            "delay": {"values": [0, 4], "success_mean": [1.0, 0.0], "score": 0.5}}
    rows = {n: {"score": 0.625, "score_ci": [0.5, 0.75], "axes": axes} for n in learners}
    teacher = {"score": 1.0, "axes": {a: {"values": v["values"], "success": [1, 1]}
                                      for a, v in axes.items()}}
    return {"tasks": {"furuta": {"budget": 22500, "protocol": "grid36", "learners": rows,
                                 "reference": {"teacher": teacher}}},
            "across_tasks": {n: {"score": 0.625, "score_ci": [0.5, 0.75]} for n in learners}}


def test_robustness_bars_are_drawn_only_when_the_summary_has_them():
    learners = ["bc", "dagger"]
    summary = {"selection": {"learners": learners}}
    assert benchmark.robustness_section(summary) == "<p>No robustness axes in this run.</p>"
    html = benchmark.robustness_section(dict(summary, robustness=robustness(learners)))
    assert 'alt="robustness bars"' in html and "0.62 [0.50, 0.75]" in html
    image = decoded(benchmark.robustness_figure(robustness(learners), learners))
    assert image.width > 300 and image.height > 200


def test_a_run_without_its_summary_is_a_clear_error(tmp_path: pathlib.Path):
    (tmp_path / "benchmark.json").write_text("{}")
    with pytest.raises(ReportError, match="summary.json is missing.*demogym benchmark run"):
        benchmark.render(tmp_path)


def test_the_dagger_target_says_where_it_holds_misses_or_was_not_run():
    suite = {"tasks": [{"name": t, "budgets": [10, 20]} for t in ("a", "b", "c")]}

    def cell(task, budget, successes):
        return {"task": task, "learner": "dagger", "budget": budget,
                "protocols": {"grid36": {"successes": successes}}}

    summary = {"cells": [cell("a", 20, [36, 35, 30]), cell("b", 20, [36, 34, 20]),
                         cell("c", 10, [36, 36, 36])]}
    rows = re.findall(r"<tr><td>(\w)</td><td>20</td><td>([^<]*)</td><td>([^<]*)</td></tr>",
                      benchmark.target_table(summary, suite))
    assert rows == [("a", "35/36", "holds"), ("b", "34/36", "MISSES"),
                    ("c", "–", "not in this run")]


def test_outcome_maps_take_the_starts_from_a_run_that_records_them():
    # a cell unpacked from an archive has outcomes and steps, not starts
    starts = np.zeros((36, 4))
    starts[:, 2] = np.arange(36) * np.pi / 18
    unpacked = {"task": "t", "learner": "bc", "budget": 10, "evaluations": {"grid36": {
        "per_episode": [{"success": i % 2 == 0, "steps": 5} for i in range(36)]}}}
    ran = {"task": "t", "learner": "dagger", "budget": 10, "evaluations": {"grid36": {
        "per_episode": [{"success": True, "steps": 5, "initial_state": list(s)}
                        for s in starts]}}}
    assert benchmark.grid36_starts([unpacked]) is None
    np.testing.assert_array_equal(benchmark.grid36_starts([unpacked, ran]), starts)
    image = decoded(benchmark.outcome_figure("t", [unpacked, ran], ["bc", "dagger"]))
    assert image.width > 300


def test_a_run_unpacked_from_an_archive_gets_its_maps_starts_from_the_env():
    # no cell records starts: the page asks the task's env for its grid, the
    # protocol's starts (those a client-side evaluation runs from). About 2 s.
    from demogym.benchmark import tasks

    suite = tasks.suite("imitation-v1")
    task = suite.task("cartpole-home")
    zero = task.evaluate(lambda obs: np.zeros((len(obs), 1)))
    want = np.array([e["initial_state"] for e in zero["per_episode"]])
    got = benchmark.task_grid36_starts(suite.document, "cartpole-home")
    np.testing.assert_array_equal(got, want)
    unpacked = {"task": "cartpole-home", "learner": "bc", "budget": 10, "evaluations": {
        "grid36": {"per_episode": [{"success": e["success"], "steps": e["steps"]}
                                   for e in zero["per_episode"]]}}}
    selection = {"tasks": ["cartpole-home"], "learners": ["bc"]}
    maps = benchmark.outcome_maps(suite.document, selection, [unpacked])
    assert maps.count("<img") == 1 and "cartpole-home outcome map" in maps
    broken = dict(suite.document, tasks=[dict(t, env_id="NoSuchEnv-v0") for t in
                                         suite.document["tasks"]])
    note = benchmark.outcome_maps(broken, selection, [unpacked])
    assert "<img" not in note and "record no start states" in note
