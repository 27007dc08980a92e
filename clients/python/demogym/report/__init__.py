"""Pictures of an experiment run, as the seeds show them.

    /usr/bin/python3 -m demogym.report RUN_DIR

RUN_DIR is what `demogym experiment NAME --out RUN_DIR` writes. The report
needs no server: results.json holds everything the pictures need beside the
dataset and the policy (the grid36 trajectories, the teacher's map, the env's
component names). It dispatches on results.json's "kind":

- "imitation": a pendulum run (cart-pole, Furuta; demogym.report.imitation:
  io_maps.png, execution_phase.png, success_polar.png, training_mse.png,
  forces.png, and executions.gif, a few grid36 episodes drawn by
  demogym.render: demogym.report.video) or, when the env's state names a reach task (theta, theta_dot,
  p1, p2, theta_ref), a muscle-arm run (demogym.report.muscle);
- "sysid": an identification run (demogym.report.sysid:
  predictions_<model>.png, kstep.png, correlation_<model>.png);
- "dagger": a DAgger experiment (demogym.report.dagger: dagger.png, success
  against teacher-labelled samples round by round, BC runs beside it). A
  plain `demogym dagger --out DIR` run has DIR/rounds.json ("kind":
  "dagger") instead of results.json; the report reads that.

A benchmark run (`demogym benchmark run SUITE --out DIR`: DIR/benchmark.json)
gets DIR/index.html, one self-contained page of its results
(demogym.report.benchmark).

A seed sweep (`demogym experiment NAME --seeds K --out DIR`: DIR/summary.json
and DIR/seed_<s>/) gets every seed's pictures in its seed_<s>/ and
sweep.png (success per seed, median, IQM, pooled Wilson interval) with an
index.md linking every seed's page (demogym.report.sweep).

Each run gets an index.md with its table row(s) and the pictures. RUN_DIR may
also be a muscle-arm dataset directory (`demogym collect MuscleArmReach-v0
--teacher muscle-mlprs --episodes 1 --out DIR`): then the report draws the
PWM signature of its first episode (pwm_signature.png: u, p1, p2 and theta
against time).
"""
from __future__ import annotations

import argparse
import pathlib
import sys
from typing import List, Optional, Sequence

from demogym.data.datasets import load_dataset
from demogym.report import benchmark, dagger, imitation, muscle, sweep, sysid
from demogym.report.common import (DPI, ReportError, load_imitation_run, plot_training,
                                   read_results)
from demogym.report.dagger import DAGGER_FIGURES
from demogym.report.imitation import FIGURES
from demogym.report.muscle import MUSCLE_FIGURES, PWM_FIGURES, pwm_statistics, render_dataset
from demogym.report.sysid import sysid_figure_names
from demogym.report.video import VIDEO

__all__ = ["DAGGER_FIGURES", "DPI", "FIGURES", "MUSCLE_FIGURES", "PWM_FIGURES", "ReportError", "load_dataset",
           "main", "plot_training", "pwm_statistics", "render", "render_dataset",
           "sysid_figure_names", "VIDEO"]


def render(run_dir: pathlib.Path) -> List[pathlib.Path]:
    """Renders every picture of RUN_DIR and its index.md; returns the paths.
    Raises ReportError for a run the report cannot draw."""
    run_dir = pathlib.Path(run_dir)
    if benchmark.is_benchmark(run_dir):
        return benchmark.render(run_dir)
    if sweep.is_sweep(run_dir):
        return sweep.render(run_dir, render)
    results = read_results(run_dir)
    kind = results.get("kind")
    if kind == "sysid":
        return sysid.render(run_dir, results)
    if kind == "dagger":
        return dagger.render(run_dir, results)
    if kind != "imitation":
        raise ReportError(f"{run_dir}/results.json: kind {kind!r}, not imitation, sysid or "
                          "dagger; run `demogym experiment NAME --out DIR` again")
    run = load_imitation_run(run_dir, results)
    if muscle.is_reach(run.state_names):
        return muscle.render(run_dir, run)
    return imitation.render(run_dir, run)


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="python3 -m demogym.report", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run_dir", type=pathlib.Path,
                        help="what demogym experiment --out (also with --seeds K), demogym "
                             "dagger --out or demogym benchmark run --out wrote, or "
                             "a MuscleArmReach-v0 dataset (demogym collect --out)")
    args = parser.parse_args(argv)
    has_results = benchmark.is_benchmark(args.run_dir) or any(
        (args.run_dir / name).exists() for name in ("results.json", "rounds.json", sweep.SUMMARY))
    if not has_results and not (args.run_dir / "data" / "metadata.json").exists():
        print(f"demogym.report: {args.run_dir} has no results.json, rounds.json or summary.json; "
              "run `demogym experiment NAME --out DIR` (or with --seeds K) first",
              file=sys.stderr)
        return 2
    try:
        paths = render(args.run_dir) if has_results else render_dataset(args.run_dir)
    except ReportError as e:
        print(f"demogym.report: {e}", file=sys.stderr)
        return 2
    for path in paths:
        print(path)
    return 0
