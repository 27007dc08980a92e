"""Any Python learner on a benchmark suite (docs/design.md §8.8): the learner
protocol, the teacher-label budget, and the run's files in the C++ cells'
layout, so that `demogym merge --benchmark` (BenchmarkSummary) and the
compare tool read them as they read the built-in learners' runs.

The learner protocol. A policy is a callable on an (n, obs_dim) float64
batch of observations returning (n, act_dim) actions (an MlpPolicy is one).
- offline: `fit(data, spec) -> policy` (a function, or an object's method):
  `data` is the task's teacher demonstrations of exactly the cell's budget
  (a demogym.Dataset; split as the C++ cells split it), `spec` a CellSpec.
- interactive: an object's `learn(labeler, spec) -> policy`. The Labeler
  hands out teacher labels within the budget: `demonstrations(labels)` (the
  teacher acting) and `label(policy, episodes, beta)` (the pupil in the
  loop with probability 1 - beta, the teacher labelling every step:
  demogym.collect(policy=..., beta=...)). A request that could exceed the
  budget raises BudgetExceededError before anything is collected; the
  labels used are the server's counts, written to run.json.

OUT/runs/TASK/NAME/bBUDGET/seed_S/run.json (and robustness.json at the
suite's robustness budget), OUT/reference/TASK.json (server-side teacher,
zero-action and uniform-random rows), OUT/benchmark.json (the suite and the
selection). A cell whose run.json exists is kept, so a stopped run resumes."""
from __future__ import annotations

import dataclasses
import json
import os
import pathlib
import sys
import tempfile
import time
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Union

import numpy as np

from demogym.benchmark.evaluation import PER_EPISODE_FIELDS, run_protocol
from demogym.benchmark.tasks import DEFAULT_SUITE, Suite, Task, max_steps, split_labels
from demogym.benchmark.tasks import suite as load_suite
from demogym.specs import EnvSpec

PathLike = Union[str, pathlib.Path]


class BudgetExceededError(ValueError):
    """A learner asked for more teacher labels than its cell's budget leaves."""


@dataclasses.dataclass
class CellSpec:
    """What a learner is told about its cell."""
    task: Task
    budget: int
    budget_index: int
    seed: int
    seed_index: int
    env: EnvSpec
    endpoint: str

    @property
    def obs_dim(self) -> int:
        return self.env.obs_dim

    @property
    def act_dim(self) -> int:
        return self.env.act_dim

    @property
    def observation_names(self) -> List[str]:
        return list(self.env.observation_names)

    @property
    def action_names(self) -> List[str]:
        return list(self.env.action_names)

    @property
    def dt(self) -> float:
        return float(self.env.dt)


class Labeler:
    """The teacher's labels of one cell, counted against its budget."""

    def __init__(self, task: Task, budget: int, seed: int, endpoint: str) -> None:
        self.task, self.budget, self.seed, self.endpoint = task, budget, seed, endpoint
        self.used = 0
        self.episodes = 0  # episode indices used so far: the next collection continues them
        self.collections: List[Dict[str, Any]] = []
        self._dt = task.spec(endpoint).dt

    @property
    def remaining(self) -> int:
        return self.budget - self.used

    def _check(self, planned: int, what: str) -> None:
        if planned > self.remaining:
            raise BudgetExceededError(
                f"{self.task.name}: {what} would take up to {planned} teacher labels but only "
                f"{self.remaining} of the budget of {self.budget} are left ({self.used} used); "
                "ask for fewer episodes or shorter ones")

    def _record(self, what: str, data: Any, steps: int, init: str, **extra: Any) -> None:
        labels = int(data.total_steps)
        if self.used + labels > self.budget:  # the server's count, checked
            raise BudgetExceededError(f"{self.task.name}: the server returned {labels} labels, "
                                      f"over the {self.remaining} left of the budget")
        record = {"what": what, "episodes": len(data), "first_episode": self.episodes,
                  "seed": self.seed, "init": init, "steps_per_episode": steps,
                  "labels": labels, "steps": [int(e.steps) for e in data]}
        record.update(extra)
        self.collections.append(record)
        self.used += labels
        self.episodes += len(data)

    def demonstrations(self, labels: Optional[int] = None, init: Optional[str] = None,
                       duration_s: Optional[float] = None) -> Any:
        """`labels` (default: all that are left) teacher-acted labels, split
        into n = ceil(L / M) episodes of floor(L / n) steps, as a Dataset."""
        labels = self.remaining if labels is None else labels
        self._check(labels, f"demonstrations of {labels} labels")
        s = split_labels(labels, max_steps(duration_s or self.task.episode_duration_s, self._dt))
        init = init or self.task.init
        data = self.task.collect(labels, seed=self.seed + self.episodes, endpoint=self.endpoint,
                                 init=init, duration_s=duration_s)
        self._record("demonstrations", data, s.steps, init)
        return data

    def label(self, policy: Any, episodes: int, beta: float = 0.0,
              duration_s: Optional[float] = None, init: str = "random") -> Any:
        """`episodes` episodes of at most duration_s (default: the task's
        episode length) with `policy` acting with probability 1 - beta and
        the teacher labelling every observation (teacher_actions)."""
        if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
            raise ValueError(f"episodes must be a whole number >= 1, got {episodes!r}")
        steps = max_steps(duration_s or self.task.episode_duration_s, self._dt)
        self._check(episodes * steps, f"{episodes} episodes of {steps} steps")
        from demogym.data.datasets import collect
        data = collect(self.task.env_id, self.task.teacher, episodes,
                       seed=self.seed + self.episodes, init=init, duration_s=steps * self._dt,
                       teacher_options=self.task.teacher_options or None,
                       endpoint=self.endpoint, progress=False, policy=policy, beta=beta,
                       dataset_id=f"demogym/benchmark-{self.task.name}-pupil-v0",
                       **self.task.env_options)
        self._record("pupil in the loop", data, steps, init, beta=float(beta))
        return data


