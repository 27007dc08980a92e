"""Calling a user's controller on a batch of observations: whether a callable
takes the whole batch (n, obs_dim) -> (n, act_dim) or one observation
(obs_dim,) -> (act_dim,) at a time, found from its first call.

The rule (used by demogym.evaluate and demogym.collect(policy=callable)):
with vectorized=None the callable is first called once on the (n, obs_dim)
batch. If that returns, without raising, something numpy reads as an array
of shape exactly (n, act_dim), the callable is taken to be batched: that
result is used as the step's actions and every later step is one call.
Otherwise (it raised, or returned another shape, e.g. (act_dim,) or (n,)),
the result is discarded and the callable is called once per observation
from then on. vectorized=True skips the probe (always the batch, its shape
checked); vectorized=False never probes (per observation; use it for a
stateful callable that must not see the probe's batch).
"""
from __future__ import annotations

from typing import Any, Callable, Optional

import numpy as np

Actor = Callable[[np.ndarray], np.ndarray]


def _per_observation(policy: Callable[[np.ndarray], Any], act_dim: int) -> Actor:
    def act(obs: np.ndarray) -> np.ndarray:
        out = np.empty((obs.shape[0], act_dim))
        for i, o in enumerate(obs):  # the callable takes one observation
            a = np.asarray(policy(o), dtype=np.float64).reshape(-1)
            if a.size != act_dim:
                raise ValueError(f"policy returned {a.size} action values for one observation, "
                                 f"expected {act_dim}")
            out[i] = a
        return out
    return act


def _batched(policy: Callable[[np.ndarray], Any], act_dim: int) -> Actor:
    def act(obs: np.ndarray) -> np.ndarray:
        a = np.asarray(policy(obs), dtype=np.float64)
        if a.shape != (obs.shape[0], act_dim):
            a = a.reshape(obs.shape[0], -1) if a.size == obs.shape[0] * act_dim else a
        if a.shape != (obs.shape[0], act_dim):
            raise ValueError(f"policy given a batch of {obs.shape[0]} observations returned "
                             f"shape {a.shape}, expected ({obs.shape[0]}, {act_dim})")
        return a
    return act


class BatchActor:
    """actor(obs (n, obs_dim)) -> actions (n, act_dim) from `policy`, by the
    module's rule; `vectorized` is None until the first call decides it."""

    def __init__(self, policy: Callable[[np.ndarray], Any], act_dim: int,
                 vectorized: Optional[bool] = None) -> None:
        self.policy = policy
        self.act_dim = int(act_dim)
        self.vectorized = vectorized
        self._act: Optional[Actor] = None
        if vectorized is not None:
            self._act = (_batched if vectorized else _per_observation)(policy, self.act_dim)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        if self._act is not None:
            return self._act(obs)
        try:
            probe = np.asarray(self.policy(obs), dtype=np.float64)
        except Exception:  # noqa: BLE001 - a one-observation callable given a batch
            probe = None
        if probe is not None and probe.shape == (obs.shape[0], self.act_dim):
            self.vectorized = True
            self._act = _batched(self.policy, self.act_dim)
            return probe
        self.vectorized = False
        self._act = _per_observation(self.policy, self.act_dim)
        return self._act(obs)
