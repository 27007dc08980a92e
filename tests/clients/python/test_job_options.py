"""The env options of a job in one place (demogym/job_options.py): collect,
evaluate and evaluate_remote fold their noise arguments in with one rule,
and collect checks beta once (docs/design.md §3.3, §8.6)."""
import ast
import pathlib

import numpy as np
import pytest

import demogym
from demogym.data import datasets, mixing
from demogym.errors import InvalidArgumentError
from demogym.job_options import env_options

PACKAGE = pathlib.Path(demogym.__file__).resolve().parent


def test_noise_arguments_join_the_options_and_a_conflict_is_refused():
    assert env_options({"k": 1}) == {"k": 1}
    assert env_options({}, sensor_noise_deg=0.0, actuator_noise_power=0.0,
                       actuator_noise_hold_s=1.0) == {}  # defaults leave the option out
    assert env_options({"k": 1}, sensor_noise_deg=2, actuator_noise_hold_s=0.5) == \
        {"k": 1, "sensor_noise_deg": 2.0, "actuator_noise_hold_s": 0.5}
    for name, value in (("sensor_noise_deg", 1.0), ("actuator_noise_power", 0.1),
                        ("actuator_noise_hold_s", 2.0)):
        for given in (value, 3.0):  # the same value twice is refused too
            with pytest.raises(InvalidArgumentError, match=f"{name} is given both as an "
                               "argument .* and as an env option .*; give it once"):
                env_options({name: given}, **{name: value})
        assert env_options({name: 7.0}) == {name: 7.0}  # as an option alone it stays
    with pytest.raises(TypeError, match="noise arguments"):
        env_options({}, sensor_noise=1.0)


def test_only_job_options_defines_the_rule():
    """No module of the package keeps its own copy (datasets.py and
    policies.py each had one, with different rules)."""
    owners = []
    for path in sorted(PACKAGE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.FunctionDef) and node.name.lstrip("_") in (
                    "env_options", "same_option_value", "with_observation_convention"):
                owners.append(f"{path.relative_to(PACKAGE)}:{node.name}")
    assert owners == ["job_options.py:env_options", "job_options.py:same_option_value",
                      "job_options.py:with_observation_convention"]


def test_a_bad_beta_is_refused_before_any_request():
    # no server at this endpoint: the error is about beta, not about the server
    for policy in (None, lambda obs: np.zeros(1)):
        with pytest.raises(InvalidArgumentError, match=r"beta must be a number in \[0, 1\]"):
            demogym.collect("CartPoleSwingUp-v0", "bangbang-pd", 1, beta=1.5, policy=policy,
                            endpoint="tcp://127.0.0.1:9", timeout_s=0.5, progress=False)


def test_collect_with_a_client_side_pupil_checks_beta_once(endpoint, monkeypatch):
    calls = []
    check = mixing.check_beta

    def counting(beta):
        calls.append(beta)
        return check(beta)

    monkeypatch.setattr(datasets, "check_beta", counting)
    monkeypatch.setattr(mixing, "check_beta", counting)
    d = demogym.collect("CartPoleSwingUp-v0", "bangbang-pd", 2, duration_s=0.2, beta=0.5,
                        policy=lambda obs: np.zeros(1), endpoint=endpoint, progress=False)
    assert len(d.episodes) == 2 and d.metadata["demogym"]["beta"] == 0.5
    assert calls == [0.5]
