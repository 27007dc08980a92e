"""The env options of a job (collect, evaluate, evaluate_remote): the noise
arguments folded into the options as the CLI's flags give them, and a
policy's recorded observation convention applied (docs/design.md §3.3,
§7.4). One rule for every job: a noise argument given both as an argument
and as an option is refused, whatever the values."""
from __future__ import annotations

import json
from typing import Any, Dict, Mapping

import numpy as np

from demogym.errors import InvalidArgumentError

# (option name, the argument's default: the value that leaves the option out)
NOISE_ARGUMENTS = (("sensor_noise_deg", 0.0), ("actuator_noise_power", 0.0),
                   ("actuator_noise_hold_s", 1.0))


def env_options(options: Mapping[str, Any], **noise: float) -> Dict[str, Any]:
    """`options` plus the noise arguments that differ from their defaults
    (sensor_noise_deg=0, actuator_noise_power=0, actuator_noise_hold_s=1:
    unset flags are left out). A noise argument set here and also present in
    `options` raises InvalidArgumentError naming it."""
    defaults = dict(NOISE_ARGUMENTS)
    unknown = sorted(set(noise) - set(defaults))
    if unknown:
        raise TypeError(f"env_options takes the noise arguments {sorted(defaults)}, "
                        f"not {unknown}")
    out = dict(options)
    for name, default in NOISE_ARGUMENTS:
        value = noise.get(name, default)
        if value == default:
            continue
        if name in out:
            raise InvalidArgumentError(
                f"{name} is given both as an argument ({value!r}) and as an env option "
                f"({out[name]!r}); give it once")
        out[name] = float(value)
    return out


def same_option_value(a: Any, b: Any) -> bool:
    """Equal as the C++ OptionValue variants are: a flag only equals a flag."""
    if isinstance(a, bool) or isinstance(b, bool):
        return isinstance(a, bool) and isinstance(b, bool) and a == b
    if isinstance(a, str) or isinstance(b, str):
        return a == b
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return float(a) == float(b)
    try:
        return np.array_equal(np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64))
    except (TypeError, ValueError):
        return False


def with_observation_convention(recorded: Mapping[str, Any], options: Mapping[str, Any],
                                source: str) -> Dict[str, Any]:
    """`options` with a policy's recorded observation convention applied
    (docs/design.md §7.4, as learners/policy_file.h's WithObservationConvention):
    a recorded option not given is added, the same value given is kept, another
    value raises ValueError naming the option, both values and `source`."""
    out = dict(options)
    for name, value in recorded.items():
        if name not in options:
            out[name] = value
        elif not same_option_value(options[name], value):
            given = json.dumps(options[name], default=list)
            raise ValueError(
                f"{source} was made under {name} = {json.dumps(value)} (an option that changes "
                f"what the observation means) but {name} = {given} is given; drop that option "
                f"(the recorded value applies) or use one made under {name} = {given}")
    return out
