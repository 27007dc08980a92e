"""The pictures of a seed sweep (`demogym experiment NAME --seeds K --out
DIR`, docs/design.md §8 "Reporting success"): DIR/summary.json and one run
per seed in DIR/seed_<s>/.

Every seed's run is drawn as a run of its own (its pictures and index.md in
seed_<s>/); sweep.png has one panel per protocol: the success rate of every
seed (a dot), the median and the interquartile mean of the per-seed
successes as lines, and the pooled rate with its Wilson 95 % interval as a
band; DIR/index.md has the per-seed table linking every seed's page, the
summary lines and the sweep picture.
"""
from __future__ import annotations

import json
import pathlib
from typing import Any, Callable, Dict, List, Mapping, Sequence

import numpy as np

from demogym.report.common import DPI, ReportError, plt, save

SWEEP = "sweep.png"
SUMMARY = "summary.json"
CAPTION = ("success per seed (dots) with the median and IQM of the per-seed successes, and the "
           "pooled rate with its Wilson 95 % interval (band)")


def is_sweep(run_dir: pathlib.Path) -> bool:
    return (run_dir / SUMMARY).is_file() and not (run_dir / "results.json").exists()


def read_summary(run_dir: pathlib.Path) -> Dict[str, Any]:
    path = run_dir / SUMMARY
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError) as e:
        raise ReportError(f"{path} is not readable JSON: {e}") from e
    for key in ("runs", "summary", "protocols"):
        if key not in doc:
            raise ReportError(f"{path} has no {key!r}: it is not what `demogym experiment NAME "
                              "--seeds K --out DIR` writes")
    return doc


def seed_dir(run_dir: pathlib.Path, run: Mapping[str, Any]) -> pathlib.Path:
    """The run's folder inside run_dir (summary.json's "out" may name where
    the sweep first ran)."""
    return run_dir / f"seed_{run['seed']}"


def plot_sweep(path: pathlib.Path, doc: Mapping[str, Any]) -> None:
    protocols: Sequence[str] = doc["protocols"]
    seeds = [int(r["seed"]) for r in doc["runs"]]
    fig, axes = plt.subplots(1, len(protocols), figsize=(4.5 * len(protocols), 4), dpi=DPI,
                             squeeze=False)
    for ax, protocol in zip(axes[0], protocols):
        s = doc["summary"][protocol]
        successes = np.asarray(s["successes"], dtype=float)
        episodes = np.asarray(s["episodes"], dtype=float)
        rate = 100.0 * successes / episodes
        n = float(np.median(episodes))  # every seed runs the same protocol
        low, high = (100.0 * v for v in s["wilson95"])
        k, total = (int(v) for v in str(s["pooled"]).split("/"))
        x = np.arange(len(seeds))
        ax.axhspan(low, high, color="tab:blue", alpha=0.15,
                   label=f"pooled {k}/{total}, Wilson 95 % [{low / 100:.2f}, {high / 100:.2f}]")
        ax.axhline(100.0 * k / total, color="tab:blue", lw=1)
        ax.axhline(100.0 * s["median"] / n, color="k", ls="-", lw=1.5,
                   label=f"median {s['median']:g}/{n:g}")
        ax.axhline(100.0 * s["iqm"] / n, color="tab:orange", ls="--", lw=1.5,
                   label=f"IQM {s['iqm']:.2f}/{n:g}")
        ax.plot(x, rate, "o", color="tab:green", ms=8, zorder=3, label="one seed")
        ax.set_xticks(x, [str(v) for v in seeds], rotation=45 if len(seeds) > 6 else 0)
        ax.set_xlabel("seed (collection and training)")
        ax.set_ylabel("success [%]")
        ax.set_ylim(-5, 105)
        ax.set_title(protocol)
        ax.legend(fontsize=8, loc="lower left")
    fig.suptitle(f"{doc.get('experiment', '?')} over {len(seeds)} seeds")
    fig.tight_layout()
    save(fig, path)


def _row_cell(row: Mapping[str, Any], key: str, fmt: str) -> str:
    value = row.get(key)
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return format(value, fmt)
    return "–" if value is None else str(value)


def index_lines(doc: Mapping[str, Any], pages: Mapping[int, str]) -> List[str]:
    protocols = list(doc["protocols"])
    columns = ["seed", *protocols, "final MSE", "seconds", "pictures"]
    lines = [f"# Seed sweep: {doc.get('experiment', '?')}", "",
             f"The whole pipeline run {len(doc['runs'])} times, the collection and training "
             "seeds varied, the evaluation seeds fixed."]
    if doc.get("target_result"):
        lines[-1] += f" Target: {doc['target_result']}."
    lines += ["", "| " + " | ".join(columns) + " |", "|" + " --- |" * len(columns)]
    for r in doc["runs"]:
        row = r.get("row", {})
        seed = int(r["seed"])
        page = f"[seed_{seed}]({pages[seed]})" if seed in pages else "not drawn"
        cells = [str(seed), *(str(row.get(p, "–")) for p in protocols),
                 _row_cell(row, "final_mse", ".4g"), _row_cell(r, "seconds", ".1f"), page]
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    for p in protocols:
        s = doc["summary"][p]
        lines.append(f"- {p}: median {s['median']:g} [{s['min']:g}–{s['max']:g}], IQM "
                     f"{s['iqm']:.2f}, pooled {s['pooled']}, Wilson 95 % "
                     f"[{s['wilson95'][0]:.3f}, {s['wilson95'][1]:.3f}]")
    lines += ["", f"## {CAPTION}", "", f"![{CAPTION}]({SWEEP})", ""]
    return lines


def render(run_dir: pathlib.Path,
           render_run: Callable[[pathlib.Path], List[pathlib.Path]]) -> List[pathlib.Path]:
    """Every seed's pictures (render_run on seed_<s>/), sweep.png and
    index.md; returns the paths. A seed folder missing or not drawable is
    named in index.md ("not drawn") and its error is raised after the rest
    is written."""
    doc = read_summary(run_dir)
    paths: List[pathlib.Path] = []
    pages: Dict[int, str] = {}
    failures: List[str] = []
    for r in doc["runs"]:
        folder = seed_dir(run_dir, r)
        try:
            drawn = render_run(folder)
        except (ReportError, OSError) as e:
            failures.append(f"{folder.name}: {e}")
            continue
        paths += drawn
        pages[int(r["seed"])] = f"{folder.name}/index.md"
    sweep = run_dir / SWEEP
    plot_sweep(sweep, doc)
    index = run_dir / "index.md"
    index.write_text("\n".join(index_lines(doc, pages)))
    if failures:
        raise ReportError("the sweep's pictures are written, but not every seed's: " +
                          "; ".join(failures))
    return [*paths, sweep, index]
