"""Pictures of a muscle-arm reach run (MuscleArmReach-v0). A reach
env is one whose state names a target theta_ref beside the angle theta, its
rate theta_dot and the muscle pressures p1, p2 (rad, rad/s, bar gauge, bar
gauge, rad); one PWM input u in [-1, 1]. The pendulum maps and the polar
plot assume a pendulum angle, so a reach run gets its own pictures:

- io_maps.png: u of the teacher (at a reset: integral 0) and of the network
  over (theta_ref - theta, theta_dot), demonstrations on top;
- execution.png: the grid36 executions: theta and theta - theta_ref in time;
- success_targets.png: final-window error and success by target;
- training_mse.png, controls.png (applied, teacher and network u of
  demonstration 1), pwm_signature.png (u, p1, p2 and theta in time);
- executions.gif: a few grid36 executions drawn (demogym.report.video).

A reach dataset (`demogym collect MuscleArmReach-v0 --teacher muscle-mlprs
--episodes 1 --out DIR`, no results.json) gets the PWM signature of its
first episode (render_dataset).
"""
from __future__ import annotations

import math
import pathlib
from typing import Dict, List, Sequence

import matplotlib.pyplot as plt
import numpy as np

from demogym.data.datasets import load_dataset
from demogym.report import video
from demogym.report.common import (DPI, Execution, ImitationRun, ReportError, TeacherMap, column,
                                   plot_training, results_table, save, write_index)

REACH_STATE = ("theta", "theta_dot", "p1", "p2", "theta_ref")  # the components a reach env names
MUSCLE_FIGURES = {  # name: (width, height) in inches
    "io_maps.png": (12, 5),
    "execution.png": (12, 5),
    "success_targets.png": (8, 4),
    "training_mse.png": (7, 4),
    "controls.png": (10, 4),
    "pwm_signature.png": (10, 8),
}
PWM_FIGURES = {"pwm_signature.png": (10, 8)}
COLUMNS = ["experiment", "teacher", "demos", "sensor_noise_deg", "actuator_noise_power",
           "hidden", "target", "target_result", "grid36", "random:100,7", "final_mse",
           "train_seconds"]


def is_reach(names: Sequence[str]) -> bool:
    """Whether state (or observation) `names` are a muscle arm's reach task."""
    return all(n in names for n in REACH_STATE)


def _corr(a: np.ndarray, b: np.ndarray) -> float:
    a = np.asarray(a, dtype=float) - np.mean(a)
    b = np.asarray(b, dtype=float) - np.mean(b)
    den = math.sqrt(float(np.dot(a, a)) * float(np.dot(b, b)))
    return float(np.dot(a, b) / den) if den > 0 else float("nan")


