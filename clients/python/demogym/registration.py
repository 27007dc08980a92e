"""Gymnasium registration of demogym's built-in envs as ``demogym/<EnvId>``.

The ids and their default episode lengths are a static table (checked against
the server's ListEnvs by tests/clients/python/test_gymnasium_conformance.py),
so that ``import demogym`` registers them without starting or reaching a
server: the server is only contacted when ``gymnasium.make`` creates an env.
"""
from __future__ import annotations

import json
from typing import Any, Dict, Mapping, Optional

NAMESPACE = "demogym"
ENV_ENTRY_POINT = "demogym.envs:RemoteEnv"
VECTOR_ENTRY_POINT = "demogym.envs:RemoteVectorEnv"

# env id -> max_episode_steps with the default options (the server's ListEnvs)
BUILTIN_ENVS: Dict[str, int] = {
    "CartPoleSwingUp-v0": 3000,
    "CartPoleSwingUpHome-v0": 4000,
    "FurutaSwingUp-v0": 1000,
    "MuscleArmReach-v0": 100,
    "FlexArm-v0": 900,
}


def gymnasium_id(env_id: str) -> str:
    """'CartPoleSwingUp-v0' -> 'demogym/CartPoleSwingUp-v0'."""
    return f"{NAMESPACE}/{env_id}"


def gymnasium_spec(env_id: str, max_episode_steps: Optional[int], kwargs: Mapping[str, Any],
                   vector: bool = False) -> Any:
    """A gymnasium.envs.registration.EnvSpec for an env made with `kwargs`
    (the constructor's arguments but env_id), or None without Gymnasium."""
    try:
        from gymnasium.envs.registration import EnvSpec
    except ImportError:
        return None
    return EnvSpec(id=gymnasium_id(env_id),
                   entry_point=VECTOR_ENTRY_POINT if vector else ENV_ENTRY_POINT,
                   nondeterministic=False, max_episode_steps=max_episode_steps,
                   kwargs={"env_id": env_id, **kwargs}, vector_entry_point=VECTOR_ENTRY_POINT)


def env_spec_json(env_id: str, options: Mapping[str, Any],
                  max_episode_steps: Optional[int]) -> str:
    """Gymnasium's EnvSpec.to_json() of demogym/<env_id> made with the env
    `options` (as Minari's metadata.json holds env_spec; the same string
    learners/gymnasium_spec.cc writes: options by name), without needing
    Gymnasium."""
    spec = {"id": gymnasium_id(env_id), "entry_point": ENV_ENTRY_POINT,
            "reward_threshold": None, "nondeterministic": False,
            "max_episode_steps": max_episode_steps if max_episode_steps else None,
            "order_enforce": True, "disable_env_checker": False,
            "kwargs": {"env_id": env_id, **dict(sorted(options.items()))},
            "additional_wrappers": [],
            "vector_entry_point": VECTOR_ENTRY_POINT}
    return json.dumps(spec, allow_nan=False)


def register_envs() -> None:
    """Registers every built-in env as demogym/<EnvId> (entry point
    RemoteEnv, vector entry point RemoteVectorEnv); a no-op without
    Gymnasium or when already registered. Also the `gymnasium.envs` entry
    point of the package metadata."""
    try:
        import gymnasium
    except ImportError:
        return
    for env_id, steps in BUILTIN_ENVS.items():
        if gymnasium_id(env_id) in gymnasium.registry:
            continue
        gymnasium.register(id=gymnasium_id(env_id), entry_point=ENV_ENTRY_POINT,
                           vector_entry_point=VECTOR_ENTRY_POINT, nondeterministic=False,
                           max_episode_steps=steps, kwargs={"env_id": env_id})
