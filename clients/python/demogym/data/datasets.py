"""Demonstrations: `collect` (the server's Demonstrate call) and
`load_dataset` / `Dataset.save` (Minari's on-disk layout, docs/design.md §6)."""
from __future__ import annotations

import ctypes
import dataclasses
import json
import math
import os
import pathlib
import shutil
import sys
import time
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from demogym._proto import pb
from demogym._options import options_to_wire
from demogym.client import DEFAULT_TIMEOUT_S, Client
from demogym.specs import EnvSpec, spec_from_wire
from demogym.errors import InvalidArgumentError, NotFoundError
from demogym.job_options import env_options as job_env_options
from demogym.job_options import with_observation_convention
from demogym.data.episode import Episode, episode_from_wire
from demogym.data.features import (compute_features, episode_features, history_steps,
                                   parse_features, parse_history_features)
from demogym.data.mixing import check_beta, collect_client_side
from demogym.registration import BUILTIN_ENVS, env_spec_json
from demogym.spaces import box_from_minari, box_to_minari

MINARI_VERSION = "0.5.1"  # the layout version learners/dataset.cc writes
PathLike = Union[str, os.PathLike]


@dataclasses.dataclass
class Dataset:
    """A Minari-layout dataset in memory. `metadata` is the content of
    data/metadata.json (with the 'demogym' provenance: env options, teacher,
    observation_names, ...)."""
    dataset_id: str
    env_id: str
    observation_space: Any
    action_space: Any
    metadata: Dict[str, Any]
    episodes: List[Episode]

    @property
    def total_episodes(self) -> int:
        return len(self.episodes)

    @property
    def total_steps(self) -> int:
        return sum(e.steps for e in self.episodes)

    @property
    def observation_names(self) -> List[str]:
        return list(self.metadata.get("demogym", {}).get("observation_names", []))

    @property
    def action_names(self) -> List[str]:
        return list(self.metadata.get("demogym", {}).get("action_names", []))

    def __len__(self) -> int:
        return len(self.episodes)

    def __repr__(self) -> str:
        """A short summary: id, env, episodes, steps, shapes and names, the
        collection's teacher and env options (never the arrays)."""
        prov = self.metadata.get("demogym", {}) if isinstance(self.metadata, dict) else {}
        obs_shape = tuple(getattr(self.observation_space, "shape", ()))
        act_shape = tuple(getattr(self.action_space, "shape", ()))
        names = lambda ns: f" [{', '.join(ns)}]" if ns else ""  # noqa: E731
        lines = [f"Dataset {self.dataset_id!r}: env {self.env_id or '?'}, "
                 f"{self.total_episodes} episodes, {self.total_steps} steps",
                 f"  observations {obs_shape}{names(self.observation_names)}, "
                 f"actions {act_shape}{names(self.action_names)}"]
        source = [f"{k} {prov[k]}" for k in ("teacher", "init", "duration_s", "beta")
                  if k in prov]
        if source:
            lines.append("  " + ", ".join(source))
        options = prov.get("env_options")
        if options:
            lines.append("  options " + ", ".join(f"{k}={v}" for k, v in sorted(options.items())))
        return "\n".join(lines)

    __str__ = __repr__

    def __iter__(self) -> Any:
        return iter(self.episodes)

    def __getitem__(self, i: int) -> Episode:
        return self.episodes[i]

    def to_transitions(self, inputs: Optional[Sequence[str]] = None,
                       target: str = "applied") -> Tuple[np.ndarray, np.ndarray]:
        """(obs (N, d), acts (N, act_dim)) for behavioural cloning: rows
        0..T-1 of every episode's observations with the actions taken there
        (target 'applied', as seed 001 trains) or the teacher's clean actions
        ('teacher'). `inputs` picks named features (components or
        'sin(c)'/'cos(c)', optionally k steps back: 'c[-k]', read within each
        episode with its first observation repeated before it); None keeps
        the whole observation."""
        if target not in ("applied", "teacher"):
            raise ValueError(f"target must be 'applied' or 'teacher', got {target!r}")
        obs_dim = int(self.observation_space.shape[0])
        act_dim = int(self.action_space.shape[0])
        if not self.episodes:
            return np.zeros((0, obs_dim if inputs is None else len(inputs))), \
                np.zeros((0, act_dim))
        obs = np.concatenate([e.observations[:e.steps] for e in self.episodes])
        acts = np.concatenate([(e.actions if target == "applied" else
                                e.teacher_actions[:e.steps]) for e in self.episodes])
        if inputs is not None and history_steps(inputs) > 1:
            parsed = parse_history_features(inputs, self.observation_names)
            obs = np.concatenate([episode_features(e.observations[:e.steps], parsed)
                                  for e in self.episodes])
        elif inputs is not None:
            obs = compute_features(obs, parse_features(inputs, self.observation_names))
        return obs, acts

    def save(self, path: PathLike) -> None:
        """Writes the Minari layout to `path` atomically (learners/dataset.cc)."""
        write_dataset(path, self)


