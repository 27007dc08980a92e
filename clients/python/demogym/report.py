#!/usr/bin/python3
"""Pictures of a cart-pole imitation run, as seed 001 shows them (figs 5.5-5.10).

    /usr/bin/python3 -m demogym.report RUN_DIR [--endpoint tcp://HOST:PORT]

RUN_DIR is what `demogym experiment NAME --out RUN_DIR` writes (dataset/,
policy.json, results.json). Renders, as PNG (matplotlib, Agg):

- io_maps.png: the teacher's and the network's input-output maps over
  (theta, theta_dot) at x = x_dot = 0, demonstration trajectories on top
  (fig. 5.7/5.8). The teacher's map comes from the server itself: one vector
  env made with label_with_teacher, reset at every grid point.
- execution_phase.png: the grid36 executions of the network in the phase plane,
  green when the episode succeeded, red otherwise (fig. 5.9).
- success_polar.png: success by initial angle on a polar chart.
- training_mse.png: the training MSE per epoch with the goal.
- forces.png: demonstrated vs approximated actuator force (fig. 5.5).
- index.md: the results row and links to the pictures.

Identification runs (`demogym experiment sysid-...`, results.json "kind":
"sysid") get predictions_<model>.png, kstep.png and correlation_<model>.png
instead (render_sysid below).
"""
from __future__ import annotations

import argparse
import json
import math
import pathlib
import sys
from typing import Any, Dict, List, Optional, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from demogym._proto import pb  # noqa: E402
from demogym.client import Client  # noqa: E402
from demogym.datasets import load_dataset  # noqa: E402
from demogym.policies import MlpPolicy, evaluate_remote  # noqa: E402

DPI = 100
FIGURES = {  # name: (width, height) in inches; PNGs are DPI times that in pixels
    "io_maps.png": (12, 5),
    "execution_phase.png": (7, 5),
    "success_polar.png": (5, 5),
    "training_mse.png": (7, 4),
    "forces.png": (10, 4),
}
THETA_DOT_RANGE = 8.0  # rad/s shown in the maps


def wrap(theta: np.ndarray) -> np.ndarray:
    return np.mod(theta, 2 * math.pi)


def phase_line(theta: np.ndarray, theta_dot: np.ndarray):
    """(wrapped theta, theta_dot) with NaN breaks where the angle wraps, so a
    line does not cross the whole plot."""
    x = wrap(theta).astype(float)
    y = np.asarray(theta_dot, dtype=float).copy()
    jumps = np.nonzero(np.abs(np.diff(x)) > math.pi)[0] + 1
    return np.insert(x, jumps, np.nan), np.insert(y, jumps, np.nan)


def teacher_map(client: Client, env_id: str, teacher: str, thetas: np.ndarray,
                theta_dots: np.ndarray) -> np.ndarray:
    """The teacher's force at [0, 0, theta, theta_dot] for the whole grid, from
    the server (Make{label_with_teacher}, Reset at each grid point, no noise)."""
    states = [(t, w) for w in theta_dots for t in thetas]
    forces: List[float] = []
    chunk = 2048  # within the server's default --max-batch
    for first in range(0, len(states), chunk):
        part = states[first:first + chunk]
        make = pb.Make(env_id=env_id, num_envs=len(part), seed=0, label_with_teacher=teacher)
        handle = client.call("make", make).handle
        try:
            reset = pb.Reset(handle=handle)
            for theta, theta_dot in part:
                reset.initial_states.add().values.extend(
                    [0.0, 0.0, float(theta), float(theta_dot)])
            reply = client.call("reset", reset)
            forces += [info.teacher_action[0] for info in reply.infos]
        finally:
            client.call("close", pb.Close(handle=handle))
    forces = np.array(forces)
    return forces.reshape(len(theta_dots), len(thetas))


def network_map(policy: MlpPolicy, thetas: np.ndarray, theta_dots: np.ndarray) -> np.ndarray:
    tt, ww = np.meshgrid(thetas, theta_dots)
    obs = np.stack([np.zeros(tt.size), np.zeros(tt.size), tt.ravel(), ww.ravel()], axis=1)
    return np.asarray(policy.act(obs))[:, 0].reshape(tt.shape)


