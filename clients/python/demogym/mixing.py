"""DAgger's mixture policy with any Python pupil (Ross, Gordon & Bagnell
2011, Algorithm 3.1), run client-side: the twin of teachers/common/mixing.h
for a pupil the server cannot run (a numpy or torch network, any callable).

`demogym.collect(env_id, teacher=T, policy=f, beta=b, ...)` with a callable
`f` (observation (obs_dim,) -> action (act_dim,)) lands here. Episode k
(seed s + k) runs on one env made with label_with_teacher=T, so every Reset
and Step info carries the teacher's action for the returned observation
(the server resets the labelling teacher with the episode seed, as
Demonstrate does). At step t = 0..T-1

    u_t = teacher label of o_t   if U_t < beta,   f(o_t) otherwise,
    U_t ~ Uniform[0, 1) from numpy.random.default_rng(s + k),

one draw per step; f is called on every observation o_0..o_{T-1} whoever
acts, so a stateful pupil sees the whole history. The env's own streams are
the server-side episode's (same seed, same start, same options), hence
beta = 1 gives exactly the teacher-only episode, and beta = 0 the
pupil-only one when f computes what the server-side pupil computes; for
0 < beta < 1 the draws differ from the server's (its mixing stream is core
Rng, not numpy), so who acts when differs. The episodes have the fields of
the server-side ones (demogym.datasets.Episode, acted_by included).
"""
from __future__ import annotations

import math
import sys
import time
from typing import Any, Callable, List, Mapping, Optional, Tuple

import numpy as np

from demogym._proto import pb
from demogym.client import Client, EnvSpec, options_to_wire
from demogym.datasets import Episode
from demogym.envs import RemoteEnv
from demogym.errors import InvalidArgumentError, NotFoundError

Pupil = Callable[[np.ndarray], Any]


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


def _pupil_action(policy: Pupil, obs: np.ndarray, act_dim: int, where: str) -> np.ndarray:
    """The pupil's action as a finite (act_dim,) float64 array."""
    out = np.asarray(policy(obs.copy()), dtype=np.float64).reshape(-1)
    if out.size != act_dim:
        raise ValueError(f"policy returned {out.size} action values at {where}, expected "
                         f"{act_dim}")
    if not np.isfinite(out).all():
        raise ValueError(f"policy returned a non-finite action {out.tolist()} at {where}")
    return out


def _run_episode(env: RemoteEnv, policy: Pupil, beta: float, seed: int,
                 start: Optional[np.ndarray], index: int) -> Episode:
    """One episode of the mixture; see the module's docstring."""
    rng = np.random.default_rng(seed)
    act_dim = int(env.action_space.shape[0])
    obs, info = env.reset(seed=seed, options=None if start is None else {"initial_state": start})
    if "teacher_action" not in info:
        raise InvalidArgumentError("the env gives no teacher labels: make it with "
                                   "label_with_teacher")
    observations, states, labels = [obs], [info["state"]], [info["teacher_action"]]
    actions: List[np.ndarray] = []
    rewards: List[float] = []
    terminations: List[bool] = []
    truncations: List[bool] = []
    acted_by: List[int] = []
    initial_state = info["state"]
    done = False
    while not done:
        pupil = _pupil_action(policy, obs, act_dim, f"step {len(actions)} of episode {index}")
        teacher_acts = rng.random() < beta
        obs, reward, terminated, truncated, info = env.step(labels[-1] if teacher_acts else pupil)
        observations.append(obs)
        states.append(info["state"])
        labels.append(info["teacher_action"])
        actions.append(info["applied_action"])
        rewards.append(reward)
        terminations.append(terminated)
        truncations.append(truncated)
        acted_by.append(1 if teacher_acts else 0)
        done = terminated or truncated
    return Episode(
        observations=np.array(observations), actions=np.array(actions),
        rewards=np.array(rewards, dtype=np.float64),
        terminations=np.array(terminations, dtype=bool),
        truncations=np.array(truncations, dtype=bool), teacher_actions=np.array(labels),
        seed=seed, initial_state=initial_state,
        success=bool(info["success"]) if "success" in info else None,
        states=np.array(states), id=index, acted_by=np.array(acted_by, dtype=np.uint8))


def collect_client_side(env_id: str, teacher: str, policy: Pupil, beta: float, episodes: int,
                        seed: int, init: str, duration_s: float, env_options: Mapping[str, Any],
                        teacher_options: Optional[Mapping[str, Any]],
                        initial_states: Optional[np.ndarray], endpoint: Optional[str],
                        timeout_s: float, progress: bool) -> Tuple[List[Episode], EnvSpec]:
    """The episodes of a DAgger collect with a Python pupil (arguments checked
    by demogym.collect) and the env's spec."""
    beta = check_beta(beta)
    for name in ("max_episode_steps", "initial_states"):
        if name in env_options:
            raise InvalidArgumentError(f"collect sets '{name}' itself (from duration_s and init): "
                                       "drop the option")
    with Client(endpoint, timeout_s) as client:
        specs, _ = client.list_envs()
        if env_id not in specs:
            raise NotFoundError(f"unknown env id '{env_id}'; known envs: {', '.join(specs)}")
        dt = specs[env_id].dt
        starts = _starts(client, env_id, teacher, episodes, init, initial_states, env_options,
                         teacher_options, dt)
    result: List[Episode] = []
    started = last = time.monotonic()
    with RemoteEnv(env_id, endpoint=endpoint, timeout_s=timeout_s, label_with_teacher=teacher,
                   teacher_options=teacher_options,
                   max_episode_steps=episode_steps(duration_s, dt), **env_options) as env:
        for k, start in enumerate(starts):
            result.append(_run_episode(env, policy, beta, seed + k, start, k))
            now = time.monotonic()
            if progress and (now - last >= 1.0 or k + 1 == episodes):
                last = now
                print(f"demonstrate (client-side pupil): {k + 1}/{episodes} episodes "
                      f"({now - started:.1f} s)", file=sys.stderr, flush=True)
        spec = env.demogym_spec
    return result, spec
