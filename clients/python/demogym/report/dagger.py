"""The picture of a DAgger run: success against the teacher's
labels, round by round, with behavioural cloning of the same env beside it.

The rounds come from a DAgger experiment's results.json ("kind": "dagger",
"rounds": rounds.json's document, or the rounds list itself) or from the
rounds.json of a plain `demogym dagger --out DIR` run. dagger.png draws, for
every round, the validation rate and the grid36 rate (in %, 95 % Wilson
intervals) against the teacher-labelled samples the round trained on, β
beside each round, the chosen round ringed; each BC experiment results.json
lists in "bc_experiments" whose run directory is a sibling of DIR
(DIR/../NAME/results.json) is a star at (its row's samples, its grid36
rate). index.md has the rounds table and names the BC runs drawn and the
ones missing (nothing about BC when none is listed).
"""
from __future__ import annotations

import dataclasses
import json
import math
import pathlib
from typing import Any, Dict, List, Optional, Sequence, Tuple

import matplotlib.pyplot as plt
import numpy as np

from demogym.learning import statistics
from demogym.report import video
from demogym.report.common import DPI, ReportError, grid36_executions, save, write_index

DAGGER_FIGURES = {"dagger.png": (9, 5.5)}  # name: (width, height) in inches
CAPTION = "Success against teacher-labelled samples, round by round (β beside each round), " \
          "with behavioural cloning of the same env"
ROUND_COLUMNS = ("round", "beta", "episodes", "samples", "teacher_labelled_samples", "train_mse",
                 "validation", "grid36", "seconds")


@dataclasses.dataclass
class BcPoint:
    """A BC experiment beside the rounds: its samples and grid36 outcome."""
    name: str
    samples: int
    successes: int
    episodes: int


def dagger_document(results: Dict[str, Any]) -> Dict[str, Any]:
    """rounds.json's document, from rounds.json itself or from a DAgger
    experiment's results.json (its "rounds" the document or the list; the
    experiment's own keys, bc_experiments and chosen_round, kept)."""
    rounds = results.get("rounds")
    if isinstance(rounds, dict):
        doc = dict(rounds)
        for key in ("bc_experiments", "chosen_round", "chosen_by", "experiment", "env_id"):
            if key in results and key not in doc:
                doc[key] = results[key]
    else:
        doc = dict(results)
    if not isinstance(doc.get("rounds"), list) or not doc["rounds"]:
        raise ReportError("the DAgger run has no rounds; run `demogym dagger ... --out DIR` "
                          "again")
    return doc


def _fraction(value: Any) -> Optional[Tuple[int, int]]:
    """(successes, episodes) of {"successes", "episodes"} or "k/n"; None if
    neither."""
    if isinstance(value, dict) and "successes" in value and "episodes" in value:
        return int(value["successes"]), int(value["episodes"])
    if isinstance(value, str) and "/" in value:
        k, n = value.split("/", 1)
        try:
            return int(k), int(n)
        except ValueError:
            return None
    return None


def bc_points(run_dir: pathlib.Path, names: Sequence[str]) -> Tuple[List[BcPoint], List[str]]:
    """The BC experiments named that have a sibling run directory with a
    grid36 outcome, and the names of the others."""
    found: List[BcPoint] = []
    missing: List[str] = []
    for name in names:
        path = run_dir.resolve().parent / name / "results.json"
        try:
            results = json.loads(path.read_text())
            row = results.get("row", {})
            outcome = _fraction(results.get("evaluations", {}).get("grid36")) or \
                _fraction(row.get("grid36"))
            if outcome is None or outcome[1] < 1:
                raise KeyError("grid36")
            found.append(BcPoint(name, int(row["samples"]), *outcome))
        except (OSError, ValueError, KeyError, TypeError, AttributeError):
            missing.append(name)
    return found, missing


def _rates(rows: Sequence[Dict[str, Any]], key: str) -> np.ndarray:
    """(rate, low, high) in % per round (NaN where the round has no outcome)."""
    out = np.full((len(rows), 3), np.nan)
    for i, r in enumerate(rows):
        outcome = _fraction(r.get(key))
        if outcome is not None and outcome[1] > 0:
            low, high = statistics.wilson_interval(*outcome)
            out[i] = (100.0 * outcome[0] / outcome[1], 100.0 * low, 100.0 * high)
    return out