def pwm_statistics(u: np.ndarray, obs: np.ndarray,
                   names: Sequence[str] = REACH_STATE) -> Dict[str, float]:
    """How far theta follows u, seed 003's PWM signature in numbers: the
    correlation of theta with u at the same sample, the best correlation of
    theta with u k samples earlier and that k, and the correlation of theta
    with the pressure difference p1 - p2 (which the PWM integrates from u).
    u: (T,) applied inputs, obs: (T+1, len(names)); theta(t + 1) answers u(t)."""
    u = np.asarray(u, dtype=float).reshape(-1)
    theta = obs[1:, column(names, "theta")]
    dp = obs[1:, column(names, "p1")] - obs[1:, column(names, "p2")]
    lags = range(0, max(1, min(30, len(u) // 3)))
    by_lag = [_corr(theta[k:], u[:len(u) - k]) for k in lags]
    best = int(np.nanargmax(np.abs(by_lag))) if by_lag else 0
    return {"corr_theta_u": _corr(theta, u), "corr_theta_u_best": by_lag[best] if by_lag else 0,
            "best_lag_steps": float(best), "corr_theta_dp": _corr(theta, dp)}


def plot_pwm_signature(path: pathlib.Path, obs: np.ndarray, u: np.ndarray, dt: float,
                       title: str, show_target: bool = True,
                       names: Sequence[str] = REACH_STATE) -> Dict[str, float]:
    """u, p1, p2 and theta (with theta_ref) of one run against time, stacked
    (seed 003 figs. 11/13: the output lags and does not follow the input in
    proportion). obs (T+1, len(names)) observations, u (T,) applied.
    show_target draws theta_ref (not for an open-loop excitation). Returns
    pwm_statistics, which the title quotes."""
    u = np.asarray(u, dtype=float).reshape(-1)
    t = np.arange(obs.shape[0]) * dt
    theta, p1, p2, ref = (obs[:, column(names, n)] for n in ("theta", "p1", "p2", "theta_ref"))
    stats = pwm_statistics(u, obs, names)
    fig, axes = plt.subplots(3, 1, figsize=PWM_FIGURES[path.name], dpi=DPI, sharex=True)
    axes[0].step(t[:-1], u, where="post", lw=0.9, color="k")
    axes[0].set_ylim(-1.1, 1.1)
    axes[0].set_ylabel("u (PWM duty)")
    axes[0].set_title(f"{title}\ncorr(θ, u) = {stats['corr_theta_u']:.2f}, best over lags "
                      f"{stats['corr_theta_u_best']:.2f} at {stats['best_lag_steps'] * dt:.1f} s; "
                      f"corr(θ, p1 − p2) = {stats['corr_theta_dp']:.2f}", fontsize=10)
    axes[1].plot(t, p1, lw=0.9, label="p1 (muscle 1, θ ↑)")
    axes[1].plot(t, p2, lw=0.9, label="p2 (muscle 2, θ ↓)")
    axes[1].set_ylabel("pressure [bar gauge]")
    axes[1].legend(loc="upper right", fontsize=8)
    axes[2].plot(t, np.degrees(theta), lw=0.9, label="θ")
    if show_target:
        axes[2].plot(t, np.degrees(ref), lw=0.8, ls="--", color="gray", label="θ_ref")
    axes[2].set_ylabel("angle [deg]")
    axes[2].set_xlabel("time [s]")
    axes[2].legend(loc="upper right", fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    save(fig, path)
    return stats


def render_dataset(data_dir: pathlib.Path) -> List[pathlib.Path]:
    """A reach dataset directory (demogym collect --out DIR): the PWM
    signature of its first episode and an index.md. Raises ReportError for a
    dataset of another env."""
    dataset = load_dataset(data_dir)
    provenance = dataset.metadata.get("demogym", {})
    env_id = provenance.get("env_id") or dataset.env_id
    names = dataset.observation_names
    if not is_reach(names):
        raise ReportError(f"{data_dir}: a dataset of {env_id}; the report draws datasets of "
                          "MuscleArmReach-v0 only (a muscle arm's reach task: observations "
                          f"{', '.join(REACH_STATE)}; experiments: results.json)")
    dt = float(provenance.get("dt", 0.1))
    first = dataset.episodes[0]
    teacher = provenance.get("teacher", "?")
    noise = provenance.get("env_options", {}).get("sensor_noise_deg", 0)
    path = data_dir / "pwm_signature.png"
    stats = plot_pwm_signature(path, first.observations, first.actions[:, 0], dt,
                               f"{env_id}, {teacher}, episode 0 (seed {first.seed}), "
                               f"sensor noise {noise}°", show_target=teacher != "muscle-mlprs",
                               names=names)
    caption = "PWM signature: u, p1, p2 and θ against time (source 003 figs. 11/13)"
    header = [f"# {dataset.dataset_id}", "",
              f"{dataset.total_episodes} episode(s), {dataset.total_steps} steps, teacher "
              f"{teacher}; episode 0: corr(θ, u) = {stats['corr_theta_u']:.3f}, best over lags "
              f"{stats['corr_theta_u_best']:.3f} at {stats['best_lag_steps'] * dt:.1f} s, "
              f"corr(θ, p1 − p2) = {stats['corr_theta_dp']:.3f}.", ""]
    return [path, write_index(data_dir, header, [path], {path.name: caption})]


def plot_muscle_maps(path: pathlib.Path, teacher: TeacherMap, network: np.ndarray,
                     demos: Sequence[np.ndarray]) -> None:
    """u over the error theta_ref - theta (the map's theta_ref less its theta
    axis) and theta_dot; demos: (error, theta_dot) per step of each
    demonstration."""
    errors = np.degrees(teacher.base["theta_ref"] - teacher.x)
    p0 = teacher.base["p1"]
    fig, axes = plt.subplots(1, 2, figsize=MUSCLE_FIGURES[path.name], dpi=DPI, sharey=True)
    for ax, values, title in ((axes[0], teacher.values, "teacher (integral 0)"),
                              (axes[1], network, "network")):
        mesh = ax.pcolormesh(errors, teacher.y, np.clip(values, -1, 1), cmap="coolwarm",
                             vmin=-1, vmax=1, shading="auto")
        ax.contour(errors, teacher.y, values, levels=[0.0], colors="k", linewidths=0.8)
        for demo in demos:
            ax.plot(np.degrees(demo[:, 0]), demo[:, 1], ".", ms=0.8, color="k", alpha=0.4)
        ax.set_xlim(errors.min(), errors.max())
        ax.set_ylim(teacher.y.min(), teacher.y.max())
        ax.set_xlabel("error θ_ref − θ [deg]")
        ax.set_title(f"u of the {title}, θ_ref = 0, p1 = p2 = {p0:g} bar", fontsize=10)
    axes[0].set_ylabel("angular velocity θ̇ [rad/s]")
    fig.colorbar(mesh, ax=axes, label="u (PWM duty); black: u = 0")
    save(fig, path)


def plot_muscle_execution(path: pathlib.Path, episodes: List[Execution], theta: int, ref: int,
                          dt: float, window_s: float) -> None:
    fig, axes = plt.subplots(1, 2, figsize=MUSCLE_FIGURES[path.name], dpi=DPI)
    for e in episodes:
        t = np.arange(e.states.shape[0]) * dt
        color = "tab:green" if e.success else "tab:red"
        axes[0].plot(t, np.degrees(e.states[:, theta]), lw=0.6, color=color, alpha=0.7)
        axes[1].plot(t, np.degrees(e.states[:, theta] - e.states[:, ref]), lw=0.6, color=color,
                     alpha=0.7)
    end = max((e.states.shape[0] - 1) * dt for e in episodes) if episodes else 0
    for ax in axes:
        ax.axvspan(max(0.0, end - window_s), end, color="gray", alpha=0.15, lw=0)
        ax.set_xlabel("time [s]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("θ [deg]")
    axes[1].set_ylabel("θ − θ_ref [deg]")
    axes[1].set_ylim(-5, 5)
    axes[1].axhline(1, color="k", ls="--", lw=0.6)
    axes[1].axhline(-1, color="k", ls="--", lw=0.6)
    ok = sum(e.success for e in episodes)
    axes[0].set_title(f"execution on the {len(episodes)} grid targets: {ok}/{len(episodes)} "
                      "successful (green)", fontsize=10)
    axes[1].set_title("error (±1°; shaded: the success window)", fontsize=10)
    fig.tight_layout()
    save(fig, path)


def plot_success_targets(path: pathlib.Path, episodes: List[Execution], theta: int,
                         ref: int) -> None:
    """|mean(theta - theta_ref)| over the final window by target, coloured by success."""
    fig, ax = plt.subplots(figsize=MUSCLE_FIGURES[path.name], dpi=DPI)
    targets = np.degrees([e.initial_state[ref] for e in episodes])
    errors = np.abs(np.degrees([e.final_window_mean[theta] - e.final_window_mean[ref]
                                for e in episodes]))
    width = 0.8 * (targets.max() - targets.min()) / max(1, len(targets) - 1) if len(targets) else 1
    ax.bar(targets, np.minimum(errors, 5.0), width=width,
           color=["tab:green" if e.success else "tab:red" for e in episodes])
    ax.axhline(1.0, color="k", ls="--", lw=0.8, label="success bound 1°")
    ax.set_ylim(0, 5)
    ax.set_xlabel("target θ_ref [deg]")
    ax.set_ylabel("|mean(θ − θ_ref)| final 2 s [deg]")
    ax.set_title("success by target (green: success; bars clipped at 5°)", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save(fig, path)


def plot_controls(path: pathlib.Path, run: ImitationRun) -> None:
    episode = run.dataset.episodes[0]
    approx = np.asarray(run.policy.act(episode.observations[:-1]))[:, 0]
    t = np.arange(episode.steps) * run.dt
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
    save(fig, path)


def render(run_dir: pathlib.Path, run: ImitationRun) -> List[pathlib.Path]:
    """The pictures of a reach experiment run (MUSCLE_FIGURES) and index.md."""
    results = run.results
    options = run.provenance.get("env_options", {})
    noise = float(options.get("sensor_noise_deg", 0.0))
    window_s = float(results.get("env", {}).get("options", {}).get("success_window_s", 2.0))
    teacher = run.teacher_map()
    executions = run.executions()
    theta, ref = (column(run.state_names, n) for n in ("theta", "theta_ref"))
    obs_theta, obs_rate, obs_ref = (column(run.observation_names, n)
                                    for n in ("theta", "theta_dot", "theta_ref"))
    demos = [np.stack([o[:, obs_ref] - o[:, obs_theta], o[:, obs_rate]], axis=1)
             for o in (e.observations for e in run.dataset.episodes)]
    paths = [run_dir / name for name in MUSCLE_FIGURES]
    plot_muscle_maps(paths[0], teacher, run.network(teacher.states).reshape(teacher.values.shape),
                     demos)
    plot_muscle_execution(paths[1], executions, theta, ref, run.dt, window_s)
    plot_success_targets(paths[2], executions, theta, ref)
    plot_training(paths[3], results["training"]["mse_history"],
                  results["row"].get("goal", options.get("actuator_noise_power")), unit="u²",
                  size=MUSCLE_FIGURES[paths[3].name])
    plot_controls(paths[4], run)
    first = run.dataset.episodes[0]
    stats = plot_pwm_signature(paths[5], first.observations, first.actions[:, 0], run.dt,
                               f"demonstration 1 ({run.teacher}, sensor noise {noise}°)",
                               names=run.observation_names)

    row = results["row"]
    grid = results["evaluations"]["grid36"]
    header = results_table(results["experiment"], row, COLUMNS) + [
        f"Inputs: {', '.join(row.get('inputs') or ['the whole observation'])}. grid36 "
        f"(server-side, the execution seeds): {grid['successes']}/{grid['episodes']}.", ""]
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
        video.VIDEO: video.CAPTION,
    }
    videos = video.write(run_dir, results["env_id"], executions, run.dt)
    return paths + videos + [write_index(run_dir, header, paths + videos[:1], captions)]
