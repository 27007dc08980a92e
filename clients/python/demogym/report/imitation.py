"""Pictures of a pendulum imitation run (cart-pole, Furuta), as seed 001 shows
them (figs 5.5-5.10). The pendulum angle and its rate are the two state
components of the teacher's map in results.json (theta / theta_dot for the
cart-pole, beta / beta_dot for the Furuta pendulum):

- io_maps.png: the teacher's and the network's input-output maps over the
  angle and its rate, the other components as the map fixes them,
  demonstration trajectories on top (fig. 5.7/5.8);
- execution_phase.png: the grid36 executions of the network in the phase
  plane, green when the episode succeeded, red otherwise (fig. 5.9);
- success_polar.png: success by initial angle on a polar chart;
- training_mse.png: the training MSE per epoch with the goal;
- forces.png: demonstrated vs approximated actuator force (fig. 5.5);
- executions.gif: a few of those executions drawn (demogym.report.video);
- index.md: the results row and links to the pictures.
"""
from __future__ import annotations

import math
import pathlib
from typing import Any, Dict, List, Sequence

import matplotlib.pyplot as plt
import numpy as np

from demogym.report import video
from demogym.report.common import (DPI, Execution, ImitationRun, TeacherMap, column, plot_training,
                                   results_table, save, write_index)

FIGURES = {  # name: (width, height) in inches; PNGs are DPI times that in pixels
    "io_maps.png": (12, 5),
    "execution_phase.png": (7, 5),
    "success_polar.png": (5, 5),
    "training_mse.png": (7, 4),
    "forces.png": (10, 4),
}
CAPTIONS = {
    "io_maps.png": "Input–output maps of the teacher and the network, demonstrations on top "
                   "(source 001 fig. 5.7/5.8)",
    "execution_phase.png": "Execution trajectories in the phase plane, by success (fig. 5.9)",
    "success_polar.png": "Success by initial angle",
    "training_mse.png": "Training MSE per epoch",
    "forces.png": "Demonstrated vs approximated actuator force (fig. 5.5)",
    video.VIDEO: video.CAPTION,
}
COLUMNS = ["experiment", "teacher", "demos", "sensor_noise_deg", "actuator_noise_power",
           "seed_result", "grid36", "random:100,7", "final_mse", "train_seconds"]


def wrap(theta: np.ndarray) -> np.ndarray:
    return np.mod(theta, 2 * math.pi)


def phase_line(theta: np.ndarray, theta_dot: np.ndarray):
    """(wrapped theta, theta_dot) with NaN breaks where the angle wraps, so a
    line does not cross the whole plot."""
    x = wrap(theta).astype(float)
    y = np.asarray(theta_dot, dtype=float).copy()
    jumps = np.nonzero(np.abs(np.diff(x)) > math.pi)[0] + 1
    return np.insert(x, jumps, np.nan), np.insert(y, jumps, np.nan)


def plot_maps(path: pathlib.Path, teacher: TeacherMap, network: np.ndarray,
              demos: Sequence[np.ndarray], force_limit: float) -> None:
    """The teacher's and the network's maps; demos: (angle, rate) per step of
    each demonstration."""
    fig, axes = plt.subplots(1, 2, figsize=FIGURES[path.name], dpi=DPI, sharey=True)
    for ax, values, title in ((axes[0], teacher.values, "teacher"), (axes[1], network, "network")):
        mesh = ax.pcolormesh(teacher.x, teacher.y, np.clip(values, -force_limit, force_limit),
                             cmap="coolwarm", vmin=-force_limit, vmax=force_limit, shading="auto")
        for demo in demos:
            ax.plot(wrap(demo[:, 0]), demo[:, 1], ".", ms=0.6, color="k", alpha=0.4)
        ax.set_xlim(teacher.x.min(), teacher.x.max())
        ax.set_ylim(teacher.y.min(), teacher.y.max())
        ax.set_xlabel("pendulum angle θ [rad]")
        ax.set_title(f"input-output map of the {title} (x = ẋ = 0)")
    axes[0].set_ylabel("angular velocity θ̇ [rad/s]")
    fig.colorbar(mesh, ax=axes, label="force F [N]")
    save(fig, path)


def plot_execution(path: pathlib.Path, episodes: List[Execution], angle: int, rate: int) -> None:
    """The episodes' (angle, rate) state columns in the phase plane."""
    fig, ax = plt.subplots(figsize=FIGURES[path.name], dpi=DPI)
    for e in episodes:
        ax.plot(*phase_line(e.states[:, angle], e.states[:, rate]), lw=0.5,
                color="tab:green" if e.success else "tab:red", alpha=0.7)
    ax.set_xlim(0, 2 * math.pi)
    ax.set_xlabel("pendulum angle θ [rad]")
    ax.set_ylabel("angular velocity θ̇ [rad/s]")
    ok = sum(e.success for e in episodes)
    ax.set_title(f"execution from the 36 grid starts: {ok}/{len(episodes)} successful (green)")
    fig.tight_layout()
    save(fig, path)


def plot_polar(path: pathlib.Path, episodes: List[Execution], angle: int) -> None:
    fig = plt.figure(figsize=FIGURES[path.name], dpi=DPI)
    ax = fig.add_subplot(projection="polar")
    ax.set_theta_zero_location("N")  # theta = 0 is upright
    ax.set_theta_direction(-1)
    for e in episodes:
        ax.bar(e.initial_state[angle], 1.0, width=math.radians(9), bottom=0.2,
               color="tab:green" if e.success else "tab:red")
    ax.set_yticks([])
    ax.set_title("success by initial angle θ0 (green: success)")
    save(fig, path)


def plot_forces(path: pathlib.Path, run: ImitationRun) -> None:
    """The applied force of demonstration 1 and the network's at its observations."""
    first = run.dataset.episodes[0]
    approx = np.asarray(run.policy.act(first.observations[:-1]))[:, 0]
    t = np.arange(len(first.actions)) * run.dt
    fig, ax = plt.subplots(figsize=FIGURES[path.name], dpi=DPI)
    ax.plot(t, first.actions[:, 0], lw=0.7, label="demonstrated (applied) force")
    ax.plot(t, approx, lw=0.7, label="network")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("force F [N]")
    ax.set_title("actuator force of demonstration 1 and its network approximation")
    ax.legend()
    fig.tight_layout()
    save(fig, path)


def render(run_dir: pathlib.Path, run: ImitationRun) -> List[pathlib.Path]:
    """Every picture of a pendulum run and its index.md; returns the paths."""
    results: Dict[str, Any] = run.results
    teacher = run.teacher_map()
    executions = run.executions()
    angle, rate = (column(run.state_names, n) for n in (teacher.x_name, teacher.y_name))
    obs_columns = [column(run.observation_names, n) for n in (teacher.x_name, teacher.y_name)]
    paths = [run_dir / name for name in FIGURES]
    plot_maps(paths[0], teacher, run.network(teacher.states).reshape(teacher.values.shape),
              [e.observations[:, obs_columns] for e in run.dataset.episodes],
              float(run.dataset.action_space.high[0]))
    plot_execution(paths[1], executions, angle, rate)
    plot_polar(paths[2], executions, angle)
    plot_training(paths[3], results["training"]["mse_history"],
                  run.provenance.get("env_options", {}).get("actuator_noise_power"),
                  size=FIGURES[paths[3].name])
    plot_forces(paths[4], run)
    videos = video.write(run_dir, results["env_id"], executions, run.dt)
    index = write_index(run_dir, results_table(results["experiment"], results["row"], COLUMNS),
                        paths + videos[:1], CAPTIONS)
    return paths + videos + [index]