# ---------------------------------------------------------------- collect

def _default_dataset_id(env_id: str, teacher: str) -> str:
    """"CartPoleSwingUp-v0" + "bangbang-pd" -> "demogym/cartpoleswingup-bangbang-pd-v0"."""
    cut = env_id.rfind("-v")
    name = env_id[:cut] if cut >= 0 else env_id
    return f"demogym/{name.lower()}-{teacher}-v0"


def collect(env_id: str, teacher: str, episodes: int, out: Optional[PathLike] = None,
            seed: int = 0, init: str = "fixed", duration_s: float = 50.0,
            sensor_noise_deg: float = 0.0, actuator_noise_power: float = 0.0,
            actuator_noise_hold_s: float = 1.0, endpoint: Optional[str] = None,
            timeout_s: float = DEFAULT_TIMEOUT_S,
            teacher_options: Optional[Mapping[str, Any]] = None,
            initial_states: Optional[Any] = None, dataset_id: Optional[str] = None,
            episodes_per_request: int = 0, progress: bool = True, policy: Optional[Any] = None,
            beta: float = 1.0, force: bool = False, vectorized: Optional[bool] = None,
            **options: Any) -> Dataset:
    """Runs `teacher` server-side for `episodes` demonstrations (the
    Demonstrate call, split into requests within the server's limits, progress
    on stderr) and returns them as a Dataset; with `out`, also writes it there
    in Minari's layout, exactly as `demogym collect --out` does.

    Episode k is seeded seed + k. init: 'fixed' (the task's nominal start),
    'random' (its start distribution) or 'explicit' (`initial_states`: one
    state, or one per episode).

    DAgger (Ross, Gordon & Bagnell 2011): with `policy` the executed action at
    every step is the teacher's with probability `beta`, else the pupil's; the
    teacher labels every observation (teacher_actions) and each episode's
    `acted_by` says who acted. An MlpPolicy is sent to the server as the
    pupil (the draws come from the episode seed's own stream); any other
    callable (observation ndarray -> action ndarray: numpy, torch, ...) is run
    client-side over an env labelled by the teacher, with draws from
    numpy.random.default_rng(seed + k) (demogym.data.mixing). Without a policy beta
    must be 1. A callable pupil steps all the job's episodes together in one
    vector env and is given the batch of observations (n, obs_dim) once per
    step if it returns an (n, act_dim) array, else one observation at a time
    (`vectorized` as in demogym.evaluate).

    `out` is checked before anything is collected: its missing parent
    folders are created, the folder must be writable, and an existing
    non-empty `out` is refused unless force=True (then replaced atomically
    once the new dataset is complete)."""
    if out is not None:
        out = prepare_out(out, force)
    if isinstance(episodes, bool) or not isinstance(episodes, (int, np.integer)) or \
            not 1 <= episodes <= 100000:
        raise ValueError(f"episodes must be an int in 1..100000, got {episodes!r}")
    if not (duration_s > 0 and math.isfinite(duration_s)):
        raise ValueError(f"duration_s must be a positive number of seconds, got {duration_s}")
    modes = {"fixed": pb.Demonstrate.INIT_FIXED, "random": pb.Demonstrate.INIT_RANDOM,
             "explicit": pb.Demonstrate.INIT_EXPLICIT}
    if init not in modes:
        raise ValueError(f"init must be fixed, random or explicit, got {init!r}")
    states: Optional[np.ndarray] = None
    if init == "explicit":
        states = np.atleast_2d(np.asarray(initial_states, dtype=np.float64))
        if states.shape[0] not in (1, episodes):
            raise ValueError("init 'explicit' needs one initial state or one per episode")
    elif initial_states is not None:
        raise ValueError("initial_states are only read with init='explicit'")
    beta = check_beta(beta)  # here only; the server checks its Demonstrate again
    env_options = job_env_options(options, sensor_noise_deg=sensor_noise_deg,
                                  actuator_noise_power=actuator_noise_power,
                                  actuator_noise_hold_s=actuator_noise_hold_s)
    if getattr(policy, "observation_options", None):  # the pupil's convention (design.md §7.4)
        env_options = with_observation_convention(policy.observation_options, env_options,
                                                  getattr(policy, "source", "the pupil"))
    if policy is not None and not _is_mlp_policy(policy):
        if not callable(policy):
            raise TypeError("policy= takes an MlpPolicy (demogym.MlpPolicy, run server-side as "
                            "the pupil) or a callable observation -> action (run client-side); "
                            f"got {type(policy).__name__}")
        # a client-side pupil: over Make, not Demonstrate
        result, spec = collect_client_side(
            env_id, teacher, policy, beta, episodes, seed, init, duration_s, env_options,
            teacher_options, states, endpoint, timeout_s, progress, vectorized)
    else:
        result, spec = _collect_on_server(env_id, teacher, episodes, seed, modes[init],
                                          duration_s, env_options, teacher_options, states,
                                          _pupil_to_wire(policy), beta, endpoint, timeout_s,
                                          episodes_per_request, progress)
    assert spec is not None
    provenance = {
        "env_id": env_id, "env_options": env_options, "teacher": teacher,
        "teacher_options": dict(teacher_options or {}), "episodes": episodes, "seed": seed,
        "init": init, "duration_s": float(duration_s), "dt": spec.dt,
        # the env's own episode length (Demonstrate's spec has the duration's)
        "max_episode_steps": BUILTIN_ENVS.get(env_id),
        "observation_names": spec.observation_names, "action_names": spec.action_names,
        "state_names": spec.state_names}
    if policy is not None:
        provenance["beta"] = beta
        provenance["pupil"] = policy.to_dict() if _is_mlp_policy(policy) else {
            "callable": getattr(policy, "__qualname__", type(policy).__qualname__),
            "run": "client-side"}
    dataset = Dataset(dataset_id=dataset_id or _default_dataset_id(env_id, teacher),
                      env_id=env_id, observation_space=spec.observation_space,
                      action_space=spec.action_space, metadata={}, episodes=result)
    dataset.metadata = _metadata(dataset, provenance)
    if out is not None:
        write_dataset(out, dataset)
    return dataset


