"""FlexArm-v0's observe_estimate (the env's Kalman filter estimate in the
observation, docs/design.md §4.4): a policy on the estimate runs client-side
(MlpPolicy reading the components by name) as the server's Evaluate
(PolicyController) runs it, and the filter follows Reset and the seed."""
import numpy as np
import pytest

import demogym
from demogym.learning.policies import Scaling

FLEX = "FlexArm-v0"
Q = ["theta1"] + [f"phi{j}" for j in range(1, 7)] + ["theta2"] + [f"psi{j}" for j in range(1, 7)]
INPUTS = ([n + ("_error_est" if n in ("theta1", "theta2") else "_est") for n in Q] +
          [n + "_dot_est" for n in Q] + ["theta1_target", "theta2_target"])
OPTIONS = {"task": "reach", "observe_estimate": True}


def estimate_policy(seed: int = 4) -> demogym.MlpPolicy:
    rng = np.random.default_rng(seed)
    sizes = [len(INPUTS), 4, 2]
    n = sum(sizes[l] * (sizes[l - 1] + 1) for l in range(1, len(sizes)))
    return demogym.MlpPolicy(sizes, ["tansig", "purelin"], rng.normal(size=n),
                             Scaling("zscore", np.zeros(len(INPUTS)), np.full(len(INPUTS), 20.0)),
                             Scaling("mapminmax", np.zeros(2), np.full(2, 0.5)), FLEX, INPUTS,
                             ["u1", "u2"], observation_options=OPTIONS)


def test_client_estimate_policy_equals_the_servers(endpoint):
    policy = estimate_policy()
    kwargs = dict(protocol="random:4,7", duration_s=0.5, endpoint=endpoint, **OPTIONS)
    client = demogym.evaluate(policy, FLEX, batch=2, **kwargs)
    server = demogym.evaluate_remote(policy, FLEX, **kwargs)
    assert client["successes"] == server["successes"]
    for x, y in zip(client["per_episode"], server["per_episode"], strict=True):
        assert x["steps"] == y["steps"] == 50 and x["seed"] == y["seed"]
        # the whole trajectory through the reward; the final window's length differs by
        # definition (the client reads success_window_s, the env keeps 100 steps)
        assert x["total_reward"] == pytest.approx(y["total_reward"], rel=1e-9, abs=1e-12)
    # the estimate matters: the same net fed a target in place of the estimated rates acts otherwise
    blind = estimate_policy()
    blind.observation_layout = INPUTS[:14] + ["theta1_target"] * 14 + INPUTS[28:]
    other = demogym.evaluate_remote(blind, FLEX, **kwargs)
    assert [e["total_reward"] for e in other["per_episode"]] != \
        [e["total_reward"] for e in server["per_episode"]]


def test_the_estimate_restarts_at_every_reset(endpoint):
    with demogym.make(FLEX, endpoint=endpoint, **OPTIONS) as env:
        names = list(env.demogym_spec.observation_names)
        est = [names.index(n) for n in INPUTS[:28]]
        first, _ = env.reset(seed=11)
        runs = []
        for _ in range(2):
            obs, _ = env.reset(seed=11)
            assert np.array_equal(obs, first)
            trace = [obs[est]]
            for _ in range(20):
                obs, *_ = env.step(np.array([1.0, -0.5]))
                trace.append(obs[est])
            runs.append(np.stack(trace))
        assert np.array_equal(runs[0], runs[1])
        assert np.abs(runs[0][-1, 14:]).max() > 0  # the filter moved: estimated rates
