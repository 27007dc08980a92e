"""A benchmark protocol run client-side for any callable policy
(docs/design.md §8.8): all the protocol's episodes in one vector env, two
double-buffered halves when their count is even (one half stepping while
the callable runs on the other: demogym.double_buffer, §3.8) and that
pays (double_buffer.protocol_batch_size: not with the server on this
machine of <= 2 cores), else one handle; one Reset with per-env seeds (and grid36's start states), then
Steps until every env's episode is over, the callable called once per
half-step on the half's (n / 2, obs_dim) batch (the loop of
demogym.learning.protocol_episodes, as in demogym.evaluate). The episodes,
seeds and per-episode fields are those of the server's Evaluate (grid36: the env's
execution grid, episode k seeded seed + k; random:N,S: episode k seeded
S + k from the start distribution), so an MlpPolicy gets the same outcomes
either way."""
from __future__ import annotations

from typing import Any, Callable, Dict, Mapping, Optional, Union

import numpy as np

from demogym._batching import BatchActor
from demogym.client import DEFAULT_TIMEOUT_S, Client
from demogym.double_buffer import is_stateful, protocol_batch_size
from demogym.envs import RemoteVectorEnv
from demogym.learning.policies import MlpPolicy, _parse_protocol, with_observation_convention
from demogym.learning.protocol_episodes import run_protocol_episodes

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
                              batch_size=protocol_batch_size(n, is_stateful(policy),
                                                             client.endpoint),
                              **env_options)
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
            per_episode = [{key: e[key] for key in PER_EPISODE_FIELDS}
                           for e in run_protocol_episodes(env, act, seeds, starts, window)]
        finally:
            env.close()
    successes = sum(1 for e in per_episode if e["success"])
    return {"episodes": n, "successes": successes, "success_rate": successes / n,
            "per_episode": per_episode}