def _learner_name(learner: Any, name: Optional[str]) -> str:
    n = name or getattr(learner, "name", None) or getattr(learner, "__name__", None) or \
        type(learner).__name__
    n = str(n)
    if not n or "/" in n or n.startswith("."):
        raise ValueError(f"learner name {n!r}: give name= a folder-safe name, e.g. 'my-learner'")
    return n


def _policy_record(policy: Any) -> Dict[str, Any]:
    to_dict = getattr(policy, "to_dict", None)
    if callable(to_dict) and hasattr(policy, "layer_sizes"):  # an MlpPolicy
        d = dict(to_dict())
        if isinstance(d.get("training"), dict):
            d["training"] = {k: v for k, v in d["training"].items() if k != "train_seconds"}
        return d
    return {"callable": getattr(policy, "__qualname__", type(policy).__qualname__),
            "run": "client-side"}


def _write_json(path: pathlib.Path, document: Any) -> None:
    """Written whole or not at all (a temporary file renamed)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, temp = tempfile.mkstemp(prefix="." + path.name, dir=path.parent)
    with os.fdopen(fd, "w") as f:
        json.dump(document, f, indent=2)
        f.write("\n")
    os.replace(temp, path)


def _entry(evaluation: Mapping[str, Any]) -> Dict[str, Any]:
    return {"episodes": evaluation["episodes"], "successes": evaluation["successes"],
            "success_rate": evaluation["success_rate"],
            "per_episode": [{k: e[k] for k in PER_EPISODE_FIELDS}
                            for e in evaluation["per_episode"]]}


def _zero_policy(env: EnvSpec) -> Any:
    from demogym.learning.policies import MlpPolicy, Scaling
    sizes = [1, env.act_dim]
    return MlpPolicy(sizes, ["purelin"], np.zeros(2 * env.act_dim), Scaling.identity(1),
                     Scaling.identity(env.act_dim), env.id, [env.observation_names[0]],
                     list(env.action_names))


def _reference_rows(task: Task, env: EnvSpec, endpoint: str,
                    options: Mapping[str, Any], protocols: Sequence[str]) -> Dict[str, Any]:
    """The teacher, zero-action and uniform-random rows server-side (RunReferenceRows)."""
    from demogym.learning.policies import evaluate_remote
    out: Dict[str, Any] = {}
    for p in protocols:
        rows = {
            "teacher": evaluate_remote(None, task.env_id, protocol=p, endpoint=endpoint,
                                       teacher=task.teacher,
                                       teacher_options=task.teacher_options or None, **options),
            "zero": evaluate_remote(_zero_policy(env), task.env_id, protocol=p,
                                    endpoint=endpoint, **options),
            "random": evaluate_remote(None, task.env_id, protocol=p, endpoint=endpoint,
                                      teacher="uniform-random", **options)}
        out[p] = {who: _entry(r) for who, r in rows.items()}
    return out


def _robustness_axes(task: Task, score: Callable[[Dict[str, Any]], Dict[str, Any]]) -> List[Any]:
    assert task.robustness is not None
    axes = []
    for a in task.robustness.axes:
        steps = []
        for v in a.values:
            e = _entry(score(task.axis_options(a.name, v)))
            steps.append({"value": v, **e})
        axes.append({"name": a.name, "option": a.option, "values": list(a.values),
                     "steps": steps})
    return axes


def _manifest(s: Suite, selection: Dict[str, Any]) -> Dict[str, Any]:
    return {"format": "demogym-benchmark", "suite": s.document, "selection": selection}


def _write_manifest(out: pathlib.Path, s: Suite, selection: Dict[str, Any]) -> None:
    """OUT/benchmark.json; a directory of the same suite and cells gains the learner."""
    path = out / "benchmark.json"
    manifest = _manifest(s, selection)
    if path.exists():
        existing = json.loads(path.read_text())
        old = dict(existing.get("selection", {}))
        same = existing.get("suite") == s.document and "shard" not in existing and all(
            old.get(k) == selection[k] for k in ("tasks", "budget_indices", "seeds"))
        if not same:
            raise ValueError(f"{out} holds another benchmark run (its benchmark.json has another "
                             "suite, tasks, budgets or seeds); give a new out=")
        learners = list(old.get("learners", []))
        for name in selection["learners"]:
            if name not in learners:
                learners.append(name)
        manifest["selection"] = dict(old, learners=learners)
    _write_json(path, manifest)


def _learn(learner: Any, task: Task, spec: CellSpec) -> tuple:
    labeler = Labeler(task, spec.budget, spec.seed, spec.endpoint)
    learn = getattr(learner, "learn", None)
    if callable(learn):
        policy = learn(labeler, spec)
        kind = "interactive"
    else:
        fit = getattr(learner, "fit", None)
        fit = fit if callable(fit) else learner
        if not callable(fit):
            raise TypeError("a learner is a function fit(data, spec) -> policy, or an object "
                            "with fit(data, spec) or learn(labeler, spec); got "
                            f"{type(learner).__name__}")
        policy = fit(labeler.demonstrations(spec.budget), spec)
        kind = "offline"
    if not callable(policy):
        raise TypeError(f"the learner returned {type(policy).__name__}, not a policy: give back "
                        "a callable on an (n, obs_dim) batch returning (n, act_dim)")
    return policy, kind, labeler


def run_cell(learner: Any, s: Suite, task: Task, budget_index: int, seed_index: int,
             name: str, endpoint: str, robustness: bool = True) -> Dict[str, Any]:
    """One (task, learner, budget, seed) cell: (run.json's document,
    robustness.json's or None)."""
    budget = task.budgets[budget_index]
    seed = s.seed(seed_index)
    env = task.spec(endpoint)
    spec = CellSpec(task, budget, budget_index, seed, seed_index, env, endpoint)
    policy, kind, labeler = _learn(learner, task, spec)
    if labeler.used > budget:
        raise BudgetExceededError(f"{task.name}: {labeler.used} labels used, over the budget "
                                  f"of {budget}")
    evaluations = {p: _entry(task.evaluate(policy, p, endpoint=endpoint))
                   for p in task.protocols}
    run = {"format": "demogym-benchmark-run", "suite": s.name, "suite_version": s.version,
           "task": task.name, "env_id": task.env_id, "teacher": task.teacher,
           "learner": name, "learner_kind": "python-" + kind,
           "parameters": dict(getattr(learner, "parameters", {}) or {}),
           "budget_index": budget_index, "budget": budget, "seed_index": seed_index,
           "seed": seed, "epochs_override": 0,
           "labels": {"budget": budget, "used": labeler.used,
                      "collections": labeler.collections},
           "learner_record": {"learner": getattr(learner, "__qualname__",
                                                 type(learner).__qualname__),
                              "protocol": kind},
           "policy": _policy_record(policy), "evaluations": evaluations}
    rob = None
    if robustness and task.robustness is not None and \
            budget_index == task.robustness.budget_index:
        protocol = task.robustness.protocol
        axes = _robustness_axes(task, lambda o: run_protocol(policy, task.env_id, o, protocol,
                                                             endpoint))
        rob = {"task": task.name, "learner": name, "budget": budget, "seed": seed,
               "protocol": protocol, "axes": axes}
    return {"run": run, "robustness": rob}


def run(learner: Any, suite: Union[str, Suite] = DEFAULT_SUITE,
        tasks: Optional[Sequence[str]] = None, budgets: Optional[Sequence[int]] = None,
        seeds: Optional[int] = None, out: Optional[PathLike] = None,
        name: Optional[str] = None, endpoint: Optional[str] = None,
        suite_file: Optional[PathLike] = None, robustness: bool = True,
        reference: bool = True, progress: bool = True) -> Dict[str, Any]:
    """Runs `learner` on the suite's cells: tasks (default all), budgets
    (budget INDICES, 0 = each task's smallest; default all), seeds (a
    count K: runs 0..K-1, seed i * seed_stride; default the suite's).
    Writes OUT/runs/TASK/NAME/bBUDGET/seed_S/run.json (+ robustness.json
    at the robustness budget), OUT/reference/TASK.json and
    OUT/benchmark.json; `demogym merge --benchmark --out SUMMARY OUT`
    then gives summary.json. Returns {"out", "cells": [{"task",
    "budget", "seed", "labels_used", PROTOCOL: successes, ...}]}."""
    return _run(learner, suite, tasks, budgets, seeds, out, name, endpoint, suite_file,
                robustness, reference, progress)


def _run(learner: Any, suite_name: Union[str, Suite], tasks: Optional[Sequence[str]],
         budgets: Optional[Sequence[int]], seeds: Optional[int], out: Optional[PathLike],
         name: Optional[str], endpoint: Optional[str], suite_file: Optional[PathLike],
         robustness: bool, reference: bool, progress: bool) -> Dict[str, Any]:
    if out is None:
        raise ValueError("give out=DIR, the results folder")
    s = suite_name if isinstance(suite_name, Suite) else load_suite(suite_name, suite_file)
    chosen = [s.task(t) for t in (tasks or [t.name for t in s.tasks])]
    n_budgets = min(len(t.budgets) for t in chosen)
    indices = list(range(n_budgets)) if budgets is None else [int(b) for b in budgets]
    for b in indices:
        if not 0 <= b < n_budgets:
            raise ValueError(f"budget index {b} is out of range: the tasks have {n_budgets} "
                             f"budgets (indices 0..{n_budgets - 1}; budgets= takes indices)")
    k = s.seeds if seeds is None else int(seeds)
    if k < 1:
        raise ValueError("seeds must be a count >= 1")
    learner_name = _learner_name(learner, name)
    root = pathlib.Path(out)
    selection = {"tasks": [t.name for t in chosen], "learners": [learner_name],
                 "budget_indices": indices, "seeds": k, "quick": False, "epochs": 0}
    _write_manifest(root, s, selection)

    from demogym import server
    own = endpoint is None
    endpoint = server.acquire() if own else endpoint
    cells: List[Dict[str, Any]] = []
    try:
        for task in chosen:
            env = task.spec(endpoint)
            ref = root / "reference" / f"{task.name}.json"
            if reference and not ref.exists():
                _write_json(ref, {"format": "demogym-benchmark-reference", "task": task.name,
                                  "env_id": task.env_id, "teacher": task.teacher,
                                  "execution_options": task.execution_options,
                                  "protocols": _reference_rows(task, env, endpoint,
                                                               task.execution_options,
                                                               task.protocols)})
            rob_ref = root / "reference" / f"{task.name}.robustness.json"
            if reference and robustness and task.robustness is not None and not rob_ref.exists():
                _write_json(rob_ref, _reference_robustness(task, env, endpoint))
            for b in indices:
                for i in range(k):
                    cell_dir = root / "runs" / task.name / learner_name / \
                        f"b{task.budgets[b]}" / f"seed_{s.seed(i)}"
                    path = cell_dir / "run.json"
                    if path.exists():
                        doc = json.loads(path.read_text())
                        if progress:
                            print(f"benchmark: {cell_dir.relative_to(root / 'runs')} complete, "
                                  "kept", file=sys.stderr)
                    else:
                        start = time.monotonic()
                        r = run_cell(learner, s, task, b, i, learner_name, endpoint, robustness)
                        doc = r["run"]
                        if r["robustness"] is not None:
                            _write_json(cell_dir / "robustness.json", r["robustness"])
                        _write_json(path, doc)
                        seconds = time.monotonic() - start
                        _write_json(cell_dir / "timing.json", {"seconds": seconds})
                        if progress:
                            line = " ".join(f"{p} {e['successes']}/{e['episodes']}"
                                            for p, e in doc["evaluations"].items())
                            print(f"benchmark: {cell_dir.relative_to(root / 'runs')}: "
                                  f"{doc['labels']['used']} labels, {line} ({seconds:.1f} s)",
                                  file=sys.stderr)
                    cell = {"task": task.name, "budget": task.budgets[b], "seed": s.seed(i),
                            "labels_used": doc["labels"]["used"]}
                    cell.update({p: e["successes"] for p, e in doc["evaluations"].items()})
                    cells.append(cell)
    finally:
        if own:
            server.release()
    return {"out": str(root), "learner": learner_name, "cells": cells}


def _reference_robustness(task: Task, env: EnvSpec, endpoint: str) -> Dict[str, Any]:
    """OUT/reference/TASK.robustness.json: the reference rows on every axis step."""
    assert task.robustness is not None
    protocol = task.robustness.protocol
    rows: Dict[str, Any] = {who: {"axes": []} for who in ("teacher", "zero", "random")}
    for a in task.robustness.axes:
        steps: Dict[str, List[Any]] = {who: [] for who in rows}
        for v in a.values:
            r = _reference_rows(task, env, endpoint, task.axis_options(a.name, v), [protocol])
            for who in rows:
                steps[who].append({"value": v, **r[protocol][who]})
        for who in rows:
            rows[who]["axes"].append({"name": a.name, "option": a.option,
                                      "values": list(a.values), "steps": steps[who]})
    return {"task": task.name, "protocol": protocol, "rows": rows}
