"""One demonstration in memory (`Episode`) and its decoding from the
server's demogym.v1.Episode message (docs/design.md §6)."""
from __future__ import annotations

import dataclasses
from typing import Any, Optional

import numpy as np


@dataclasses.dataclass
class Episode:
    """One demonstration. T steps: observations (T+1, obs_dim) noisy,
    actions (T, act_dim) applied (teacher + disturbance, clipped),
    teacher_actions (T+1, act_dim) the clean teacher output at every
    observation, rewards/terminations/truncations (T,). `states` (T+1,
    state_dim) are the true states; only a collected (not a loaded) dataset
    has them. `acted_by` (T,) uint8, only when a pupil was in the loop
    (collect(policy=...), infos/acted_by on disk): 1 = the teacher's action
    was executed at that step, 0 = the pupil's; teacher_actions stay the
    teacher's labels either way."""
    observations: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    terminations: np.ndarray
    truncations: np.ndarray
    teacher_actions: np.ndarray
    seed: int
    initial_state: np.ndarray
    success: Optional[bool] = None
    states: Optional[np.ndarray] = None
    id: int = 0
    acted_by: Optional[np.ndarray] = None

    @property
    def steps(self) -> int:
        return int(self.actions.shape[0])

    def __repr__(self) -> str:
        """A one-line summary (never the arrays)."""
        parts = [f"id={self.id}", f"seed={self.seed}", f"steps={self.steps}",
                 f"observations {_shape(self.observations)}", f"actions {_shape(self.actions)}"]
        if self.success is not None:
            parts.append(f"success={self.success}")
        if self.acted_by is not None and self.acted_by.size:
            parts.append(f"teacher acted at {float(np.mean(self.acted_by)):.0%} of steps")
        if self.states is not None:
            parts.append(f"states {_shape(self.states)}")
        return f"Episode({', '.join(parts)})"

    __str__ = __repr__


def _shape(a: Any) -> str:
    return "x".join(str(n) for n in np.shape(a))


def episode_from_wire(e: Any, obs_dim: int, act_dim: int, state_dim: int, index: int) -> Episode:
    t = int(e.steps)
    states = np.array(e.states, dtype=np.float64)
    return Episode(
        observations=np.array(e.observations, dtype=np.float64).reshape(t + 1, obs_dim),
        actions=np.array(e.actions, dtype=np.float64).reshape(t, act_dim),
        rewards=np.array(e.rewards, dtype=np.float64),
        terminations=np.array(e.terminations, dtype=bool),
        truncations=np.array(e.truncations, dtype=bool),
        teacher_actions=np.array(e.teacher_actions, dtype=np.float64).reshape(t + 1, act_dim),
        seed=int(e.seed), initial_state=np.array(e.initial_state, dtype=np.float64),
        success=bool(e.success),
        states=states.reshape(t + 1, state_dim) if states.size else None, id=index,
        acted_by=np.array(e.acted_by, dtype=np.uint8) if len(e.acted_by) else None)
