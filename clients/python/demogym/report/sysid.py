"""Pictures of an identification run (`demogym experiment sysid-...`):
results.json has "kind": "sysid", predictions.json the measured and
predicted series. Pictures as seeds 000 and 002 show them: predicted vs
measured with the estimation/validation split marked (seed 002 figs. 3-6,
seed 000 figs. 11, 13, 15, 16), the k-step error against k, and the
correlation tests with their +-1.96/sqrt(N) bands (seed 002 figs. 7-10).
"""
from __future__ import annotations

import json
import pathlib
from typing import Any, Dict, List, Optional, Sequence

import matplotlib.pyplot as plt
import numpy as np

from demogym.report.common import DPI, save, write_index

SYSID_SIZES = {  # kind: (width, height) in inches
    "predictions": (12, 3.2),  # height per output
    "kstep": (7, 3.5),         # height per output
    "correlation": (15, 2.8),  # height per output
}
CORRELATION_TITLES = {
    "ee": "φ_εε(τ)", "ue": "φ_uε(τ)", "u2e": "φ_u²'ε(τ)", "u2e2": "φ_u²'ε²(τ)",
    "e_eu": "φ_ε(εu)(τ)",
}


def sysid_figure_names(results: Dict[str, Any]) -> List[str]:
    """The PNGs render_sysid writes for these results, in index order."""
    keys = [m["key"] for m in results["models"]]
    return ([f"predictions_{k}.png" for k in keys] + ["kstep.png"] +
            [f"correlation_{k}.png" for k in keys])


def _series(values: Sequence[Optional[float]]) -> np.ndarray:
    return np.array([np.nan if v is None else v for v in values], dtype=float)


def model_outputs(model: Dict[str, Any], outputs: List[str]) -> List[str]:
    """The outputs a model predicts: its own list (a SISO model of an
    experiment with several) or, without one, all of the experiment's."""
    return list(model.get("outputs", outputs))


def plot_sysid_predictions(path: pathlib.Path, pred: Dict[str, Any], model: Dict[str, Any]) -> None:
    """Measured vs 1-step (and k-step) predictions of one model, split marked."""
    outputs = model_outputs(model, pred["outputs"])
    dt = float(pred["dt"])
    w, h = SYSID_SIZES["predictions"]
    fig, axes = plt.subplots(2 * len(outputs), 1, figsize=(w, h * len(outputs)), dpi=DPI,
                             sharex=True, squeeze=False,
                             gridspec_kw={"height_ratios": [3, 1] * len(outputs)})
    series = pred["models"][model["key"]]
    split_t = pred["split"] * dt
    recurrent = model["structure"] == "oe"
    for i, name in enumerate(outputs):
        measured = _series(pred["measured"][pred["outputs"].index(name)])
        one = _series(series["one_step"][i])
        t = np.arange(len(measured)) * dt
        ax, err = axes[2 * i, 0], axes[2 * i + 1, 0]
        ax.plot(t, measured, lw=0.8, color="tab:blue", label="measured")
        ax.plot(t, one, lw=0.6, color="tab:green",
                label="simulation (recurrent)" if recurrent else "1-step prediction")
        err.plot(t, measured - one, lw=0.5, color="tab:green")
        if not recurrent:
            kst = _series(series["k_step"][i])
            ax.plot(t, kst, lw=0.6, color="tab:orange", alpha=0.8,
                    label=f"{series['k']}-step prediction")
            err.plot(t, measured - kst, lw=0.5, color="tab:orange", alpha=0.8)
        for a in (ax, err):
            a.axvline(split_t, color="tab:red", lw=1.2)
        ax.text(split_t, 1.0, " validation →", color="tab:red", va="top",
                transform=ax.get_xaxis_transform())
        ax.text(split_t, 1.0, "← estimation ", color="tab:red", va="top", ha="right",
                transform=ax.get_xaxis_transform())
        ax.set_ylabel(name)
        err.set_ylabel("error")
        ax.legend(loc="lower left", fontsize=7)
    axes[0, 0].set_title(f"{model['label']} ({model['model']}): predicted vs measured")
    axes[-1, 0].set_xlabel("time [s] (records side by side)")
    fig.tight_layout()
    save(fig, path)


