"""DAgger from Python: `demogym.dagger(...)` runs the C++ CLI's
`demogym dagger ENV ... --out DIR --json` (the server's teachers label, LM
retrains each round) and returns its rounds table.

    import demogym
    run = demogym.dagger("CartPoleSwingUp-v0", teacher="bangbang-pd", out="runs/dagger",
                         init_episodes=2, init="random", rounds=4, episodes_per_round=5,
                         duration_s=20, beta="linear:3")
    run.chosen_round, run.rounds[run.chosen_round]["validation"]["successes"]

The binary and the error mapping are demogym.sysid's: $DEMOGYM_CLI, else
`demogym` beside $DEMOGYM_SERVER, else where the server is looked for;
InvalidArgumentError for bad flags or input, NotFoundError for a missing
dataset, ServerUnavailableError without a binary or on a timeout. The
CLI's progress goes to stderr as it runs (progress=False keeps it quiet).

For a pupil of your own (numpy, torch, ...), run the rounds in Python with
demogym.collect(policy=callable, beta=...) instead (demogym.data.mixing).
"""
from __future__ import annotations

import dataclasses
import math
import os
import pathlib
import re
from typing import Any, Dict, List, Mapping, Optional, Sequence, Union

from demogym._cli import hidden_flag, names_flag, run_cli
from demogym.errors import InvalidArgumentError

PathLike = Union[str, os.PathLike]
ROUND_KEYS = ("round", "beta", "episodes", "samples", "teacher_labelled_samples", "train_mse",
              "validation", "grid36", "seconds", "policy", "dataset")
_SCHEDULE = re.compile(r"^(linear|exp):(.+)$")


@dataclasses.dataclass
class DaggerResult:
    """What `demogym dagger --json` printed (DIR/rounds.json): `rounds` one
    dict per round (round, beta, episodes, samples, teacher_labelled_samples,
    train_mse, validation {protocol, successes, episodes}, grid36 {successes,
    episodes}, seconds, policy, dataset), `chosen_round` the kept one (by
    `document["chosen_by"]`, the validation protocol), `out` the run
    directory and `document` the whole JSON."""
    rounds: List[Dict[str, Any]]
    chosen_round: int
    out: pathlib.Path
    document: Dict[str, Any]

    @property
    def chosen(self) -> Dict[str, Any]:
        """The chosen round's row."""
        return next(r for r in self.rounds if r["round"] == self.chosen_round)

    @property
    def policy_path(self) -> pathlib.Path:
        """The chosen round's policy file (OUT/policy.json)."""
        return self.out / "policy.json"


def beta_flag(beta: Union[str, float]) -> str:
    """The --beta text of a schedule: 'linear:R0' (beta_r = max(0, 1 -
    r/R0)), 'exp:P' (P^r) or a constant in [0, 1] (a number or its text);
    InvalidArgumentError (a ValueError) naming beta otherwise."""
    text = beta if isinstance(beta, str) else None
    try:
        if text is None:
            if isinstance(beta, bool):
                raise ValueError
            value = float(beta)
            if not (math.isfinite(value) and 0.0 <= value <= 1.0):
                raise ValueError
            return repr(value)
        match = _SCHEDULE.match(text.strip())
        value = float(match.group(2) if match else text)
        kind = match.group(1) if match else "constant"
        if not math.isfinite(value) or (kind == "linear" and value <= 0) or \
                (kind != "linear" and not 0.0 <= value <= 1.0):
            raise ValueError
        return text.strip()
    except (TypeError, ValueError):
        raise InvalidArgumentError(
            "beta must be a schedule 'linear:R0' (R0 > 0), 'exp:P' (P in [0, 1]) or a constant "
            f"in [0, 1], got {beta!r}") from None


def _int(name: str, value: Optional[int], minimum: int) -> Optional[str]:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise InvalidArgumentError(f"{name} must be an int >= {minimum}, got {value!r}")
    return str(value)


def _number(name: str, value: Optional[float], positive: bool = False) -> Optional[str]:
    if value is None:
        return None
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and \
        math.isfinite(value) and (value > 0 if positive else value >= 0)
    if not ok:
        raise InvalidArgumentError(f"{name} must be a {'positive' if positive else 'non-negative'}"
                                   f" number, got {value!r}")
    return repr(float(value))


def _option_text(name: str, value: Any) -> str:
    """One --option name=value as the CLI parses it (true/false, a number, a
    comma list of numbers, else text)."""
    if isinstance(value, bool):
        return f"{name}={'true' if value else 'false'}"
    if isinstance(value, (int, float)):
        return f"{name}={value!r}"
    if isinstance(value, str):
        return f"{name}={value}"
    return f"{name}=[{','.join(repr(float(v)) for v in value)}]"


