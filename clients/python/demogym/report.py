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

MuscleArmReach-v0 has its own set (the cart-pole maps and polar plot assume
a pendulum angle): see the "Muscle arm" block below. RUN_DIR may also be a
dataset directory (`demogym collect MuscleArmReach-v0 --teacher muscle-mlprs
--episodes 1 --out DIR`): then the report draws the PWM signature of its
first episode (pwm_signature.png: u, p1, p2 and theta against time).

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
from typing import Any, Dict, List, Optional, Sequence, Tuple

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


def plot_training(path: pathlib.Path, mse: Sequence[float], goal: Optional[float],
                  unit: str = "N²", size: Optional[Tuple[float, float]] = None) -> None:
    """Training MSE per epoch with the goal; `unit` of the MSE, `size` in inches
    (default: FIGURES')."""
    fig, ax = plt.subplots(figsize=size or FIGURES[path.name], dpi=DPI)
    ax.semilogy(np.arange(len(mse)), mse, label="training MSE")
    if goal:
        ax.axhline(goal, color="k", ls="--", lw=0.8, label=f"goal {goal:g} {unit}")
    ax.set_xlabel("epoch")
    ax.set_ylabel(f"MSE [{unit}]")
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
    if results.get("env_id") in MUSCLE_ENVS:
        return render_muscle(run_dir, results, endpoint)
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


# ---------------------------------------------------------------- Muscle arm (issue 7)
# MuscleArmReach-v0: state [theta, theta_dot, p1, p2, theta_ref] (rad, rad/s,
# bar gauge, bar gauge, rad), one PWM input u in [-1, 1]. The cart-pole maps
# and the polar plot above assume a pendulum angle, so a muscle run gets its
# own pictures; a muscle dataset (no results.json) gets the PWM signature.

MUSCLE_ENVS = {"MuscleArmReach-v0"}
MUSCLE_FIGURES = {  # name: (width, height) in inches, as FIGURES
    "io_maps.png": (12, 5),
    "execution.png": (12, 5),
    "success_targets.png": (8, 4),
    "training_mse.png": (7, 4),
    "controls.png": (10, 4),
    "pwm_signature.png": (10, 8),
}
PWM_FIGURES = {"pwm_signature.png": (10, 8)}
MUSCLE_ERROR_RANGE_DEG = 60.0  # e = theta_ref - theta shown in the maps
MUSCLE_RATE_RANGE = 2.0  # rad/s shown in the maps


def _corr(a: np.ndarray, b: np.ndarray) -> float:
    a = np.asarray(a, dtype=float) - np.mean(a)
    b = np.asarray(b, dtype=float) - np.mean(b)
    den = math.sqrt(float(np.dot(a, a)) * float(np.dot(b, b)))
    return float(np.dot(a, b) / den) if den > 0 else float("nan")


