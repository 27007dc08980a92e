"""DAgger's mixture policy with any Python pupil (Ross, Gordon & Bagnell
2011, Algorithm 3.1), run client-side: the twin of teachers/common/mixing.h
for a pupil the server cannot run (a numpy or torch network, any callable).

`demogym.collect(env_id, teacher=T, policy=f, beta=b, ...)` with a callable
`f` lands here. The job's episodes run together, episode k (seed s + k) on
env k of one vector env made with label_with_teacher=T (up to MAX_VECTOR
envs a handle), so every Reset and Step info carries the teacher's action
for the returned observation (the server resets each labelling teacher
with its episode seed, as Demonstrate does). `f` is called once a step: on
the batch (m, obs_dim) of the m episodes still running when it returns an
(m, act_dim) array, else on each observation (obs_dim,) -> (act_dim,)
(demogym._batching). At step t = 0..T-1

    u_t = teacher label of o_t   if U_t < beta,   f(o_t) otherwise,
    U_t ~ Uniform[0, 1) from numpy.random.default_rng(s + k),

one draw per step; f is called on every observation o_0..o_{T-1} whoever
acts, so a stateful pupil sees the whole history. The env's own streams are
the server-side episode's (same seed, same start, same options), hence
beta = 1 gives exactly the teacher-only episode, and beta = 0 the
pupil-only one when f computes what the server-side pupil computes; for
0 < beta < 1 the draws differ from the server's (its mixing stream is core
Rng, not numpy), so who acts when differs. The episodes have the fields of
the server-side ones (demogym.data.episode.Episode, acted_by included).
"""
from __future__ import annotations

import math
import sys
import time
from typing import Any, Callable, List, Mapping, Optional, Tuple

import numpy as np

from demogym._batching import BatchActor
from demogym._proto import pb
from demogym._options import options_to_wire
from demogym.client import Client
from demogym.specs import EnvSpec
from demogym.data.episode import Episode
from demogym.envs import RemoteVectorEnv
from demogym.errors import InvalidArgumentError, NotFoundError

Pupil = Callable[[np.ndarray], Any]
MAX_VECTOR = 1024  # envs of one vector handle of a client-side collect


def check_beta(beta: Any) -> float:
    """beta as a float in [0, 1]; InvalidArgumentError (a ValueError) naming
    beta otherwise."""
    try:
        value = float(beta)
    except (TypeError, ValueError):
        value = math.nan
    if isinstance(beta, bool) or not (math.isfinite(value) and 0.0 <= value <= 1.0):
        raise InvalidArgumentError(
            "beta must be a number in [0, 1] (the probability that the teacher's action is "
            f"executed at a step), got {beta!r}")
    return value


def episode_steps(duration_s: float, dt: float) -> int:
    """Control steps of an episode of duration_s, as the server's Demonstrate
    counts them: max(1, ceil(duration_s / dt - 1e-9))."""
    return max(1, math.ceil(duration_s / dt - 1e-9))


def _fixed_start(client: Client, env_id: str, teacher: str, env_options: Mapping[str, Any],
                 teacher_options: Optional[Mapping[str, Any]], dt: float) -> np.ndarray:
    """The task's nominal start (init 'fixed') for these options: the
    initial state of a one-step Demonstrate (the server does not publish
    FixedInitialState otherwise)."""
    d = pb.Demonstrate(env_id=env_id, teacher_id=teacher, episodes=1, seed=0,
                       init_mode=pb.Demonstrate.INIT_FIXED, duration_s=dt)
    options_to_wire(env_options, d.options)
    options_to_wire(teacher_options, d.teacher_options)
    reply = client.call("demonstrate", d)
    return np.array(reply.episodes[0].initial_state, dtype=np.float64)


def _starts(client: Client, env_id: str, teacher: str, episodes: int, init: str,
            initial_states: Optional[np.ndarray], env_options: Mapping[str, Any],
            teacher_options: Optional[Mapping[str, Any]], dt: float) -> List[Optional[np.ndarray]]:
    """Each episode's start state; None draws it from the task's distribution
    with the episode seed (init 'random')."""
    if init == "random":
        return [None] * episodes
    if init == "fixed":
        return [_fixed_start(client, env_id, teacher, env_options, teacher_options, dt)] * episodes
    assert initial_states is not None
    return [initial_states[0 if initial_states.shape[0] == 1 else k] for k in range(episodes)]


def _check_finite(actions: np.ndarray, indices: np.ndarray, step: int) -> None:
    bad = ~np.isfinite(actions).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(f"policy returned a non-finite action {actions[i].tolist()} at step "
                         f"{step} of episode {int(indices[i])}")