def dagger_args(env_id: str, teacher: str, out: PathLike, *,
                init_data: Optional[PathLike] = None, init_episodes: Optional[int] = None,
                init: Optional[str] = None, rounds: Optional[int] = None,
                episodes_per_round: Optional[int] = None, duration_s: Optional[float] = None,
                beta: Union[str, float, None] = None, hidden: Union[int, Sequence[int], None] = None,
                epochs: Optional[int] = None, inputs: Optional[Sequence[str]] = None,
                target: Optional[str] = None, restarts: Optional[int] = None,
                seed: Optional[int] = None, sensor_noise_deg: Optional[float] = None,
                actuator_noise_power: Optional[float] = None,
                options: Optional[Mapping[str, Any]] = None,
                teacher_options: Optional[Mapping[str, Any]] = None,
                endpoint: Optional[str] = None, **more: Any) -> List[str]:
    """The CLI arguments of dagger() (after `demogym dagger`, before --json)."""
    if not isinstance(env_id, str) or not env_id or not isinstance(teacher, str) or not teacher:
        raise InvalidArgumentError("dagger needs an env id and a teacher id")
    if init_data is not None and (init_episodes is not None or init is not None):
        raise InvalidArgumentError("give init_data (a dataset directory) or init_episodes/init "
                                   "(teacher demonstrations), not both")
    if init not in (None, "fixed", "random"):
        raise InvalidArgumentError(f"init must be fixed or random, got {init!r}")
    if target not in (None, "teacher", "applied"):
        raise InvalidArgumentError(f"target must be teacher or applied, got {target!r}")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or
                             not 0 <= seed < 2**64):
        raise InvalidArgumentError(f"seed must be a non-negative int, got {seed!r}")
    flags: Dict[str, Optional[str]] = {
        "teacher": teacher, "init-data": None if init_data is None else os.fspath(init_data),
        "init-episodes": _int("init_episodes", init_episodes, 1), "init": init,
        "rounds": _int("rounds", rounds, 0),
        "episodes-per-round": _int("episodes_per_round", episodes_per_round, 1),
        "duration": _number("duration_s", duration_s, positive=True),
        "beta": None if beta is None else beta_flag(beta),
        "hidden": None if hidden is None else hidden_flag(hidden),
        "epochs": _int("epochs", epochs, 1), "inputs": names_flag("inputs", inputs),
        "target": target, "restarts": _int("restarts", restarts, 1),
        "seed": None if seed is None else str(seed),
        "sensor-noise-deg": _number("sensor_noise_deg", sensor_noise_deg),
        "actuator-noise-power": _number("actuator_noise_power", actuator_noise_power),
        "out": os.fspath(out), "endpoint": endpoint}
    bare: List[str] = []
    for name, value in more.items():  # further CLI flags: validation_episodes=100, ...
        flag = name.replace("_", "-")
        if flag in flags:
            raise InvalidArgumentError(f"use dagger()'s own keyword for --{flag}, not {name!r}")
        if value is True:
            bare.append(f"--{flag}")
        elif value is not None and value is not False:
            flags[flag] = str(value)
    args = [env_id]
    for flag, text in flags.items():
        if text is not None:
            args += [f"--{flag}", text]
    args += bare
    for flag, given in (("--option", options), ("--teacher-option", teacher_options)):
        for name, value in (given or {}).items():
            args += [flag, _option_text(name, value)]
    return args


def dagger(env_id: str, teacher: str, out: PathLike, *, timeout_s: Optional[float] = None,
           progress: bool = True, **kwargs: Any) -> DaggerResult:
    """Runs `demogym dagger ENV --teacher T ... --out OUT --json` and returns
    its rounds. Keywords are the CLI's flags (None: the CLI's default):
    init_data (a dataset directory) or init_episodes + init ('fixed' |
    'random') for round 0, rounds, episodes_per_round, duration_s (seconds
    per episode), beta ('linear:R0', 'exp:P' or a constant), hidden ((5,)
    or 5), epochs, inputs (feature names), target ('teacher' | 'applied'),
    restarts, seed, sensor_noise_deg, actuator_noise_power, options (env
    options, --option k=v each), teacher_options (--teacher-option k=v),
    endpoint (a running server; else the CLI starts its own); any other
    keyword becomes --its-name VALUE (True: a bare flag), e.g.
    validation_episodes=100, round_epochs=100, init_duration=50,
    no_grid36=True."""
    document = run_cli("dagger", dagger_args(env_id, teacher, out, **kwargs), timeout_s,
                       echo_stderr=progress)
    if document.get("kind") != "dagger" or not isinstance(document.get("rounds"), list):
        raise InvalidArgumentError(f"demogym dagger printed no rounds document (kind "
                                   f"{document.get('kind')!r}); is the CLI of this version?")
    document.pop("out", None)  # --json adds the run directory to rounds.json's document
    return DaggerResult(rounds=list(document["rounds"]),
                        chosen_round=int(document["chosen_round"]), out=pathlib.Path(out),
                        document=document)
