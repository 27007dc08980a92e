"""Policies whose inputs read past observations ("b[-1]", docs/design.md
§7.3–§7.4): the hand-computed case of tests/learners/features_test.cc, the
client's FeatureHistory against the server's PolicyController on a real env,
the policy file's history record and its refusals."""
import json
import math

import numpy as np
import pytest

import demogym
from demogym.data.features import (FeatureHistory, episode_features, history_steps,
                              parse_features, parse_history_features)
from demogym.learning.policies import Scaling
from outcomes import assert_same_outcomes

NAMES = ["a", "b"]
INPUTS = ["a", "b[-1]", "sin(a)[-2]"]
EPISODE = np.array([[0.5, 1], [1.5, 2], [2.5, 3], [3.5, 4]])
# by hand, as features_test.cc: a_t, b_{max(t-1,0)}, sin(a_{max(t-2,0)})
EXPECTED = np.array([[0.5, 1, math.sin(0.5)], [1.5, 1, math.sin(0.5)],
                     [2.5, 2, math.sin(0.5)], [3.5, 3, math.sin(1.5)]])


def test_hand_computed_case_over_an_episode_and_step_by_step():
    parsed = parse_history_features(INPUTS, NAMES)
    assert parsed == [(0, "value", 0), (1, "value", 1), (0, "sin", 2)]
    assert history_steps(INPUTS) == 3 and history_steps(["a", "sin(b)"]) == 1
    assert np.array_equal(episode_features(EPISODE, parsed), EXPECTED)  # bit for bit
    history = FeatureHistory(parsed)
    for _ in range(2):  # reset forgets the episode
        history.reset()
        steps = np.stack([history(o) for o in EPISODE])
        assert np.array_equal(steps, EXPECTED)
    history.reset()  # a batch of two episodes stepped together
    batch = np.stack([history(np.stack([o, o + 1])) for o in EPISODE])
    assert np.array_equal(batch[:, 0], EXPECTED)
    assert np.array_equal(batch[:, 1], episode_features(EPISODE + 1, parsed))
    with pytest.raises(ValueError, match="call reset"):
        history(EPISODE[:3])


def test_lagged_features_need_the_history():
    with pytest.raises(ValueError, match="reads a past observation"):
        parse_features(INPUTS, NAMES)
    for bad in ["a[-0]", "a[-65]", "a[-x]", "[-1]"]:
        with pytest.raises(ValueError, match=r"NAME\[-k\]|not an observation component"):
            parse_history_features([bad], NAMES)


CART = "CartPoleSwingUp-v0"
CART_LAYOUT = ["theta", "theta_dot", "theta[-1]", "theta_dot[-3]", "sin(x)[-2]"]


def history_policy(seed=3):
    rng = np.random.default_rng(seed)
    sizes = [5, 6, 1]
    n = sum(sizes[l] * (sizes[l - 1] + 1) for l in range(1, len(sizes)))
    return demogym.MlpPolicy(sizes, ["tansig", "purelin"], rng.normal(size=n),
                             Scaling("zscore", np.zeros(5), np.full(5, 0.7)),
                             Scaling("mapminmax", np.array([0.0]), np.array([0.1])), CART,
                             CART_LAYOUT, ["force"])


def test_client_history_equals_the_servers(endpoint):
    """Client-side evaluate (FeatureHistory, one vector handle of 2 per
    chunk) against the server's Evaluate (PolicyController): the same
    episodes (steps, states), so the same history and padding on both sides."""
    policy = history_policy()
    kwargs = dict(protocol="random:4,7", sensor_noise_deg=1, duration_s=2, endpoint=endpoint)
    client = demogym.evaluate(policy, CART, batch=2, **kwargs)
    server = demogym.evaluate_remote(policy, CART, **kwargs)
    assert_same_outcomes(client, server)  # rewards summed in another order: 1e-9
    # the history matters: the same net fed the current observation in every slot differs
    static = history_policy()
    static.observation_layout = ["theta", "theta_dot", "theta", "theta_dot", "sin(x)"]
    other = demogym.evaluate_remote(static, CART, **kwargs)
    assert [e["total_reward"] for e in other["per_episode"]] != \
        [e["total_reward"] for e in server["per_episode"]]


def test_policy_file_round_trip_and_refusals(tmp_path):
    policy = history_policy()
    path = tmp_path / "p.json"
    policy.save(path)
    raw = json.loads(path.read_text())
    assert raw["version"] == 2 and raw["history_steps"] == 4
    back = demogym.MlpPolicy.load(path, observation_names=["x", "x_dot", "theta", "theta_dot"])
    assert back.history_steps == 4 and back.to_dict() == policy.to_dict()
    obs = np.random.default_rng(0).normal(size=(5, 4))
    policy.bind(["x", "x_dot", "theta", "theta_dot"])
    first = np.stack([policy.act(o) for o in obs])
    policy.reset()
    assert np.array_equal(np.stack([policy.act(o) for o in obs]), first)
    assert np.array_equal(np.stack([back.act(o) for o in obs]), first)
    cases = {
        "v1": ({**raw, "version": 1}, "only a version 2 file"),
        "missing": ({k: v for k, v in raw.items() if k != "history_steps"},
                    "'history_steps' is None"),
        "wrong": ({**raw, "history_steps": 2}, "the inputs read 4 observations"),
        "v3": ({**raw, "version": 3}, "reads versions 1 and 2"),
    }
    for name, (content, message) in cases.items():
        bad = tmp_path / f"{name}.json"
        bad.write_text(json.dumps(content))
        with pytest.raises(ValueError, match=message):
            demogym.MlpPolicy.load(bad)


def test_python_training_inputs_equal_the_cpp_trainings(cli, endpoint, tmp_path):
    """`demogym train` with lagged inputs against Dataset.to_transitions of
    the same dataset: the same input columns (the scaling the C++ side fitted
    on them, min and max of each) and the same training MSE of the net."""
    inputs = ["theta", "theta[-1]", "sin(x)[-2]", "theta_dot[-5]"]
    cli("collect", CART, "--teacher", "bangbang-pd", "--episodes", 3, "--duration", 2,
        "--init", "random", "--sensor-noise-deg", 1, "--out", tmp_path / "data",
        "--endpoint", endpoint)
    cli("train", tmp_path / "data", "--hidden", 3, "--epochs", 2, "--inputs", ",".join(inputs),
        "--out", tmp_path / "p.json", "--quiet")
    policy = demogym.MlpPolicy.load(tmp_path / "p.json")
    assert policy.history_steps == 6
    x, y = demogym.load_dataset(tmp_path / "data").to_transitions(inputs=inputs)
    lo, hi = x.min(axis=0), x.max(axis=0)
    assert np.array_equal(policy.input_scaling.offset, 0.5 * lo + 0.5 * hi)
    assert np.array_equal(policy.input_scaling.scale, 2.0 / (hi - lo))
    mse = float(np.mean((policy.forward(x) - y) ** 2))
    assert mse == pytest.approx(policy.training["mse_final"], rel=1e-12)