def _collect_on_server(env_id: str, teacher: str, episodes: int, seed: int, init_mode: Any,
                       duration_s: float, env_options: Mapping[str, Any],
                       teacher_options: Optional[Mapping[str, Any]],
                       states: Optional[np.ndarray], pupil: Optional[Any], beta: float,
                       endpoint: Optional[str], timeout_s: float, episodes_per_request: int,
                       progress: bool) -> Tuple[List[Episode], EnvSpec]:
    """collect's episodes from the server's Demonstrate, split into requests
    within its limits, and the env's spec."""
    with Client(endpoint, timeout_s) as client:
        specs, limits = client.list_envs()
        if env_id not in specs:
            raise NotFoundError(f"unknown env id '{env_id}'; known envs: {', '.join(specs)}")
        spec0 = specs[env_id]
        # episodes per request: within --max-episodes and the message size
        values_per_step = spec0.obs_dim + 2.0 * spec0.act_dim + 1 + spec0.state_dim + 0.25 + \
            (0.125 if pupil is not None else 0.0)  # acted_by
        episode_bytes = 8.0 * values_per_step * math.ceil(duration_s / spec0.dt)
        chunk = int(episodes_per_request)
        if chunk <= 0:
            share = 0.25 if client.num_servers > 1 else 0.5  # 2 in flight per server
            by_size = int(share * limits.max_message_bytes / episode_bytes)
            chunk = min(max(by_size, 1), limits.max_episodes, max(2 * max(1, limits.threads), 4))
        chunk = max(1, min(chunk, limits.max_episodes))

        servers = client.num_servers
        if servers > 1 and episodes_per_request <= 0:  # every server works (§11.10)
            chunk = min(chunk, max(1, math.ceil(episodes / (2 * servers))))
        spec: Optional[EnvSpec] = None
        result: List[Episode] = []
        start = time.monotonic()
        firsts = list(range(0, episodes, chunk))

        def build(i: int) -> Any:
            first = firsts[i]
            n = min(chunk, episodes - first)
            d = pb.Demonstrate(env_id=env_id, teacher_id=teacher, episodes=n, seed=seed,
                               init_mode=init_mode, duration_s=duration_s,
                               first_episode=first)
            options_to_wire(env_options, d.options)
            options_to_wire(teacher_options, d.teacher_options)
            if pupil is not None:
                d.pupil.CopyFrom(pupil)
            if pupil is not None or beta != 1.0:
                d.beta = beta
            if states is not None:
                rows = states if states.shape[0] == 1 else states[first:first + n]
                d.initial_states.extend(pb.State(values=r.tolist()) for r in rows)
            return d

        def on_reply(i: int, reply: Any, server: int) -> None:
            nonlocal spec
            if spec is None:
                spec = spec_from_wire(reply.spec)
            for e in reply.episodes:
                result.append(episode_from_wire(e, spec.obs_dim, spec.act_dim, spec.state_dim,
                                                len(result)))
            if progress:
                where = f" from {client.server_endpoint(server)}" if servers > 1 else ""
                print(f"demonstrate: {len(result)}/{episodes} episodes "
                      f"({time.monotonic() - start:.1f} s){where}", file=sys.stderr, flush=True)

        client.call_spread(
            "demonstrate", len(firsts), build,
            lambda i: client.timeout_s + min(chunk, episodes - firsts[i]) * duration_s / 100.0,
            on_reply)
    assert spec is not None
    return result, spec