def plot_maps(path: pathlib.Path, thetas: np.ndarray, theta_dots: np.ndarray,
              teacher: np.ndarray, network: np.ndarray, demos: Sequence[np.ndarray],
              force_limit: float) -> None:
    fig, axes = plt.subplots(1, 2, figsize=FIGURES[path.name], dpi=DPI, sharey=True)
    for ax, values, title in ((axes[0], teacher, "teacher"), (axes[1], network, "network")):
        mesh = ax.pcolormesh(thetas, theta_dots, np.clip(values, -force_limit, force_limit),
                             cmap="coolwarm", vmin=-force_limit, vmax=force_limit, shading="auto")
        for obs in demos:
            ax.plot(wrap(obs[:, 2]), obs[:, 3], ".", ms=0.6, color="k", alpha=0.4)
        ax.set_xlim(0, 2 * math.pi)
        ax.set_ylim(-THETA_DOT_RANGE, THETA_DOT_RANGE)
        ax.set_xlabel("pendulum angle θ [rad]")
        ax.set_title(f"input-output map of the {title} (x = ẋ = 0)")
    axes[0].set_ylabel("angular velocity θ̇ [rad/s]")
    fig.colorbar(mesh, ax=axes, label="force F [N]")
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def plot_execution(path: pathlib.Path, episodes: List[Dict[str, Any]]) -> None:
    fig, ax = plt.subplots(figsize=FIGURES[path.name], dpi=DPI)
    for e in episodes:
        states = e["trajectory"].states
        ax.plot(*phase_line(states[:, 2], states[:, 3]), lw=0.5,
                color="tab:green" if e["success"] else "tab:red", alpha=0.7)
    ax.set_xlim(0, 2 * math.pi)
    ax.set_xlabel("pendulum angle θ [rad]")
    ax.set_ylabel("angular velocity θ̇ [rad/s]")
    ok = sum(e["success"] for e in episodes)
    ax.set_title(f"execution from the 36 grid starts: {ok}/{len(episodes)} successful (green)")
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def plot_polar(path: pathlib.Path, episodes: List[Dict[str, Any]]) -> None:
    fig = plt.figure(figsize=FIGURES[path.name], dpi=DPI)
    ax = fig.add_subplot(projection="polar")
    ax.set_theta_zero_location("N")  # theta = 0 is upright
    ax.set_theta_direction(-1)
    for e in episodes:
        theta0 = e["initial_state"][2]
        ax.bar(theta0, 1.0, width=math.radians(9), bottom=0.2,
               color="tab:green" if e["success"] else "tab:red")
    ax.set_yticks([])
    ax.set_title("success by initial angle θ0 (green: success)")
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def plot_training(path: pathlib.Path, mse: Sequence[float], goal: Optional[float]) -> None:
    fig, ax = plt.subplots(figsize=FIGURES[path.name], dpi=DPI)
    ax.semilogy(np.arange(len(mse)), mse, label="training MSE")
    if goal:
        ax.axhline(goal, color="k", ls="--", lw=0.8, label=f"goal {goal:g} N²")
    ax.set_xlabel("epoch")
    ax.set_ylabel("MSE [N²]")
    ax.set_title("Levenberg–Marquardt training")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def plot_forces(path: pathlib.Path, obs: np.ndarray, applied: np.ndarray, policy: MlpPolicy,
                dt: float) -> None:
    approx = np.asarray(policy.act(obs[:-1]))[:, 0]
    t = np.arange(len(applied)) * dt
    fig, ax = plt.subplots(figsize=FIGURES[path.name], dpi=DPI)
    ax.plot(t, applied[:, 0], lw=0.7, label="demonstrated (applied) force")
    ax.plot(t, approx, lw=0.7, label="network")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("force F [N]")
    ax.set_title("actuator force of demonstration 1 and its network approximation")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def render(run_dir: pathlib.Path, endpoint: Optional[str] = None) -> List[pathlib.Path]:
    """Renders every picture of RUN_DIR and its index.md; returns the paths."""
    results = json.loads((run_dir / "results.json").read_text())
    if results.get("kind") == "sysid":  # `demogym experiment sysid-...` (issue 8)
        return render_sysid(run_dir, results)
    dataset = load_dataset(run_dir / "dataset")
    policy = MlpPolicy.load(run_dir / "policy.json").bind(dataset.observation_names)
    provenance = dataset.metadata.get("demogym", {})
    env_id = results["env_id"]
    teacher = provenance.get("teacher") or results["row"]["teacher"]
    noise = float(provenance.get("env_options", {}).get("sensor_noise_deg", 0.0))
    force_limit = float(dataset.action_space.high[0])
    dt = float(provenance.get("dt", 0.01))

    thetas = np.linspace(0, 2 * math.pi, 121)
    theta_dots = np.linspace(-THETA_DOT_RANGE, THETA_DOT_RANGE, 81)
    with Client(endpoint) as client:
        teacher_values = teacher_map(client, env_id, teacher, thetas, theta_dots)
        endpoint_used = client.endpoint
        execution = evaluate_remote(policy, env_id, protocol="grid36", sensor_noise_deg=noise,
                                    endpoint=endpoint_used, return_trajectories=True)
    paths = [run_dir / name for name in FIGURES]
    demos = [e.observations for e in dataset.episodes]
    plot_maps(paths[0], thetas, theta_dots, teacher_values,
              network_map(policy, thetas, theta_dots), demos, force_limit)
    plot_execution(paths[1], execution["per_episode"])
    plot_polar(paths[2], execution["per_episode"])
    plot_training(paths[3], results["training"]["mse_history"], provenance.get("env_options", {})
                  .get("actuator_noise_power"))
    first = dataset.episodes[0]
    plot_forces(paths[4], first.observations, first.actions, policy, dt)

    # index.md: the results row, then the pictures
    row = results["row"]
    columns = ["experiment", "teacher", "demos", "sensor_noise_deg", "actuator_noise_power",
               "seed_result", "grid36", "random:100,7", "final_mse", "train_seconds"]
    lines = [f"# {results['experiment']}", "",
             "| " + " | ".join(columns) + " |", "|" + " --- |" * len(columns),
             "| " + " | ".join(str(row.get(c, "–")) for c in columns) + " |", ""]
    captions = {
        "io_maps.png": "Input–output maps of the teacher and the network, demonstrations on top "
                       "(seed 001 fig. 5.7/5.8)",
        "execution_phase.png": "Execution trajectories in the phase plane, by success (fig. 5.9)",
        "success_polar.png": "Success by initial angle",
        "training_mse.png": "Training MSE per epoch",
        "forces.png": "Demonstrated vs approximated actuator force (fig. 5.5)",
    }
    for p in paths:
        lines += [f"## {captions[p.name]}", "", f"![{captions[p.name]}]({p.name})", ""]
    (run_dir / "index.md").write_text("\n".join(lines))
    return paths + [run_dir / "index.md"]