def plot_sysid_kstep(path: pathlib.Path, results: Dict[str, Any]) -> None:
    """Validation RMSE of the k-step-ahead prediction against k, per output."""
    outputs: List[str] = results["data"]["outputs"]
    w, h = SYSID_SIZES["kstep"]
    fig, axes = plt.subplots(len(outputs), 1, figsize=(w, h * len(outputs)), dpi=DPI,
                             squeeze=False)
    for i, name in enumerate(outputs):
        ax = axes[i, 0]
        for m in results["models"]:
            own = model_outputs(m, outputs)
            if name not in own:
                continue
            j = own.index(name)
            ks = m["k_curve"]["k"]
            rmse = [np.nan if r[j] is None else r[j] for r in m["k_curve"]["rmse"]]
            style = "--" if m["structure"] == "oe" else "-"
            ax.semilogy(ks, rmse, style, marker="o", ms=3, label=m["label"])
        ax.set_ylabel(f"RMSE of {name}")
        ax.grid(True, which="both", lw=0.3)
        ax.legend(fontsize=7)
    axes[0, 0].set_title("k-step-ahead prediction error on the validation data")
    axes[-1, 0].set_xlabel("prediction horizon k [samples]")
    fig.tight_layout()
    save(fig, path)


def plot_sysid_correlation(path: pathlib.Path, model: Dict[str, Any]) -> None:
    """The five correlation tests of the validation residuals, ±1.96/√N bands."""
    outputs = model["correlation"]["outputs"]
    names = list(CORRELATION_TITLES)
    w, h = SYSID_SIZES["correlation"]
    fig, axes = plt.subplots(len(outputs), len(names), figsize=(w, h * len(outputs)), dpi=DPI,
                             squeeze=False)
    for i, out in enumerate(outputs):
        for j, name in enumerate(names):
            ax = axes[i, j]
            tests = [t for t in out.get("tests", []) if t["name"] == name]
            for t in tests:
                ax.plot(t["lags"], t["values"], marker=".", ms=3, lw=0.8,
                        color="tab:blue" if t["pass"] else "tab:red")
                band = t["band"]
            if tests:
                ax.axhline(band, color="k", ls="--", lw=0.7)
                ax.axhline(-band, color="k", ls="--", lw=0.7)
                ax.axhline(0, color="k", lw=0.3)
                verdict = "pass" if out["verdicts"][name] else "FAIL"
            else:
                verdict = "not computed"
            ax.set_ylim(-1, 1)
            ax.set_title(f"{out['output']}: {CORRELATION_TITLES[name]} — {verdict}", fontsize=9)
            ax.set_xlabel("lag τ")
    fig.suptitle(f"{model['label']}: correlation tests of the validation residuals "
                 "(dashed: ±1.96/√N)")
    fig.tight_layout()
    save(fig, path)


def render(run_dir: pathlib.Path, results: Dict[str, Any]) -> List[pathlib.Path]:
    """Pictures and index.md of an identification run; returns the paths."""
    pred = json.loads((run_dir / results["files"]["predictions"]).read_text())
    paths: List[pathlib.Path] = []
    for m in results["models"]:
        paths.append(run_dir / f"predictions_{m['key']}.png")
        plot_sysid_predictions(paths[-1], pred, m)
    paths.append(run_dir / "kstep.png")
    plot_sysid_kstep(paths[-1], results)
    for m in results["models"]:
        paths.append(run_dir / f"correlation_{m['key']}.png")
        plot_sysid_correlation(paths[-1], m)
    data = results["data"]
    header = [f"# {results['experiment']} ({results['source']})", "",
              results["summary"], "",
              f"{data['teacher']} on {results['env_id']}: {data['samples']} samples at "
              f"{data['dt']} s, {data['estimation_samples']} estimate, "
              f"{data['validation_samples']} validate; {results['seconds']:.1f} s.", "",
              f"| model | quantity | {results['source']} | ours |", "| --- | --- | --- | --- |"]
    header += [f"| {r['model']} | {r['quantity']} | {r['seed']} | {r['ours']} |"
               for r in results["rows"]]
    header.append("")
    return paths + [write_index(run_dir, header, paths, {p.name: caption(p) for p in paths})]


def caption(path: pathlib.Path) -> str:
    stem = path.stem
    if stem.startswith("predictions_"):
        return f"{stem[12:]}: predicted vs measured (red line: estimation | validation)"
    if stem.startswith("correlation_"):
        return f"{stem[12:]}: correlation tests with the 95 % bands"
    return "k-step-ahead validation error against k"