def _is_mlp_policy(policy: Any) -> bool:
    """An MlpPolicy (or alike: to_wire and to_dict), run server-side as the pupil."""
    return all(callable(getattr(policy, name, None)) for name in ("to_wire", "to_dict"))


def _pupil_to_wire(policy: Optional[Any]) -> Optional[Any]:
    """The pupil of a server-side DAgger collect as a demogym.v1.Mlp (an
    MlpPolicy's to_wire()); None without one."""
    return None if policy is None else policy.to_wire()


def _metadata(d: Dataset, provenance: Mapping[str, Any]) -> Dict[str, Any]:
    """metadata.json as learners/dataset.cc writes it."""
    prov = dict(provenance)
    prov["env_id"] = d.env_id
    meta = {
        "dataset_id": d.dataset_id, "total_episodes": d.total_episodes,
        "total_steps": d.total_steps, "data_format": "hdf5",
        "observation_space": box_to_minari(d.observation_space),
        "action_space": box_to_minari(d.action_space), "minari_version": MINARI_VERSION,
        "author": "demogym", "algorithm_name": prov.get("teacher", "teacher"), "demogym": prov}
    if "env_options" in prov:  # Gymnasium's EnvSpec, for Minari's recover_environment()
        meta["env_spec"] = meta["eval_env_spec"] = env_spec_json(
            d.env_id, prov["env_options"], prov.get("max_episode_steps"))
    return meta


# ---------------------------------------------------------------- on disk

def _json_value(v: Any) -> Any:
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (np.floating, np.integer, np.bool_)):
        return v.item()
    raise TypeError(f"{type(v).__name__} is not JSON serializable")


