"""What the server reports about its envs and itself: EnvSpec and Limits,
read from the wire (docs/design.md §3.8)."""
from __future__ import annotations

import dataclasses
import math
from typing import Any, Dict, List

import numpy as np

from demogym._options import option_from_wire
from demogym.errors import InternalError
from demogym.spaces import box


@dataclasses.dataclass
class EnvSpec:
    """What the server reports about an env (EnvSpec message). `id` and
    `max_episode_steps` are named as in gymnasium's EnvSpec."""
    id: str
    description: str
    observation_space: Any
    action_space: Any
    observation_names: List[str]
    observation_units: List[str]
    action_names: List[str]
    action_units: List[str]
    dt: float
    max_episode_steps: int
    teachers: List[str]
    tasks: List[str]
    options: Dict[str, Any]  # name -> default
    option_descriptions: Dict[str, str]
    state_dim: int
    state_names: List[str]
    source: str
    # grid36's start states (docs/design.md §8) for the options the env was made with
    execution_grid: List[np.ndarray] = dataclasses.field(default_factory=list)
    # the options that change what the observation means (a unit, a wrap, extra
    # components): a trained policy records their values (docs/design.md §7.4)
    observation_convention: List[str] = dataclasses.field(default_factory=list)

    @property
    def obs_dim(self) -> int:
        return int(self.observation_space.shape[0])

    @property
    def act_dim(self) -> int:
        return int(self.action_space.shape[0])


def _space_from_wire(space: Any) -> Any:
    shape = tuple(space.shape) or (len(space.low),)
    if len(space.low) != math.prod(shape) or len(space.high) != math.prod(shape):
        raise InternalError("the server sent a Space whose bounds do not match its shape")
    return box(list(space.low), list(space.high))


def spec_from_wire(spec: Any) -> EnvSpec:
    return EnvSpec(
        id=spec.id, description=spec.description,
        observation_space=_space_from_wire(spec.observation_space),
        action_space=_space_from_wire(spec.action_space),
        observation_names=list(spec.observation_space.names),
        observation_units=list(spec.observation_space.units),
        action_names=list(spec.action_space.names),
        action_units=list(spec.action_space.units),
        dt=spec.dt, max_episode_steps=int(spec.max_episode_steps),
        teachers=list(spec.teachers), tasks=list(spec.tasks),
        options={o.name: option_from_wire(o.default_value) for o in spec.options},
        option_descriptions={o.name: o.description for o in spec.options},
        state_dim=int(spec.state_dim), state_names=list(spec.state_names), source=spec.source,
        execution_grid=[np.array(s.values, dtype=np.float64) for s in spec.execution_grid],
        observation_convention=[o.name for o in spec.options if o.observation_convention])


@dataclasses.dataclass
class Limits:
    """The server's limits as ListEnvs reports them, each a `demogym-server`
    flag of the same name (docs/design.md §2.8, §11.9); 0 from an older
    server that does not report it."""
    max_message_bytes: int
    max_envs_per_client: int
    max_batch: int
    max_clients: int
    threads: int
    idle_expiry_s: float
    max_episodes: int
    max_envs_total: int = 0
    max_policy_weights: int = 0
    max_request_steps: int = 0
    max_reply_bytes_in_flight: int = 0
    max_step_substeps: int = 0
    max_unread_reply_bytes: int = 0
    max_unread_reply_bytes_total: int = 0
    max_queued_request_bytes: int = 0


def limits_from_wire(limits: Any) -> Limits:
    """The Limits message of a ListEnvs reply, every field of it."""
    values = {f.name: getattr(limits, f.name) for f in dataclasses.fields(Limits)}
    return Limits(**{name: float(v) if name == "idle_expiry_s" else int(v)
                     for name, v in values.items()})
