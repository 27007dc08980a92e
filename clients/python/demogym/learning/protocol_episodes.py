"""The episodes of an execution protocol stepped client-side (docs/design.md
§8.8), the loop `demogym.evaluate` and the benchmark's client-side
evaluation share: all the episodes in one vector env (two double-buffered
halves when it has two slices: demogym.double_buffer, §3.8), one Reset with
per-env seeds (and start states), then Steps until every env's episode is
over, the policy called once per half-step on the half's batch.

The loop touches only what the outcome needs: the observations, rewards
and terminated/truncated flags of every reply, as arrays; the Info records
(true state, success) are read only for the envs whose episode just ended,
from their half's last `window` replies kept (the success window of
final_window_mean)."""
from __future__ import annotations

import collections
from typing import Any, Callable, Deque, Dict, List, Optional, Sequence

import numpy as np

from demogym.double_buffer import DoubleBuffer
from demogym.envs import RemoteVectorEnv


def run_protocol_episodes(env: RemoteVectorEnv, act: Callable[[np.ndarray], Any],
                          seeds: Sequence[int], starts: Optional[np.ndarray], window: int,
                          first_index: int = 0) -> List[Dict[str, Any]]:
    """Runs one episode per env of `env` (reset with `seeds`, and `starts`
    as initial states when given) until each has terminated or been
    truncated, `act` mapping a half's (m, obs_dim) observations to its
    actions. Returns per episode {index (first_index + env), seed,
    initial_state, success (its final info's), terminated, steps,
    total_reward (the rewards summed in step order), final_window_mean
    (the true state's mean over the last min(window, steps) steps)}."""
    n, act_dim = env.num_envs, env.demogym_spec.act_dim
    obs, info = env.reset(seed=list(seeds),
                          options=None if starts is None else {"initial_states": starts})
    initial = np.array(info["state"], dtype=np.float64)
    m = env.batch_size
    # each half's last replies (one half steps while `act` runs on the other)
    recent: List[Deque[Any]] = [collections.deque(maxlen=window) for _ in range(n // m)]
    live = np.ones(n, dtype=bool)
    steps = np.zeros(n, dtype=np.int64)
    total = np.zeros(n)
    terminated = np.zeros(n, dtype=bool)
    success = np.zeros(n, dtype=bool)
    window_mean = np.zeros((n, initial.shape[1]))
    loop = DoubleBuffer(env, lambda o: np.asarray(act(o)).reshape(-1, act_dim))

    def over(half: Any) -> bool:  # every live env of the half has ended at this step
        return not (live[half.rows] & ~(half.terminated | half.truncated)).any()

    # each half's next Step is on its way while its step is counted here
    for half in loop.run(obs, stop_after=over):  # finished envs' actions are ignored
        rows = half.rows  # the half's envs: views of the per-env arrays
        k = rows.start // m
        recent[k].append(half)
        alive = live[rows]
        steps[rows] += alive
        total[rows] += np.where(alive, half.rewards, 0.0)
        ended = np.flatnonzero(alive & (half.terminated | half.truncated))
        if ended.size:  # once per episode; a half's live envs have stepped alike
            i = rows.start + ended
            terminated[i] = half.terminated[ended]
            success[i] = [bool(half.info(int(j)).get("success", False)) for j in ended]
            w = max(1, min(window, int(steps[i[0]])))
            window_mean[i] = np.mean([b.states(ended) for b in list(recent[k])[-w:]], axis=0)
            live[i] = False
    return [{"index": first_index + k, "seed": int(seeds[k]),
             "initial_state": initial[k].tolist(), "success": bool(success[k]),
             "terminated": bool(terminated[k]), "steps": int(steps[k]),
             "total_reward": float(total[k]), "final_window_mean": window_mean[k].tolist()}
            for k in range(n)]