def _write_hdf5(file: pathlib.Path, d: Dataset) -> None:
    import h5py  # here, not at import: `import demogym` stays light (docs/design.md §3.8)
    with h5py.File(file, "w") as f:
        for i, e in enumerate(d.episodes):
            g = f.create_group(f"episode_{i}")
            g.create_dataset("observations", data=np.asarray(e.observations, dtype=np.float64))
            g.create_dataset("actions", data=np.asarray(e.actions, dtype=np.float64))
            g.create_dataset("rewards", data=np.asarray(e.rewards, dtype=np.float64))
            g.create_dataset("terminations", data=np.asarray(e.terminations, dtype=bool))
            g.create_dataset("truncations", data=np.asarray(e.truncations, dtype=bool))
            infos = g.create_group("infos")
            infos.create_dataset("teacher_action",
                                 data=np.asarray(e.teacher_actions, dtype=np.float64))
            if e.acted_by is not None:
                infos.create_dataset("acted_by", data=np.asarray(e.acted_by, dtype=np.uint8))
            g.attrs["id"] = np.int64(i)
            g.attrs["total_steps"] = np.int64(e.steps)
            g.attrs["seed"] = np.int64(e.seed) if e.seed < 2**63 else np.uint64(e.seed)
            g.attrs["initial_state"] = np.asarray(e.initial_state, dtype=np.float64)
            g.attrs["success"] = np.int8(bool(e.success))


def _fsync(path: pathlib.Path) -> None:
    with open(path, "rb") as f:
        os.fsync(f.fileno())


