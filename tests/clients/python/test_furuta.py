"""FurutaSwingUp-v0 from Python: the execution grid the server sends in the
spec, and the execution protocol run client-side (evaluate) against the
server's (evaluate_remote) for a policy trained on furuta-energy-lqr
demonstrations."""
import numpy as np
import pytest

import demogym
from outcomes import assert_same_outcomes

ENV = "FurutaSwingUp-v0"


@pytest.fixture(scope="module")
def trained(cli, endpoint, tmp_path_factory):
    """A small policy trained by `demogym train` on two short demonstrations."""
    root = tmp_path_factory.mktemp("furuta")
    cli("collect", ENV, "--teacher", "furuta-energy-lqr", "--episodes", 2, "--init", "random",
        "--duration", 10, "--sensor-noise-deg", 1, "--out", root / "data", "--endpoint", endpoint)
    cli("train", root / "data", "--hidden", 5, "--epochs", 30, "--target", "teacher",
        "--inputs", "alpha,alpha_dot,sin(beta),cos(beta),beta_dot", "--out",
        root / "policy.json", "--endpoint", endpoint)
    return root / "policy.json"


def test_every_env_sends_its_execution_grid(endpoint):
    specs = demogym.list_envs(endpoint)
    for env_id, spec in specs.items():
        assert len(spec.execution_grid) == 36, env_id
        assert all(s.shape == (spec.state_dim,) for s in spec.execution_grid), env_id
    grid = specs[ENV].execution_grid
    beta = specs[ENV].state_names.index("beta")
    assert [s[beta] for s in grid] == [k * np.pi / 18 for k in range(36)]
    assert all(np.count_nonzero(s) == (1 if k else 0) for k, s in enumerate(grid))


def test_the_grid_follows_the_env_options(endpoint):
    # a made env's spec carries the grid for its own options
    with demogym.make(ENV, endpoint=endpoint, T_max=0.4) as env:
        assert env.action_space.high[0] == pytest.approx(0.4)
        assert len(env.demogym_spec.execution_grid) == 36


def test_client_evaluate_equals_server_evaluate_grid36(trained, endpoint):
    policy = demogym.MlpPolicy.load(trained)
    kwargs = dict(protocol="grid36", sensor_noise_deg=1, duration_s=3, endpoint=endpoint)
    client = demogym.evaluate(policy, ENV, **kwargs)
    server = demogym.evaluate_remote(trained, ENV, **kwargs)
    assert client["episodes"] == 36
    assert [e["initial_state"][2] for e in client["per_episode"]] == \
        [k * np.pi / 18 for k in range(36)]
    assert all(e["steps"] == 150 for e in client["per_episode"])
    assert_same_outcomes(client, server)


def test_teacher_swings_up_through_the_python_client(endpoint):
    r = demogym.evaluate_remote(None, ENV, teacher="furuta-energy-lqr", protocol="random:4,7",
                                sensor_noise_deg=1, endpoint=endpoint)
    assert r["successes"] == 4, r["per_episode"]