# ---------------------------------------------------------------------------
# Identification runs (issue 8; `demogym experiment sysid-...`): results.json
# has "kind": "sysid", predictions.json the measured and predicted series.
# Pictures as seeds 000 and 002 show them: predicted vs measured with the
# estimation/validation split marked (seed 002 figs. 3-6, seed 000 figs. 11,
# 13, 15, 16), the k-step error against k, and the correlation tests with
# their +-1.96/sqrt(N) bands (seed 002 figs. 7-10).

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


def plot_sysid_predictions(path: pathlib.Path, pred: Dict[str, Any], model: Dict[str, Any]) -> None:
    """Measured vs 1-step (and k-step) predictions of one model, split marked."""
    outputs: List[str] = pred["outputs"]
    dt = float(pred["dt"])
    w, h = SYSID_SIZES["predictions"]
    fig, axes = plt.subplots(2 * len(outputs), 1, figsize=(w, h * len(outputs)), dpi=DPI,
                             sharex=True, squeeze=False,
                             gridspec_kw={"height_ratios": [3, 1] * len(outputs)})
    series = pred["models"][model["key"]]
    split_t = pred["split"] * dt
    recurrent = model["structure"] == "oe"
    for i, name in enumerate(outputs):
        measured = _series(pred["measured"][i])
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
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def plot_sysid_kstep(path: pathlib.Path, results: Dict[str, Any]) -> None:
    """Validation RMSE of the k-step-ahead prediction against k, per output."""
    outputs: List[str] = results["data"]["outputs"]
    w, h = SYSID_SIZES["kstep"]
    fig, axes = plt.subplots(len(outputs), 1, figsize=(w, h * len(outputs)), dpi=DPI,
                             squeeze=False)
    for i, name in enumerate(outputs):
        ax = axes[i, 0]
        for m in results["models"]:
            ks = m["k_curve"]["k"]
            rmse = [np.nan if r[i] is None else r[i] for r in m["k_curve"]["rmse"]]
            style = "--" if m["structure"] == "oe" else "-"
            ax.semilogy(ks, rmse, style, marker="o", ms=3, label=m["label"])
        ax.set_ylabel(f"RMSE of {name}")
        ax.grid(True, which="both", lw=0.3)
        ax.legend(fontsize=7)
    axes[0, 0].set_title("k-step-ahead prediction error on the validation data")
    axes[-1, 0].set_xlabel("prediction horizon k [samples]")
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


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
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def render_sysid(run_dir: pathlib.Path, results: Dict[str, Any]) -> List[pathlib.Path]:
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
    lines = [f"# {results['experiment']} ({results['source']})", "",
             results["summary"], "",
             f"{data['teacher']} on {results['env_id']}: {data['samples']} samples at "
             f"{data['dt']} s, {data['estimation_samples']} estimate, "
             f"{data['validation_samples']} validate; {results['seconds']:.1f} s.", "",
             f"| model | quantity | {results['source']} | ours |", "| --- | --- | --- | --- |"]
    lines += [f"| {r['model']} | {r['quantity']} | {r['seed']} | {r['ours']} |"
              for r in results["rows"]]
    lines.append("")
    for p in paths:
        stem = p.stem
        if stem.startswith("predictions_"):
            caption = f"{stem[12:]}: predicted vs measured (red line: estimation | validation)"
        elif stem.startswith("correlation_"):
            caption = f"{stem[12:]}: correlation tests with the 95 % bands"
        else:
            caption = "k-step-ahead validation error against k"
        lines += [f"## {caption}", "", f"![{caption}]({p.name})", ""]
    (run_dir / "index.md").write_text("\n".join(lines))
    return paths + [run_dir / "index.md"]


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="python3 -m demogym.report", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run_dir", type=pathlib.Path, help="what demogym experiment --out wrote")
    parser.add_argument("--endpoint", default=None, help="server (default: an embedded one)")
    args = parser.parse_args(argv)
    if not (args.run_dir / "results.json").exists():
        print(f"demogym.report: {args.run_dir} has no results.json; run "
              "`demogym experiment NAME --out DIR` first", file=sys.stderr)
        return 2
    for path in render(args.run_dir, args.endpoint):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