def _exchange(a: pathlib.Path, b: pathlib.Path) -> bool:
    """renameat2(RENAME_EXCHANGE): swaps two paths atomically (Linux)."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    return renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0


def prepare_out(path: PathLike, force: bool = False) -> pathlib.Path:
    """Checks, before any work, that a dataset can be written at `path`:
    creates its missing parent folders, refuses a file of that name and an
    existing non-empty folder (unless `force`), and proves the parent
    writable by creating and removing a file there. InvalidArgumentError
    names the path and the fix. Returns the absolute path."""
    target = pathlib.Path(os.path.abspath(path))
    if target.exists() and not target.is_dir():
        raise InvalidArgumentError(f"cannot write dataset {target}: a file of that name exists; "
                                   "choose another out")
    if target.is_dir() and any(target.iterdir()) and not force:
        what = "a dataset" if (target / "data" / "metadata.json").is_file() else "files"
        raise InvalidArgumentError(f"{target} already holds {what}; pass force=True to replace "
                                   "it, or choose another out")
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        probe = target.parent / f".{target.name}.write-test-{os.getpid()}"
        probe.touch()
        probe.unlink()
    except OSError as e:
        raise InvalidArgumentError(f"cannot write dataset {target}: {e.strerror or e} "
                                   f"({e.filename or target.parent}); choose a writable "
                                   "folder") from e
    return target


def write_dataset(path: PathLike, d: Dataset) -> None:
    """Writes `d` as DIR/data/main_data.hdf5 + metadata.json, atomically: a
    sibling temp directory swapped in, so a crash leaves the previous complete
    dataset or none."""
    target = pathlib.Path(os.path.abspath(path))
    parent = target.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise InvalidArgumentError(f"cannot write dataset {target}: cannot create {parent}: "
                                   f"{e.strerror or e}") from e
    if target.exists() and not target.is_dir():
        raise InvalidArgumentError(f"cannot write dataset {target}: a file of that name exists "
                                   "and is not a dataset directory")
    for stale in parent.glob(target.name + ".partial-*"):
        shutil.rmtree(stale, ignore_errors=True)
    temp = parent / f"{target.name}.partial-{os.getpid()}"
    shutil.rmtree(temp, ignore_errors=True)
    (temp / "data").mkdir(parents=True)
    try:
        metadata = dict(d.metadata) if d.metadata else _metadata(d, {"env_id": d.env_id})
        metadata["total_episodes"] = d.total_episodes
        metadata["total_steps"] = d.total_steps
        _write_hdf5(temp / "data" / "main_data.hdf5", d)
        with open(temp / "data" / "metadata.json", "w") as f:
            f.write(json.dumps(metadata, indent=2, sort_keys=True, default=_json_value) + "\n")
        _fsync(temp / "data" / "main_data.hdf5")
        _fsync(temp / "data" / "metadata.json")
    except BaseException:
        shutil.rmtree(temp, ignore_errors=True)
        raise
    if target.exists():
        if not _exchange(temp, target):
            # no renameat2: move the old one aside, then the new one in
            old = parent / f"{target.name}.partial-{os.getpid()}-old"
            os.rename(target, old)
            os.rename(temp, target)
            temp = old
        shutil.rmtree(temp, ignore_errors=True)  # now holds the old dataset
    else:
        os.rename(temp, target)


def load_dataset(path: PathLike) -> Dataset:
    """Reads a Minari-layout dataset (as `demogym collect` writes it)."""
    root = pathlib.Path(path)
    data = root / "data"
    if not root.is_dir():
        raise NotFoundError(f"dataset directory {root} does not exist (demogym collect writes one)")
    if not (data / "metadata.json").is_file() or not (data / "main_data.hdf5").is_file():
        raise InvalidArgumentError(f"{root} is not a Minari-layout dataset: expected "
                                   "data/metadata.json and data/main_data.hdf5")
    try:
        metadata = json.loads((data / "metadata.json").read_text())
        observation_space = box_from_minari(metadata["observation_space"])
        action_space = box_from_minari(metadata["action_space"])
        dataset_id = str(metadata["dataset_id"])
    except (ValueError, KeyError, TypeError) as e:
        raise InvalidArgumentError(f"{data / 'metadata.json'} is not valid Minari metadata: "
                                   f"{e}") from e
    obs_dim, act_dim = int(observation_space.shape[0]), int(action_space.shape[0])
    episodes: List[Episode] = []
    import h5py  # here, not at import: `import demogym` stays light (docs/design.md §3.8)
    with h5py.File(data / "main_data.hdf5", "r") as f:
        count = int(metadata.get("total_episodes", len(f.keys())))
        for i in range(count):
            name = f"episode_{i}"
            if name not in f:
                raise InvalidArgumentError(f"{root}: metadata lists {count} episodes but {name} "
                                           "is missing")
            g = f[name]
            obs = np.asarray(g["observations"][()], dtype=np.float64).reshape(-1, obs_dim)
            acts = np.asarray(g["actions"][()], dtype=np.float64).reshape(-1, act_dim)
            if obs.shape[0] != acts.shape[0] + 1:
                raise InvalidArgumentError(
                    f"{root}: {name} has observations {obs.shape} and actions {acts.shape}; "
                    "expected (T+1) x obs_dim and T x act_dim")
            if "infos" in g and "teacher_action" in g["infos"]:
                teacher = np.asarray(g["infos"]["teacher_action"][()],
                                     dtype=np.float64).reshape(-1, act_dim)
            else:
                teacher = np.full((obs.shape[0], act_dim), np.nan)
            acted_by: Optional[np.ndarray] = None
            if "infos" in g and "acted_by" in g["infos"]:
                acted_by = np.asarray(g["infos"]["acted_by"][()], dtype=np.uint8).ravel()
                if acted_by.shape[0] != acts.shape[0]:
                    raise InvalidArgumentError(
                        f"{root}: {name} has {acted_by.shape[0]} infos/acted_by entries for "
                        f"{acts.shape[0]} steps; expected one per step")
            attrs = g.attrs
            episodes.append(Episode(
                observations=obs, actions=acts,
                rewards=np.asarray(g["rewards"][()], dtype=np.float64).ravel(),
                terminations=np.asarray(g["terminations"][()], dtype=bool),
                truncations=np.asarray(g["truncations"][()], dtype=bool),
                teacher_actions=teacher,
                seed=int(attrs["seed"]) if "seed" in attrs else 0,
                initial_state=np.asarray(attrs.get("initial_state", []), dtype=np.float64),
                success=bool(attrs["success"]) if "success" in attrs else None,
                id=int(attrs.get("id", i)), acted_by=acted_by))
    env_id = str(metadata.get("demogym", {}).get("env_id", ""))
    return Dataset(dataset_id=dataset_id, env_id=env_id, observation_space=observation_space,
                   action_space=action_space, metadata=metadata, episodes=episodes)