def plot_dagger(path: pathlib.Path, doc: Dict[str, Any], bc: Sequence[BcPoint]) -> None:
    """dagger.png: see the module's docstring."""
    rows = sorted(doc["rounds"], key=lambda r: r["round"])
    x = np.array([float(r["teacher_labelled_samples"]) for r in rows])
    fig, ax = plt.subplots(figsize=DAGGER_FIGURES[path.name], dpi=DPI)
    protocol = next((r["validation"].get("protocol") for r in rows
                     if isinstance(r.get("validation"), dict)), None)
    series = {"validation": (f"validation ({protocol})" if protocol else "validation",
                             "tab:blue", "o"),
              "grid36": ("grid36", "tab:orange", "s")}
    rates = {}
    for key, (label, color, marker) in series.items():
        y = rates[key] = _rates(rows, key)
        ok = ~np.isnan(y[:, 0])
        if not ok.any():
            continue
        ax.errorbar(x[ok], y[ok, 0], yerr=[y[ok, 0] - y[ok, 1], y[ok, 2] - y[ok, 0]],
                    color=color, marker=marker, ms=6, lw=1.5, capsize=3, elinewidth=0.8,
                    label=f"DAgger, {label}")
    # the round and its β above each round's bars
    top = np.fmax(rates["validation"][:, 2], rates["grid36"][:, 2])
    for xi, ti, r in zip(x, top, rows):
        ax.annotate(f"r{r['round']}  β={float(r['beta']):.2g}", (xi, 0 if np.isnan(ti) else ti),
                    textcoords="offset points", xytext=(0, 5), ha="center", fontsize=8,
                    color="0.2", bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "0.7",
                                       "lw": 0.5, "alpha": 0.9})
    chosen = [i for i, r in enumerate(rows) if r["round"] == doc.get("chosen_round")]
    for i in chosen:
        for key in series:
            if not np.isnan(rates[key][i, 0]):
                ax.plot(x[i], rates[key][i, 0], "o", ms=16, mfc="none", mec="tab:green", mew=2)
        ax.plot([], [], "o", ms=10, mfc="none", mec="tab:green", mew=2,
                label=f"chosen: round {rows[i]['round']} (by {doc.get('chosen_by', '?')})")
    for k, p in enumerate(bc):
        rate = 100.0 * p.successes / p.episodes
        ax.plot(p.samples, rate, "*", ms=14, color="tab:purple", mec="k", mew=0.5,
                label="BC (grid36)" if k == 0 else None)
        ax.annotate(p.name, (p.samples, rate), textcoords="offset points", xytext=(6, -12),
                    fontsize=8, color="tab:purple")
    every_x = np.concatenate([x, [p.samples for p in bc]])
    if every_x.min() > 0 and every_x.max() / every_x.min() > 20:
        ax.set_xscale("log")
    ax.set_ylim(-5, 115)
    ax.set_xlabel("teacher-labelled samples (aggregated data of the round)")
    ax.set_ylabel("success [%] (bars: 95 % Wilson)")
    ax.set_title(f"DAgger on {doc.get('env_id', '?')} with {doc.get('teacher', '?')}, "
                 f"β schedule {doc.get('beta_schedule', '?')}")
    ax.grid(True, lw=0.3)
    ax.legend(loc="best", fontsize=8, framealpha=0.9)
    fig.tight_layout()
    save(fig, path)


def _cell(r: Dict[str, Any], key: str) -> str:
    value = r.get(key)
    outcome = _fraction(value)
    if outcome is not None:
        return f"{outcome[0]}/{outcome[1]}"
    if isinstance(value, float):
        return f"{value:.4g}" if math.isfinite(value) else "–"
    return "–" if value is None else str(value)


def render(run_dir: pathlib.Path, results: Dict[str, Any]) -> List[pathlib.Path]:
    """dagger.png, executions.gif (when results.json has grid36's
    trajectories: `demogym experiment` runs) and index.md of a DAgger run;
    returns the paths."""
    doc = dagger_document(results)
    names = [str(n) for n in doc.get("bc_experiments", [])]
    bc, missing = bc_points(run_dir, names)
    path = run_dir / "dagger.png"
    plot_dagger(path, doc, bc)
    title = doc.get("experiment") or f"DAgger: {doc.get('env_id', '?')}"
    inputs = ", ".join(map(str, doc.get("inputs") or [])) or "the whole observation"
    hidden = ",".join(map(str, doc.get("hidden") or [])) or "?"
    header = [f"# {title}", "",
              f"{doc.get('teacher', '?')} labels every visited state; β schedule "
              f"{doc.get('beta_schedule', '?')}, inputs {inputs}, hidden {hidden}, target "
              f"{doc.get('target', '?')}. Chosen: round "
              f"{doc.get('chosen_round', '?')} (by {doc.get('chosen_by', '?')}).", "",
              "| " + " | ".join(ROUND_COLUMNS) + " |", "|" + " --- |" * len(ROUND_COLUMNS)]
    header += ["| " + " | ".join(_cell(r, c) for c in ROUND_COLUMNS) + " |"
               for r in sorted(doc["rounds"], key=lambda r: r["round"])]
    header.append("")
    if bc:
        header.append("BC beside the rounds: " + ", ".join(
            f"{p.name} ({p.samples} samples, grid36 {p.successes}/{p.episodes})" for p in bc) +
            ".")
    if missing:
        header.append("BC runs missing (no ../NAME/results.json with a grid36 outcome): " +
                      ", ".join(missing) + ".")
    header.append("")
    videos: List[pathlib.Path] = []
    dt = results.get("env", {}).get("dt")
    if dt and video.supported(str(results.get("env_id"))):
        try:
            videos = video.write(run_dir, str(results["env_id"]), grid36_executions(results),
                                 float(dt))
        except ReportError:
            videos = []  # a `demogym dagger` run: no grid36 trajectories
    captions = {path.name: CAPTION, video.VIDEO: video.CAPTION}
    return [path, *videos, write_index(run_dir, header, [path, *videos[:1]], captions)]
