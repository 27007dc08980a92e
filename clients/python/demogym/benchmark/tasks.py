"""A benchmark suite and its tasks in Python (docs/design.md §8.8), read from
the same ONE file the demogym binary embeds: an installed package's
demogym/benchmark_suites/*.json (setup.py copies them there), else a
checkout's experiments/benchmark/*.json, else any file given.

A Task bundles its env, options (noise, angle_wrap), teacher, init mode,
episode length, budgets, protocols and robustness axes, so that a user never
repeats them by hand:

    task = demogym.benchmark.task("cartpole-home")
    data = task.collect(labels=10000, seed=0)    # teacher demonstrations
    result = task.evaluate(policy)               # grid36, client-side
"""
from __future__ import annotations

import copy
import dataclasses
import json
import math
import numbers
import pathlib
from typing import Any, Dict, List, Mapping, Optional, Tuple, Union

from demogym.client import DEFAULT_TIMEOUT_S, Client
from demogym.specs import EnvSpec

PathLike = Union[str, pathlib.Path]

_PACKAGE_SUITES = pathlib.Path(__file__).resolve().parents[1] / "benchmark_suites"
_CHECKOUT_SUITES = pathlib.Path(__file__).resolve().parents[4] / "experiments" / "benchmark"
# what a task's execution drops from its collection options (BenchmarkTask::ExecutionOptions)
_COLLECTION_ONLY = ("actuator_noise_power", "actuator_noise_hold_s")
DEFAULT_SUITE = "imitation-v1"


def suite_files() -> List[pathlib.Path]:
    """The built-in suite files: the installed package's, else the checkout's."""
    for folder in (_PACKAGE_SUITES, _CHECKOUT_SUITES):
        files = sorted(folder.glob("*.json")) if folder.is_dir() else []
        files = [f for f in files if _is_suite_file(f)]
        if files:
            return files
    return []


def _is_suite_file(path: pathlib.Path) -> bool:
    try:
        return json.loads(path.read_text()).get("format") == "demogym-benchmark-suite"
    except (OSError, ValueError, AttributeError):
        return False


@dataclasses.dataclass
class Split:
    """L labels as n = ceil(L / M) episodes of floor(L / n) steps (the C++ cell's split)."""
    episodes: int
    steps: int

    @property
    def labels(self) -> int:
        return self.episodes * self.steps


