"""Identification from Python: `fit` and `validate` run the C++
CLI's `demogym sysid fit|validate --json` on a Minari-layout dataset and
return its JSON; `load_model` reads a model file.

    import demogym
    demogym.sysid.fit("data/id", model="nnarx", na=2, nb=2, hidden=0, out="id.json")
    report = demogym.sysid.validate("data/id", "id.json", k=10)
    report["validation"]["one_step"]["mse"]        # one value per output

The CLI binary is $DEMOGYM_CLI, else `demogym` beside $DEMOGYM_SERVER, else
where the server is looked for (demogym.server.find_binary). Failures raise demogym's error classes with the
CLI's message: NotFoundError (a missing dataset or model file),
InvalidArgumentError (bad flags, unknown columns, lags longer than the
records, a malformed model file), ServerUnavailableError (no binary, or a
timeout).
"""
from __future__ import annotations

import json
import math
import os
import pathlib
from typing import Any, Dict, Optional, Sequence, Union

from demogym._cli import cli_binary, hidden_flag, names_flag, run_cli
from demogym.errors import InvalidArgumentError, NotFoundError

PathLike = Union[str, os.PathLike]
MODEL_FORMAT = "demogym-sysid-model"  # learners/sysid/model_file.h
__all__ = ["MODELS", "MODEL_FORMAT", "cli_binary", "fit", "load_model", "validate"]
MODELS = ("nnarx", "nnarmax", "nnoe", "lnu", "qnu", "elman")


def _run(args: Sequence[str], timeout_s: Optional[float]) -> Dict[str, Any]:
    """Runs `demogym sysid ARGS --json`; the parsed JSON, or the CLI's error."""
    return run_cli("sysid", args, timeout_s)


def _count(name: str, value: Optional[int], minimum: int = 0) -> Optional[str]:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or not minimum <= value <= 1000000:
        raise InvalidArgumentError(f"{name} must be an int in [{minimum}, 1000000], got {value!r}")
    return str(value)


def _fraction(name: str, value: float) -> str:
    if not (isinstance(value, (int, float)) and 0.0 < float(value) <= 1.0):
        raise InvalidArgumentError(f"{name} must be in (0, 1], got {value!r}")
    return repr(float(value))


def fit(dataset_dir: PathLike, *, model: str = "nnarx", na: int, nb: int,
        nc: Optional[int] = None, nk: int = 1, hidden: Union[int, Sequence[int]] = (5,),
        epochs: Optional[int] = None, weight_decay: float = 0.0, skip: int = 0,
        split: float = 0.75, inputs: Optional[Sequence[str]] = None,
        outputs: Optional[Sequence[str]] = None, seed: int = 0,
        truncated_jacobian: bool = False, out: PathLike,
        timeout_s: Optional[float] = None) -> Dict[str, Any]:
    """Fits `model` (nnarx, nnarmax, nnoe, lnu, qnu, elman or UNIT-STRUCTURE
    such as lnu-oe) on the first `split` of the dataset's samples, writes the
    model file `out` and returns the CLI's summary: {"out", "model",
    "weights", "inputs", "outputs", "estimation_samples", "total_samples",
    "stages": [{"stage", "epochs", "stop_reason", "mse_final_scaled"}],
    "seconds"}.

    nc None is the CLI's default (1 for ARMAX structures, else 0), epochs None
    its default (300, Elman 1000); hidden 0 is a linear network. inputs
    default to all action components, outputs to all observations (see
    `demogym sysid fit --help`)."""
    if not isinstance(model, str) or not model:
        raise InvalidArgumentError(f"model must be one of {', '.join(MODELS)} or UNIT-STRUCTURE, "
                                   f"got {model!r}")
    if not (isinstance(weight_decay, (int, float)) and weight_decay >= 0 and
            math.isfinite(weight_decay)):
        raise InvalidArgumentError(f"weight_decay must be >= 0, got {weight_decay!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**64:
        raise InvalidArgumentError(f"seed must be a non-negative int, got {seed!r}")
    flags = {
        "model": model, "na": _count("na", na), "nb": _count("nb", nb), "nc": _count("nc", nc),
        "nk": _count("nk", nk), "hidden": hidden_flag(hidden), "epochs": _count("epochs", epochs),
        "weight-decay": repr(float(weight_decay)), "skip": _count("skip", skip),
        "split": _fraction("split", split), "inputs": names_flag("inputs", inputs),
        "outputs": names_flag("outputs", outputs), "seed": str(seed), "out": os.fspath(out)}
    args = ["fit", os.fspath(dataset_dir)]
    for name, value in flags.items():
        if value is not None:
            args += [f"--{name}", value]
    if truncated_jacobian:
        args.append("--truncated-jacobian")
    return _run(args, timeout_s)


def validate(dataset_dir: PathLike, model_path: PathLike, k: int = 10,
             split: Optional[float] = None, max_lag: int = 20,
             timeout_s: Optional[float] = None) -> Dict[str, Any]:
    """Validates a model file on the dataset: {"model", "k", "split",
    "inputs", "outputs", "estimation": PART, "validation": PART,
    "correlation": {...}} with PART = {"samples", "one_step", "k_step",
    "simulation"} and each of those {"mse", "sse", "r2"} (one value per
    output) and "samples"; "correlation" holds the five tests of the one-step
    residuals of the validation part (of the estimation part when there is no
    validation part), lags +-max_lag. split None is the model's own training
    split (the CLI's default)."""
    args = ["validate", os.fspath(dataset_dir), "--model", os.fspath(model_path),
            "--k", str(_count("k", k, 1)), "--max-lag", str(_count("max_lag", max_lag, 1))]
    if split is not None:
        args += ["--split", _fraction("split", split)]
    return _run(args, timeout_s)


def load_model(path: PathLike) -> Dict[str, Any]:
    """A model file (learners/sysid/model_file.h) as a dict: "format",
    "version", "model", "unit", "structure", "orders", "hidden", "inputs",
    "outputs", "input_scaling", "output_scaling", "networks", "training"."""
    file = pathlib.Path(path)
    if not file.is_file():
        raise NotFoundError(f"model file {file} does not exist (demogym.sysid.fit writes one)")
    try:
        content = json.loads(file.read_text())
    except (ValueError, UnicodeDecodeError) as e:
        raise InvalidArgumentError(f"{file} is not JSON: {e}") from e
    if not isinstance(content, dict) or content.get("format") != MODEL_FORMAT:
        found = content.get("format") if isinstance(content, dict) else type(content).__name__
        raise InvalidArgumentError(f"{file} is not an identification model: format must be "
                                   f"\"{MODEL_FORMAT}\", got {found!r} (is this a policy file?)")
    for key in ("orders", "networks"):
        if key not in content:
            raise InvalidArgumentError(f"{file}: the model file has no \"{key}\"")
    return content
