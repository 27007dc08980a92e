"""What every picture set of demogym.report shares: the DPI, the training
curve, the run's files, state components by name, the grid36 trajectories
and the teacher's map that results.json records, and index.md."""
from __future__ import annotations

import dataclasses
import json
import pathlib
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

try:
    import matplotlib
except ImportError as e:  # the report extra (clients/python/pyproject.toml) is not installed
    raise ImportError("demogym.report draws with matplotlib, which is not installed: pip install "
                      "'./clients/python[report]' (Debian: apt-get install python3-matplotlib)"
                      ) from e

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from demogym.data.datasets import Dataset, load_dataset  # noqa: E402
from demogym.learning.policies import MlpPolicy  # noqa: E402

DPI = 100


class ReportError(ValueError):
    """A run directory the report cannot draw (the message says why)."""


def column(names: Sequence[str], name: str) -> int:
    """The index of component `name` in `names` (ReportError if absent)."""
    try:
        return list(names).index(name)
    except ValueError:
        raise ReportError(f"no component {name!r} among {', '.join(names)}") from None


def save(fig: Any, path: pathlib.Path) -> None:
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def plot_training(path: pathlib.Path, mse: Sequence[float], goal: Optional[float],
                  unit: str = "N²", size: Tuple[float, float] = (7, 4)) -> None:
    """Training MSE per epoch with the goal; `unit` of the MSE, `size` in inches."""
    fig, ax = plt.subplots(figsize=size, dpi=DPI)
    ax.semilogy(np.arange(len(mse)), mse, label="training MSE")
    if goal:
        ax.axhline(goal, color="k", ls="--", lw=0.8, label=f"goal {goal:g} {unit}")
    ax.set_xlabel("epoch")
    ax.set_ylabel(f"MSE [{unit}]")
    ax.set_title("Levenberg–Marquardt training")
    ax.legend()
    fig.tight_layout()
    save(fig, path)


@dataclasses.dataclass
class Execution:
    """One grid36 episode of results.json: the start, the outcome, the true
    states (T+1, state_dim) and the applied actions (T, act_dim)."""
    initial_state: np.ndarray
    success: bool
    final_window_mean: np.ndarray
    states: np.ndarray
    actions: np.ndarray


def grid36_executions(results: Dict[str, Any]) -> List[Execution]:
    """grid36's episodes with their trajectories, as an imitation or DAgger
    run's results.json has them; ReportError when it has none."""
    episodes = results.get("evaluations", {}).get("grid36", {}).get("per_episode", [])
    if not episodes or "trajectory" not in episodes[0]:
        raise ReportError("results.json has no grid36 trajectories; run `demogym experiment "
                          f"{results.get('experiment', 'NAME')} --out DIR` again")
    return [Execution(initial_state=np.asarray(e["initial_state"], dtype=float),
                      success=bool(e["success"]),
                      final_window_mean=np.asarray(e["final_window_mean"], dtype=float),
                      states=np.asarray(e["trajectory"]["states"], dtype=float),
                      actions=np.asarray(e["trajectory"]["actions"], dtype=float))
            for e in episodes]


@dataclasses.dataclass
class TeacherMap:
    """The teacher's first action component at every (x, y) of two state
    components (values: len(y) x len(x)) and those states, (len(y) len(x),
    state_dim), row by row as the values."""
    teacher: str
    x_name: str
    y_name: str
    x: np.ndarray
    y: np.ndarray
    base: Dict[str, float]
    values: np.ndarray
    states: np.ndarray


@dataclasses.dataclass
class ImitationRun:
    """An imitation run directory: results.json, the dataset, the policy (bound
    to the dataset's observation names) and the env's component names."""
    results: Dict[str, Any]
    dataset: Dataset
    policy: MlpPolicy
    state_names: List[str]
    observation_names: List[str]
    dt: float

    @property
    def provenance(self) -> Dict[str, Any]:
        return self.dataset.metadata.get("demogym", {})

    @property
    def teacher(self) -> str:
        return self.provenance.get("teacher") or self.results["row"]["teacher"]

    def executions(self) -> List[Execution]:
        """grid36's episodes with their trajectories, as results.json has them."""
        return grid36_executions(self.results)

    def teacher_map(self) -> TeacherMap:
        m = self.results.get("teacher_map")
        if m is None:
            raise ReportError("results.json has no teacher_map; run `demogym experiment "
                              f"{self.results.get('experiment', 'NAME')} --out DIR` again")
        x = np.asarray(m["x"]["values"], dtype=float)
        y = np.asarray(m["y"]["values"], dtype=float)
        base = {k: float(v) for k, v in m["state"].items()}
        states = np.zeros((y.size * x.size, len(self.state_names)))
        for name, value in base.items():
            states[:, column(self.state_names, name)] = value
        xx, yy = np.meshgrid(x, y)
        states[:, column(self.state_names, m["x"]["name"])] = xx.ravel()
        states[:, column(self.state_names, m["y"]["name"])] = yy.ravel()
        return TeacherMap(teacher=m["teacher"], x_name=m["x"]["name"], y_name=m["y"]["name"],
                          x=x, y=y, base=base,
                          values=np.asarray(m["values"], dtype=float).reshape(y.size, x.size),
                          states=states)

    def observe(self, states: np.ndarray) -> np.ndarray:
        """Noise-free observations of `states` (each observation component is
        the state component of the same name)."""
        return states[:, [column(self.state_names, n) for n in self.observation_names]]

    def network(self, states: np.ndarray) -> np.ndarray:
        """The policy's first action component at `states`."""
        return np.asarray(self.policy.act(self.observe(states)))[:, 0]


def load_imitation_run(run_dir: pathlib.Path, results: Dict[str, Any]) -> ImitationRun:
    dataset = load_dataset(run_dir / results.get("files", {}).get("dataset", "dataset"))
    policy = MlpPolicy.load(run_dir / results.get("files", {}).get("policy", "policy.json"))
    provenance = dataset.metadata.get("demogym", {})
    env = results.get("env", {})
    return ImitationRun(
        results=results, dataset=dataset, policy=policy.bind(dataset.observation_names),
        state_names=list(env.get("state_names") or provenance.get("state_names", [])),
        observation_names=list(env.get("observation_names") or dataset.observation_names),
        dt=float(env.get("dt", provenance.get("dt", 0.01))))


def read_results(run_dir: pathlib.Path) -> Dict[str, Any]:
    """results.json, else (a plain `demogym dagger --out DIR` run) rounds.json."""
    path = run_dir / "results.json"
    if not path.exists() and (run_dir / "rounds.json").exists():
        path = run_dir / "rounds.json"
    return json.loads(path.read_text())


def write_index(run_dir: pathlib.Path, header: Sequence[str], paths: Sequence[pathlib.Path],
                captions: Mapping[str, str]) -> pathlib.Path:
    """index.md: the header lines, then each picture under its caption."""
    lines = list(header)
    for p in paths:
        lines += [f"## {captions[p.name]}", "", f"![{captions[p.name]}]({p.name})", ""]
    index = run_dir / "index.md"
    index.write_text("\n".join(lines))
    return index


def results_table(title: str, row: Mapping[str, Any], columns: Sequence[str]) -> List[str]:
    """A heading and a one-row markdown table of `row`'s columns."""
    return [f"# {title}", "",
            "| " + " | ".join(columns) + " |", "|" + " --- |" * len(columns),
            "| " + " | ".join(str(row.get(c, "–")) for c in columns) + " |", ""]