def pwm_statistics(u: np.ndarray, obs: np.ndarray) -> Dict[str, float]:
    """How far theta follows u, seed 003's PWM signature in numbers: the
    correlation of theta with u at the same sample, the best correlation of
    theta with u k samples earlier and that k, and the correlation of theta
    with the pressure difference p1 - p2 (which the PWM integrates from u).
    u: (T,) applied inputs, obs: (T+1, 5); theta(t + 1) answers u(t)."""
    u = np.asarray(u, dtype=float).reshape(-1)
    theta, dp = obs[1:, 0], obs[1:, 2] - obs[1:, 3]
    lags = range(0, max(1, min(30, len(u) // 3)))
    by_lag = [_corr(theta[k:], u[:len(u) - k]) for k in lags]
    best = int(np.nanargmax(np.abs(by_lag))) if by_lag else 0
    return {"corr_theta_u": _corr(theta, u), "corr_theta_u_best": by_lag[best] if by_lag else 0,
            "best_lag_steps": float(best), "corr_theta_dp": _corr(theta, dp)}


def plot_pwm_signature(path: pathlib.Path, obs: np.ndarray, u: np.ndarray, dt: float,
                       title: str, show_target: bool = True) -> Dict[str, float]:
    """u, p1, p2 and theta (with theta_ref) of one run against time, stacked
    (seed 003 figs. 11/13: the output lags and does not follow the input in
    proportion). obs (T+1, 5) as the env's observation, u (T,) applied.
    show_target draws theta_ref (not for an open-loop excitation). Returns
    pwm_statistics, which the title quotes."""
    u = np.asarray(u, dtype=float).reshape(-1)
    t = np.arange(obs.shape[0]) * dt
    stats = pwm_statistics(u, obs)
    fig, axes = plt.subplots(3, 1, figsize=PWM_FIGURES[path.name], dpi=DPI, sharex=True)
    axes[0].step(t[:-1], u, where="post", lw=0.9, color="k")
    axes[0].set_ylim(-1.1, 1.1)
    axes[0].set_ylabel("u (PWM duty)")
    axes[0].set_title(f"{title}\ncorr(θ, u) = {stats['corr_theta_u']:.2f}, best over lags "
                      f"{stats['corr_theta_u_best']:.2f} at {stats['best_lag_steps'] * dt:.1f} s; "
                      f"corr(θ, p1 − p2) = {stats['corr_theta_dp']:.2f}", fontsize=10)
    axes[1].plot(t, obs[:, 2], lw=0.9, label="p1 (muscle 1, θ ↑)")
    axes[1].plot(t, obs[:, 3], lw=0.9, label="p2 (muscle 2, θ ↓)")
    axes[1].set_ylabel("pressure [bar gauge]")
    axes[1].legend(loc="upper right", fontsize=8)
    axes[2].plot(t, np.degrees(obs[:, 0]), lw=0.9, label="θ")
    if show_target:
        axes[2].plot(t, np.degrees(obs[:, 4]), lw=0.8, ls="--", color="gray", label="θ_ref")
    axes[2].set_ylabel("angle [deg]")
    axes[2].set_xlabel("time [s]")
    axes[2].legend(loc="upper right", fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return stats


def render_dataset(data_dir: pathlib.Path) -> List[pathlib.Path]:
    """A muscle dataset directory (demogym collect --out DIR): the PWM
    signature of its first episode and an index.md. Raises ValueError for a
    dataset of another env."""
    dataset = load_dataset(data_dir)
    provenance = dataset.metadata.get("demogym", {})
    env_id = provenance.get("env_id") or dataset.env_id
    if env_id not in MUSCLE_ENVS:
        raise ValueError(f"{data_dir}: a dataset of {env_id}; the report draws datasets of "
                         f"{', '.join(sorted(MUSCLE_ENVS))} only (experiments: results.json)")
    dt = float(provenance.get("dt", 0.1))
    first = dataset.episodes[0]
    teacher = provenance.get("teacher", "?")
    noise = provenance.get("env_options", {}).get("sensor_noise_deg", 0)
    path = data_dir / "pwm_signature.png"
    stats = plot_pwm_signature(path, first.observations, first.actions[:, 0], dt,
                               f"{env_id}, {teacher}, episode 0 (seed {first.seed}), "
                               f"sensor noise {noise}°", show_target=teacher != "muscle-mlprs")
    caption = "PWM signature: u, p1, p2 and θ against time (seed 003 figs. 11/13)"
    lines = [f"# {dataset.dataset_id}", "",
             f"{dataset.total_episodes} episode(s), {dataset.total_steps} steps, teacher "
             f"{teacher}; episode 0: corr(θ, u) = {stats['corr_theta_u']:.3f}, best over lags "
             f"{stats['corr_theta_u_best']:.3f} at {stats['best_lag_steps'] * dt:.1f} s, "
             f"corr(θ, p1 − p2) = {stats['corr_theta_dp']:.3f}.", "",
             f"## {caption}", "", f"![{caption}]({path.name})", ""]
    (data_dir / "index.md").write_text("\n".join(lines))
    return [path, data_dir / "index.md"]


def muscle_teacher_actions(client: Client, env_id: str, teacher: str,
                           states: np.ndarray) -> np.ndarray:
    """The teacher's action at each state right after a reset (its internal
    state fresh: muscle-pid's integral is 0), from the server, no noise."""
    out: List[float] = []
    chunk = 2048  # within the server's default --max-batch
    for first in range(0, len(states), chunk):
        part = states[first:first + chunk]
        make = pb.Make(env_id=env_id, num_envs=len(part), seed=0, label_with_teacher=teacher)
        handle = client.call("make", make).handle
        try:
            reset = pb.Reset(handle=handle)
            for s in part:
                reset.initial_states.add().values.extend([float(x) for x in s])
            reply = client.call("reset", reset)
            out += [info.teacher_action[0] for info in reply.infos]
        finally:
            client.call("close", pb.Close(handle=handle))
    return np.array(out)


def _muscle_map_states(errors: np.ndarray, rates: np.ndarray, p0: float) -> np.ndarray:
    """States [theta, theta_dot, p0, p0, 0] with theta = -e (theta_ref = 0)."""
    ee, ww = np.meshgrid(errors, rates)
    n = ee.size
    return np.stack([-ee.ravel(), ww.ravel(), np.full(n, p0), np.full(n, p0), np.zeros(n)],
                    axis=1)


def plot_muscle_maps(path: pathlib.Path, errors: np.ndarray, rates: np.ndarray,
                     teacher: np.ndarray, network: np.ndarray, demos: Sequence[np.ndarray],
                     p0: float) -> None:
    fig, axes = plt.subplots(1, 2, figsize=MUSCLE_FIGURES[path.name], dpi=DPI, sharey=True)
    for ax, values, title in ((axes[0], teacher, "teacher (integral 0)"),
                              (axes[1], network, "network")):
        mesh = ax.pcolormesh(np.degrees(errors), rates, np.clip(values, -1, 1), cmap="coolwarm",
                             vmin=-1, vmax=1, shading="auto")
        ax.contour(np.degrees(errors), rates, values, levels=[0.0], colors="k", linewidths=0.8)
        for obs in demos:
            ax.plot(np.degrees(obs[:, 4] - obs[:, 0]), obs[:, 1], ".", ms=0.8, color="k",
                    alpha=0.4)
        ax.set_xlim(-MUSCLE_ERROR_RANGE_DEG, MUSCLE_ERROR_RANGE_DEG)
        ax.set_ylim(-MUSCLE_RATE_RANGE, MUSCLE_RATE_RANGE)
        ax.set_xlabel("error θ_ref − θ [deg]")
        ax.set_title(f"u of the {title}, θ_ref = 0, p1 = p2 = {p0:g} bar", fontsize=10)
    axes[0].set_ylabel("angular velocity θ̇ [rad/s]")
    fig.colorbar(mesh, ax=axes, label="u (PWM duty); black: u = 0")
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def plot_muscle_execution(path: pathlib.Path, episodes: List[Dict[str, Any]], dt: float,
                          window_s: float) -> None:
    fig, axes = plt.subplots(1, 2, figsize=MUSCLE_FIGURES[path.name], dpi=DPI)
    for e in episodes:
        states = e["trajectory"].states
        t = np.arange(states.shape[0]) * dt
        color = "tab:green" if e["success"] else "tab:red"
        axes[0].plot(t, np.degrees(states[:, 0]), lw=0.6, color=color, alpha=0.7)
        axes[1].plot(t, np.degrees(states[:, 0] - states[:, 4]), lw=0.6, color=color, alpha=0.7)
    end = max((e["trajectory"].states.shape[0] - 1) * dt for e in episodes) if episodes else 0
    for ax in axes:
        ax.axvspan(max(0.0, end - window_s), end, color="gray", alpha=0.15, lw=0)
        ax.set_xlabel("time [s]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("θ [deg]")
    axes[1].set_ylabel("θ − θ_ref [deg]")
    axes[1].set_ylim(-5, 5)
    axes[1].axhline(1, color="k", ls="--", lw=0.6)
    axes[1].axhline(-1, color="k", ls="--", lw=0.6)
    ok = sum(e["success"] for e in episodes)
    axes[0].set_title(f"execution on the {len(episodes)} grid targets: {ok}/{len(episodes)} "
                      "successful (green)", fontsize=10)
    axes[1].set_title("error (±1°; shaded: the success window)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def plot_success_targets(path: pathlib.Path, episodes: List[Dict[str, Any]]) -> None:
    """|mean(theta - theta_ref)| over the final window by target, coloured by success."""
    fig, ax = plt.subplots(figsize=MUSCLE_FIGURES[path.name], dpi=DPI)
    targets = [math.degrees(e["initial_state"][4]) for e in episodes]
    errors = [abs(math.degrees(e["final_window_mean"][0] - e["final_window_mean"][4]))
              for e in episodes]
    width = 0.8 * (max(targets) - min(targets)) / max(1, len(targets) - 1) if targets else 1
    ax.bar(targets, np.minimum(errors, 5.0), width=width,
           color=["tab:green" if e["success"] else "tab:red" for e in episodes])
    ax.axhline(1.0, color="k", ls="--", lw=0.8, label="success bound 1°")
    ax.set_ylim(0, 5)
    ax.set_xlabel("target θ_ref [deg]")
    ax.set_ylabel("|mean(θ − θ_ref)| final 2 s [deg]")
    ax.set_title("success by target (green: success; bars clipped at 5°)", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def plot_controls(path: pathlib.Path, episode: Any, policy: MlpPolicy, dt: float) -> None:
    obs = episode.observations
    approx = np.asarray(policy.act(obs[:-1]))[:, 0]
    t = np.arange(episode.steps) * dt
    fig, ax = plt.subplots(figsize=MUSCLE_FIGURES[path.name], dpi=DPI)
    ax.step(t, episode.actions[:, 0], where="post", lw=0.8, label="applied u (teacher + "
            "disturbance)")
    ax.step(t, episode.teacher_actions[:-1, 0], where="post", lw=0.8, label="teacher u")
    ax.step(t, approx, where="post", lw=0.8, label="network")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("u (PWM duty)")
    ax.set_title("control of demonstration 1 and its network approximation", fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def render_muscle(run_dir: pathlib.Path, results: Dict[str, Any],
                  endpoint: Optional[str] = None) -> List[pathlib.Path]:
    """The pictures of a MuscleArmReach-v0 experiment run (MUSCLE_FIGURES) and index.md."""
    dataset = load_dataset(run_dir / "dataset")
    policy = MlpPolicy.load(run_dir / "policy.json").bind(dataset.observation_names)
    provenance = dataset.metadata.get("demogym", {})
    env_id = results["env_id"]
    teacher = provenance.get("teacher") or results["row"]["teacher"]
    options = provenance.get("env_options", {})
    noise = float(options.get("sensor_noise_deg", 0.0))
    dt = float(provenance.get("dt", 0.1))
    errors = np.radians(np.linspace(-MUSCLE_ERROR_RANGE_DEG, MUSCLE_ERROR_RANGE_DEG, 121))
    rates = np.linspace(-MUSCLE_RATE_RANGE, MUSCLE_RATE_RANGE, 81)
    first = dataset.episodes[0]
    p0 = float(first.initial_state[2])  # the start pressure of the demonstrations
    states = _muscle_map_states(errors, rates, p0)
    with Client(endpoint) as client:
        teacher_values = muscle_teacher_actions(client, env_id, teacher, states)
        window_s = float(client.env_spec(env_id).options.get("success_window_s", 2.0))
        execution = evaluate_remote(policy, env_id, protocol="grid36", sensor_noise_deg=noise,
                                    endpoint=client.endpoint, return_trajectories=True)
    shape = (len(rates), len(errors))
    paths = [run_dir / name for name in MUSCLE_FIGURES]
    plot_muscle_maps(paths[0], errors, rates, teacher_values.reshape(shape),
                     np.asarray(policy.act(states))[:, 0].reshape(shape),
                     [e.observations for e in dataset.episodes], p0)
    plot_muscle_execution(paths[1], execution["per_episode"], dt, window_s)
    plot_success_targets(paths[2], execution["per_episode"])
    plot_training(paths[3], results["training"]["mse_history"],
                  results["row"].get("goal", options.get("actuator_noise_power")), unit="u²",
                  size=MUSCLE_FIGURES[paths[3].name])
    plot_controls(paths[4], first, policy, dt)
    stats = plot_pwm_signature(paths[5], first.observations, first.actions[:, 0], dt,
                               f"demonstration 1 ({teacher}, sensor noise {noise}°)")

    row = results["row"]
    columns = ["experiment", "teacher", "demos", "sensor_noise_deg", "actuator_noise_power",
               "hidden", "target", "target_result", "grid36", "random:100,7", "final_mse",
               "train_seconds"]
    lines = [f"# {results['experiment']}", "",
             "| " + " | ".join(columns) + " |", "|" + " --- |" * len(columns),
             "| " + " | ".join(str(row.get(c, "–")) for c in columns) + " |", "",
             f"Inputs: {', '.join(row.get('inputs') or ['the whole observation'])}. The "
             f"report's grid36 run (server-side, the execution seeds): "
             f"{execution['successes']}/{execution['episodes']}.", ""]
    captions = {
        "io_maps.png": "u of the teacher (at a reset: integral 0) and of the network over "
                       "(θ_ref − θ, θ̇), demonstrations on top",
        "execution.png": "grid36 execution of the network: θ and θ − θ_ref against time",
        "success_targets.png": "Final-window error and success by target",
        "training_mse.png": "Training MSE per epoch",
        "controls.png": "Applied, teacher and network u on demonstration 1",
        "pwm_signature.png": f"Demonstration 1: u, p1, p2 and θ against time (corr(θ, u) = "
                             f"{stats['corr_theta_u']:.2f}, corr(θ, p1 − p2) = "
                             f"{stats['corr_theta_dp']:.2f})",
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
    parser.add_argument("run_dir", type=pathlib.Path,
                        help="what demogym experiment --out wrote, or a MuscleArmReach-v0 "
                             "dataset (demogym collect --out)")
    parser.add_argument("--endpoint", default=None, help="server (default: an embedded one)")
    args = parser.parse_args(argv)
    if not (args.run_dir / "results.json").exists() and \
            (args.run_dir / "data" / "metadata.json").exists():
        try:
            paths = render_dataset(args.run_dir)
        except ValueError as e:
            print(f"demogym.report: {e}", file=sys.stderr)
            return 2
        for path in paths:
            print(path)
        return 0
    if not (args.run_dir / "results.json").exists():
        print(f"demogym.report: {args.run_dir} has no results.json; run "
              "`demogym experiment NAME --out DIR` first", file=sys.stderr)
        return 2
    for path in render(args.run_dir, args.endpoint):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
