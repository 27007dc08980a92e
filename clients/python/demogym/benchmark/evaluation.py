"""A benchmark protocol run client-side for any callable policy
(docs/design.md §8.8): all the protocol's episodes in one vector env, two
double-buffered halves when their count is even (one half stepping while
the callable runs on the other: demogym.double_buffer, §3.8), else one
handle; one Reset with per-env seeds (and grid36's start states), then
Steps until every env's episode is over, the callable called once per
half-step on the half's (n / 2, obs_dim) batch. The episodes, seeds and
per-episode fields are those of the server's Evaluate (grid36: the env's
execution grid, episode k seeded seed + k; random:N,S: episode k seeded
S + k from the start distribution), so an MlpPolicy gets the same outcomes
either way.

The step loop touches only what the outcome needs: the observations and the
terminated/truncated flags of every reply; the Info records (true state,
success) are read only for an env whose episode just ended, from its half's
last `window` replies kept (the success window of final_window_mean)."""
from __future__ import annotations

import collections
from typing import Any, Callable, Deque, Dict, List, Mapping, Optional, Union

import numpy as np

from demogym._batching import BatchActor
from demogym.client import DEFAULT_TIMEOUT_S, Client
from demogym.double_buffer import DoubleBuffer, halves, is_stateful
from demogym.envs import RemoteVectorEnv
from demogym.learning.policies import MlpPolicy, _parse_protocol, with_observation_convention

EVALUATION_SEED = 1000000  # the server's Evaluate default (fresh sensor-noise seeds)

# the per-episode fields of run.json (experiments/imitation.cc OutcomesToJson)
PER_EPISODE_FIELDS = ("index", "seed", "initial_state", "success", "terminated", "steps",
                      "final_window_mean")

Policy = Union[MlpPolicy, Callable[[np.ndarray], Any]]


def run_protocol(policy: Policy, env_id: str, options: Mapping[str, Any],
                 protocol: str = "grid36", endpoint: Optional[str] = None,
                 seed: int = EVALUATION_SEED, timeout_s: float = DEFAULT_TIMEOUT_S,
                 vectorized: Optional[bool] = True) -> Dict[str, Any]:
    """Runs `protocol` on `env_id` made with exactly `options`, `policy`
    computing every action here. Returns {"episodes", "successes",
    "success_rate", "per_episode": [{index, seed, initial_state, success,
    terminated, steps, final_window_mean}]}: run.json's evaluation entry.

    `policy`: an MlpPolicy (bound to the env's observation names, its
    observation convention applied to the options) or a callable on an
    (n, obs_dim) float64 batch returning (n, act_dim). vectorized=True (the
    default) always passes the batch; None probes it as demogym.evaluate
    does (a per-observation callable then works, slowly)."""
    parsed = _parse_protocol(protocol)
    env_options = dict(options)
    if isinstance(policy, MlpPolicy):
        env_options = with_observation_convention(policy.observation_options, env_options,
                                                  policy.source)
        if policy.env_id and policy.env_id != env_id:
            raise ValueError(f"the policy was trained on {policy.env_id}, not {env_id}; "
                             f"evaluate it on {policy.env_id}")
    with Client(endpoint, timeout_s) as client:
        n = 36 if parsed is None else parsed[0]
        env = RemoteVectorEnv(env_id, n, endpoint=client.endpoint, timeout_s=timeout_s,
                              batch_size=halves(n, is_stateful(policy)), **env_options)
        try:
            spec = env.demogym_spec  # made with the options: its grid is theirs
            if isinstance(policy, MlpPolicy):
                policy.bind(spec)
            if parsed is None:
                starts = np.stack([np.asarray(s, dtype=np.float64) for s in spec.execution_grid]) \
                    if spec.execution_grid else None
                if starts is None or starts.shape[0] != n:
                    raise NotImplementedError(f"{env_id} has no 36-state execution grid; use a "
                                              "random:N,SEED protocol")
                seeds = [seed + k for k in range(n)]
            else:
                starts, seeds = None, [parsed[1] + k for k in range(n)]
            window_s = env_options.get("success_window_s", spec.options.get("success_window_s"))
            window = max(1, int(round(float(window_s) / spec.dt))) if window_s else 1
            act = BatchActor(policy, spec.act_dim, vectorized)
            per_episode = _episodes(env, act, seeds, starts, window)
        finally:
            env.close()
    successes = sum(1 for e in per_episode if e["success"])
    return {"episodes": n, "successes": successes, "success_rate": successes / n,
            "per_episode": per_episode}


def _episodes(env: RemoteVectorEnv, act: Callable[[np.ndarray], np.ndarray],
              seeds: List[int], starts: Optional[np.ndarray],
              window: int) -> List[Dict[str, Any]]:
    n, act_dim = env.num_envs, env.demogym_spec.act_dim
    obs, info = env.reset(seed=seeds,
                          options=None if starts is None else {"initial_states": starts})
    initial = np.array(info["state"], dtype=np.float64)
    m = env.batch_size
    # each half's last replies (demogym.double_buffer: one half steps while `act` runs)
    recent: List[Deque[Any]] = [collections.deque(maxlen=window) for _ in range(n // m)]
    live = np.ones(n, dtype=bool)
    steps = np.zeros(n, dtype=np.int64)
    terminated = np.zeros(n, dtype=bool)
    success = np.zeros(n, dtype=bool)
    window_mean = np.zeros((n, initial.shape[1]))
    loop = DoubleBuffer(env, lambda o: np.asarray(act(o)).reshape(-1, act_dim))
    for half in loop.run(obs):  # finished envs' actions are ignored
        rows = half.rows  # the half's envs: views of the per-env arrays
        k = rows.start // m
        recent[k].append(half)
        steps[rows] += live[rows]
        ended = np.flatnonzero(live[rows] & (half.terminated | half.truncated))
        if ended.size:  # once per episode; a half's live envs have stepped alike
            i = rows.start + ended
            terminated[i] = half.terminated[ended]
            success[i] = [bool(half.info(int(j)).get("success", False)) for j in ended]
            w = max(1, min(window, int(steps[i[0]])))
            window_mean[i] = np.mean([b.states(ended) for b in list(recent[k])[-w:]], axis=0)
            live[i] = False
        if not live[rows].any():
            loop.stop(half.env_ids)
    return [{"index": k, "seed": int(seeds[k]), "initial_state": initial[k].tolist(),
             "success": bool(success[k]), "terminated": bool(terminated[k]),
             "steps": int(steps[k]), "final_window_mean": window_mean[k].tolist()}
            for k in range(n)]