def _run_episodes(env: RemoteVectorEnv, actor: BatchActor, beta: float, seeds: List[int],
                  starts: List[Optional[np.ndarray]], first: int, steps: int) -> List[Episode]:
    """Episodes first.. of the mixture, one per env of `env`, stepped
    together: the pupil is called once a step on the observations of the
    episodes still running (see the module's docstring)."""
    n, act_dim = env.num_envs, actor.act_dim
    draws = np.stack([np.random.default_rng(s).random(steps) for s in seeds])  # (n, T)
    teacher_acts = draws < beta
    options = None if starts[0] is None else {"initial_states": np.stack(starts)}
    obs, info = env.reset(seed=seeds, options=options)
    if "teacher_action" not in info:
        raise InvalidArgumentError("the env gives no teacher labels: make it with "
                                   "label_with_teacher")
    obs_dim, state_dim = obs.shape[1], info["state"].shape[1]
    observations = np.empty((n, steps + 1, obs_dim))
    states = np.empty((n, steps + 1, state_dim))
    labels = np.empty((n, steps + 1, act_dim))
    actions = np.empty((n, steps, act_dim))
    rewards = np.empty((n, steps))
    terminations = np.zeros((n, steps), dtype=bool)
    truncations = np.zeros((n, steps), dtype=bool)
    observations[:, 0], states[:, 0], labels[:, 0] = obs, info["state"], info["teacher_action"]
    length = np.full(n, steps)
    success = np.zeros(n, dtype=bool)
    has_success = np.zeros(n, dtype=bool)
    running = np.ones(n, dtype=bool)
    command = np.zeros((n, act_dim))
    for t in range(steps):
        live = np.flatnonzero(running)
        pupil = actor(np.array(obs[live]))
        _check_finite(pupil, first + live, t)
        command[live] = np.where(teacher_acts[live, t, None], labels[live, t], pupil)
        obs, reward, terminated, truncated, info = env.step(command)
        observations[live, t + 1] = obs[live]
        states[live, t + 1] = info["state"][live]
        labels[live, t + 1] = info["teacher_action"][live]
        actions[live, t] = info["applied_action"][live]
        rewards[live, t] = reward[live]
        terminations[live, t], truncations[live, t] = terminated[live], truncated[live]
        ended = live[terminated[live] | truncated[live]]
        if ended.size:
            length[ended] = t + 1
            running[ended] = False
            if "success" in info:
                mask = info.get("_success", np.ones(n, dtype=bool))
                success[ended] = info["success"][ended] & mask[ended]
                has_success[ended] = mask[ended]
        if not running.any():
            break
    out = []
    for i in range(n):
        T = int(length[i])
        out.append(Episode(
            observations=observations[i, :T + 1].copy(), actions=actions[i, :T].copy(),
            rewards=rewards[i, :T].copy(), terminations=terminations[i, :T].copy(),
            truncations=truncations[i, :T].copy(), teacher_actions=labels[i, :T + 1].copy(),
            seed=seeds[i], initial_state=states[i, 0].copy(),
            success=bool(success[i]) if has_success[i] else None,
            states=states[i, :T + 1].copy(), id=first + i,
            acted_by=teacher_acts[i, :T].astype(np.uint8)))
    return out


def collect_client_side(env_id: str, teacher: str, policy: Pupil, beta: float, episodes: int,
                        seed: int, init: str, duration_s: float, env_options: Mapping[str, Any],
                        teacher_options: Optional[Mapping[str, Any]],
                        initial_states: Optional[np.ndarray], endpoint: Optional[str],
                        timeout_s: float, progress: bool,
                        vectorized: Optional[bool] = None) -> Tuple[List[Episode], EnvSpec]:
    """The episodes of a DAgger collect with a Python pupil (arguments checked
    by demogym.collect) and the env's spec. The episodes run together in
    vector envs of up to the server's max_batch (and MAX_VECTOR) envs."""
    for name in ("max_episode_steps", "initial_states"):
        if name in env_options:
            raise InvalidArgumentError(f"collect sets '{name}' itself (from duration_s and init): "
                                       "drop the option")
    with Client(endpoint, timeout_s) as client:
        specs, limits = client.list_envs()
        if env_id not in specs:
            raise NotFoundError(f"unknown env id '{env_id}'; known envs: {', '.join(specs)}")
        dt = specs[env_id].dt
        starts = _starts(client, env_id, teacher, episodes, init, initial_states, env_options,
                         teacher_options, dt)
    steps = episode_steps(duration_s, dt)
    chunk = max(1, min(episodes, MAX_VECTOR, limits.max_batch, limits.max_envs_per_client))
    actor = BatchActor(policy, specs[env_id].act_dim, vectorized)
    result: List[Episode] = []
    started = time.monotonic()
    spec: Optional[EnvSpec] = None
    for first in range(0, episodes, chunk):
        n = min(chunk, episodes - first)
        with RemoteVectorEnv(env_id, n, endpoint=endpoint, timeout_s=timeout_s,
                             label_with_teacher=teacher, teacher_options=teacher_options,
                             max_episode_steps=steps, **env_options) as env:
            result.extend(_run_episodes(env, actor, beta, [seed + first + i for i in range(n)],
                                        starts[first:first + n], first, steps))
            spec = env.demogym_spec
        if progress:
            print(f"demonstrate (client-side pupil): {len(result)}/{episodes} episodes "
                  f"({time.monotonic() - started:.1f} s)", file=sys.stderr, flush=True)
    assert spec is not None
    return result, spec