def split_labels(labels: int, max_steps: int, what: str = "demonstrations") -> Split:
    if isinstance(labels, bool) or not isinstance(labels, numbers.Integral) or labels < 1 or \
            max_steps < 1:
        raise ValueError(f"{what}: a budget of {labels!r} labels leaves none for this "
                         "collection; give a whole number of labels >= 1")
    labels = int(labels)
    episodes = -(-labels // max_steps)
    return Split(episodes, labels // episodes)


def max_steps(duration_s: float, dt: float) -> int:
    """The C++ MaxSteps: floor(duration / dt + 1e-9) control periods."""
    return int(round(math.floor(duration_s / dt + 1e-9)))


@dataclasses.dataclass
class Axis:
    """A robustness axis: one env option swept over fixed values."""
    name: str
    option: str
    values: List[Any]


@dataclasses.dataclass
class Robustness:
    budget_index: int
    protocol: str
    axes: List[Axis]


@dataclasses.dataclass
class Task:
    """One task of a suite (its entry in the suite file)."""
    name: str
    env_id: str
    teacher: str
    teacher_options: Dict[str, Any]
    env_options: Dict[str, Any]  # collection: noise and all
    init: str
    episode_duration_s: float
    train: Dict[str, Any]
    budgets: List[int]
    protocols: List[str]
    learner_overrides: Dict[str, Any]
    robustness: Optional[Robustness] = None
    suite_name: str = ""
    suite_version: str = ""
    document: Dict[str, Any] = dataclasses.field(default_factory=dict)
    _specs: Dict[Tuple[str, str], EnvSpec] = dataclasses.field(default_factory=dict, repr=False)

    @property
    def execution_options(self) -> Dict[str, Any]:
        """The env options policies are scored with: the collection's
        without the actuator disturbance (docs/design.md §8)."""
        return {k: v for k, v in self.env_options.items() if k not in _COLLECTION_ONLY}

    def axis(self, name: str) -> Axis:
        axes = self.robustness.axes if self.robustness else []
        for a in axes:
            if a.name == name:
                return a
        raise ValueError(f"task {self.name} has no robustness axis '{name}'; its axes: "
                         f"{', '.join(a.name for a in axes) or 'none'}")

    def axis_options(self, axis: str, value: Any) -> Dict[str, Any]:
        """The execution options with the axis's one option replaced by `value`."""
        a = self.axis(axis)
        options = self.execution_options
        options[a.option] = value
        return options

    def spec(self, endpoint: Optional[str] = None,
             timeout_s: float = DEFAULT_TIMEOUT_S) -> EnvSpec:
        """The env's spec as the server lists it (dt, names, dims)."""
        with Client(endpoint, timeout_s) as client:
            key = (client.endpoint, self.env_id)
            if key not in self._specs:
                self._specs[key] = client.env_spec(self.env_id)
            return self._specs[key]

    def make(self, endpoint: Optional[str] = None, collection: bool = False,
             **overrides: Any) -> Any:
        """A RemoteEnv with the task's execution options (collection=True:
        the collection's, actuator disturbance included), `overrides` on top."""
        from demogym.envs import RemoteEnv
        options = dict(self.env_options if collection else self.execution_options)
        options.update(overrides)
        return RemoteEnv(self.env_id, endpoint=endpoint, **options)

    def make_vec(self, num_envs: int, endpoint: Optional[str] = None, collection: bool = False,
                 **overrides: Any) -> Any:
        """A RemoteVectorEnv of num_envs envs with the task's options (as make)."""
        from demogym.envs import RemoteVectorEnv
        options = dict(self.env_options if collection else self.execution_options)
        options.update(overrides)
        return RemoteVectorEnv(self.env_id, num_envs, endpoint=endpoint, **options)

    def split(self, labels: int, duration_s: Optional[float] = None,
              endpoint: Optional[str] = None, what: str = "demonstrations") -> Split:
        """How `labels` teacher labels are collected: n = ceil(L / M)
        episodes of floor(L / n) steps, M the episode length in steps."""
        dt = self.spec(endpoint).dt
        return split_labels(labels, max_steps(duration_s or self.episode_duration_s, dt), what)

    def collect(self, labels: int, seed: int = 0, endpoint: Optional[str] = None,
                init: Optional[str] = None, duration_s: Optional[float] = None,
                policy: Any = None, beta: float = 1.0, options: Optional[Mapping[str, Any]] = None,
                timeout_s: float = DEFAULT_TIMEOUT_S) -> Any:
        """At most `labels` teacher-labelled steps as a demogym.Dataset:
        the task's teacher from its init mode under its collection options
        (`options` on top), split as the C++ cell does; episode k seeded
        seed + k. With `policy` and beta < 1 the pupil acts in the loop
        (demogym.collect's DAgger form) and the teacher still labels."""
        from demogym.data.datasets import collect
        s = self.split(labels, duration_s, endpoint)
        env_options = dict(self.env_options)
        env_options.update(options or {})
        dt = self.spec(endpoint).dt
        data = collect(self.env_id, self.teacher, s.episodes, seed=seed,
                       init=init or self.init, duration_s=s.steps * dt,
                       teacher_options=self.teacher_options or None, endpoint=endpoint,
                       timeout_s=timeout_s, progress=False, policy=policy, beta=beta,
                       dataset_id=f"demogym/benchmark-{self.name}-v0", **env_options)
        if data.total_steps > labels:  # the server's count, checked
            raise RuntimeError(f"{self.name}: the server returned {data.total_steps} labels "
                               f"for a collection of at most {labels}")
        return data

    def evaluate(self, policy: Any, protocol: str = "grid36", axis: Optional[str] = None,
                 value: Any = None, endpoint: Optional[str] = None,
                 timeout_s: float = DEFAULT_TIMEOUT_S,
                 vectorized: Optional[bool] = True) -> Dict[str, Any]:
        """`policy` (an MlpPolicy or a callable (n, obs_dim) -> (n, act_dim))
        scored client-side on `protocol` with the task's execution options,
        or on a robustness axis's step (axis=NAME, value=V): run.json's
        evaluation entry {"episodes", "successes", "success_rate",
        "per_episode"} (demogym.benchmark.evaluation)."""
        from demogym.benchmark.evaluation import run_protocol
        if (axis is None) != (value is None):
            raise ValueError("give a robustness step as axis=NAME and value=V, both or neither")
        options = self.execution_options if axis is None else self.axis_options(axis, value)
        return run_protocol(policy, self.env_id, options, protocol, endpoint,
                            timeout_s=timeout_s, vectorized=vectorized)

    def __repr__(self) -> str:
        return (f"Task({self.name!r}: {self.env_id}, teacher {self.teacher}, {self.init} starts, "
                f"budgets {self.budgets}, protocols {self.protocols})")


@dataclasses.dataclass
class Suite:
    name: str
    version: str
    description: str
    seeds: int
    seed_stride: int
    primary_protocol: str
    quick: Dict[str, Any]
    learners: List[Dict[str, Any]]
    tasks: List[Task]
    document: Dict[str, Any]
    source: str

    def task(self, name: str) -> Task:
        for t in self.tasks:
            if t.name == name:
                return t
        raise ValueError(f"suite {self.name} has no task '{name}'; its tasks: "
                         f"{', '.join(t.name for t in self.tasks)}")

    def seed(self, index: int) -> int:
        """Run i's seed, as the C++ cells: i * seed_stride."""
        return index * self.seed_stride

    def __repr__(self) -> str:
        return (f"Suite({self.name!r} version {self.version}: tasks "
                f"{[t.name for t in self.tasks]}, {self.seeds} seeds)")


def _fail(source: str, field: str, what: str) -> None:
    raise ValueError(f"{source}: {field}: {what}")


def _robustness(t: Mapping[str, Any], budgets: int, source: str,
                field: str) -> Optional[Robustness]:
    r = t.get("robustness")
    if r is None:
        return None
    if not isinstance(r, dict):
        _fail(source, field, "must be an object")
    index = r.get("budget_index", budgets - 1)
    if not isinstance(index, int) or not 0 <= index < budgets:
        _fail(source, field + ".budget_index", f"must be a budget index in 0..{budgets - 1}")
    axes = []
    for a in r.get("axes", []):
        if not isinstance(a, dict) or not all(k in a for k in ("name", "option", "values")):
            _fail(source, field + ".axes", "each axis needs name, option and values")
        if not isinstance(a["values"], list) or not a["values"]:
            _fail(source, f"{field}.axes.{a['name']}.values", "must be a non-empty list")
        axes.append(Axis(str(a["name"]), str(a["option"]), list(a["values"])))
    return Robustness(index, str(r.get("protocol", "grid36")), axes)


def parse_suite(document: Mapping[str, Any], source: str = "the suite") -> Suite:
    """A Suite from a suite document; ValueError naming the field."""
    if not isinstance(document, dict) or document.get("format") != "demogym-benchmark-suite":
        _fail(source, "format", 'must be "demogym-benchmark-suite"')
    for key in ("name", "version", "learners", "tasks"):
        if key not in document:
            _fail(source, key, "missing")
    doc = copy.deepcopy(dict(document))
    tasks = []
    for t in doc["tasks"]:
        name = t.get("name")
        f = f"tasks.{name}"
        for key in ("name", "env_id", "teacher", "episode_duration_s", "train", "budgets",
                    "protocols"):
            if key not in t:
                _fail(source, f"{f}.{key}", "missing")
        budgets = t["budgets"]
        if not budgets or any(not isinstance(b, int) or b < 1 for b in budgets) or \
                any(b <= a for a, b in zip(budgets, budgets[1:])):
            _fail(source, f + ".budgets", "must be an ascending list of label counts >= 1")
        if t.get("init", "fixed") not in ("fixed", "random"):
            _fail(source, f + ".init", "must be fixed or random")
        tasks.append(Task(
            name=name, env_id=t["env_id"], teacher=t["teacher"],
            teacher_options=dict(t.get("teacher_options", {})),
            env_options=dict(t.get("env_options", {})), init=t.get("init", "fixed"),
            episode_duration_s=float(t["episode_duration_s"]), train=dict(t["train"]),
            budgets=list(budgets), protocols=list(t["protocols"]),
            learner_overrides=dict(t.get("learners", {})),
            robustness=_robustness(t, len(budgets), source, f + ".robustness"),
            suite_name=doc["name"], suite_version=doc["version"], document=t))
    return Suite(name=doc["name"], version=doc["version"],
                 description=doc.get("description", ""), seeds=int(doc.get("seeds", 5)),
                 seed_stride=int(doc.get("seed_stride", 1000)),
                 primary_protocol=doc.get("primary_protocol", "grid36"),
                 quick=dict(doc.get("quick", {})), learners=list(doc["learners"]), tasks=tasks,
                 document=doc, source=source)


def load_suite_file(path: PathLike) -> Suite:
    p = pathlib.Path(path)
    try:
        document = json.loads(p.read_text())
    except OSError as e:
        raise FileNotFoundError(f"cannot read the suite file {p}: {e.strerror}") from e
    except ValueError as e:
        raise ValueError(f"{p}: not valid JSON ({e})") from e
    return parse_suite(document, str(p))


def suite(name: str = DEFAULT_SUITE, suite_file: Optional[PathLike] = None) -> Suite:
    """A built-in suite by name (imitation-v1), or the suite in `suite_file`."""
    if suite_file is not None:
        return load_suite_file(suite_file)
    if isinstance(name, Suite):
        return name
    if pathlib.Path(str(name)).suffix == ".json" and pathlib.Path(str(name)).is_file():
        return load_suite_file(name)
    files = suite_files()
    known = []
    for f in files:
        s = load_suite_file(f)
        if s.name == name:
            return s
        known.append(s.name)
    if not files:
        raise FileNotFoundError(
            "no benchmark suite files: install demogym from a checkout (pip install "
            "./clients/python ships them) or give suite_file=PATH")
    raise ValueError(f"unknown suite '{name}'; built-in suites: {', '.join(known)} (or give "
                     "suite_file=FILE.json)")


def task(name: str, suite_name: str = DEFAULT_SUITE,
         suite_file: Optional[PathLike] = None) -> Task:
    """A task of a suite: demogym.benchmark.task("cartpole-home")."""
    return suite(suite_name, suite_file).task(name)
