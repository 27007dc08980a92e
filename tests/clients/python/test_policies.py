"""demogym.MlpPolicy against the C++ network, and the execution protocol run
client-side (evaluate) against the server's (evaluate_remote, `demogym
evaluate`)."""
import json

import numpy as np
import pytest

import demogym
from demogym.learning.policies import Scaling
from outcomes import assert_same_outcomes

ENV = "CartPoleSwingUp-v0"
NAMES = ["x", "x_dot", "theta", "theta_dot"]


@pytest.fixture(scope="module")
def trained(cli, endpoint, tmp_path_factory):
    """A policy trained by `demogym train` on a small teacher-1 dataset."""
    root = tmp_path_factory.mktemp("policy")
    cli("collect", ENV, "--teacher", "bangbang-pd", "--episodes", 2, "--duration", 20,
        "--sensor-noise-deg", 1, "--actuator-noise-power", 0.1, "--out", root / "data",
        "--endpoint", endpoint)
    cli("train", root / "data", "--hidden", 5, "--epochs", 60, "--goal", 0.1,
        "--inputs", "theta,theta_dot", "--out", root / "policy.json", "--endpoint", endpoint)
    return root / "policy.json"


def random_policy(seed=1):
    """Two hidden layers (tansig, logsig; odd and even widths), sin/cos
    inputs, z-score input and mapminmax output scaling."""
    rng = np.random.default_rng(seed)
    sizes = [4, 7, 4, 1]
    n = sum(sizes[l] * (sizes[l - 1] + 1) for l in range(1, len(sizes)))
    return demogym.MlpPolicy(
        sizes, ["tansig", "logsig", "purelin"], 1.5 * rng.normal(size=n),
        Scaling("zscore", rng.normal(size=4), rng.uniform(0.5, 2.0, size=4)),
        Scaling("mapminmax", np.array([0.3]), np.array([0.2])), ENV,
        ["sin(theta)", "cos(theta)", "theta_dot", "x_dot"], ["force"])


def test_outputs_equal_the_cpp_network(endpoint):
    """The server's PolicyController output at every observation of 50 short
    episodes from random starts with sensor noise (1050 inputs) is what the
    numpy network computes, to 1e-12 (on the default SSE2 build of the C++
    side the two agree bit for bit)."""
    policy = random_policy()
    result = demogym.evaluate_remote(policy, ENV, protocol="random:50,7", sensor_noise_deg=1,
                                     duration_s=0.2, endpoint=endpoint, return_trajectories=True)
    episodes = [e["trajectory"] for e in result["per_episode"]]
    obs = np.concatenate([e.observations for e in episodes])
    cpp = np.concatenate([e.teacher_actions for e in episodes])  # the controller's outputs
    assert obs.shape[0] >= 1000 and np.ptp(cpp) > 1.0
    ours = policy.bind(NAMES)(obs)
    assert ours.shape == cpp.shape
    assert np.max(np.abs(ours - cpp)) <= 1e-12
    # one observation at a time gives the same as the batch
    assert np.array_equal(np.stack([policy(o) for o in obs[:50]]), ours[:50])
    assert policy.act(obs[0]).shape == (1,)


def test_load_a_trained_policy(trained, tmp_path, cli, endpoint):
    policy = demogym.MlpPolicy.load(trained)
    raw = json.loads(trained.read_text())
    assert policy.layer_sizes == raw["layer_sizes"] == [2, 5, 1]
    assert policy.activations == ["tansig", "purelin"]
    assert policy.observation_layout == ["theta", "theta_dot"] and policy.action_layout == ["force"]
    assert policy.input_scaling.kind == "mapminmax" and policy.env_id == ENV
    with pytest.raises(ValueError, match="observation names"):
        policy(np.zeros(4))
    policy.bind(NAMES)
    x = np.array([[3.0, 0.5], [0.1, -0.2]])
    obs = np.array([[0, 0, 3.0, 0.5], [0, 0, 0.1, -0.2]])
    assert np.array_equal(policy(obs), policy.forward(x))
    # a saved copy reads back the same, here and in C++
    policy.save(tmp_path / "copy.json")
    copy = demogym.MlpPolicy.load(tmp_path / "copy.json", observation_names=NAMES)
    assert np.array_equal(copy(obs), policy(obs)) and copy.to_dict() == policy.to_dict()
    cli("evaluate", ENV, "--policy", tmp_path / "copy.json", "--protocol", "random:1,0",
        "--duration", 1, "--endpoint", endpoint)


def test_client_evaluate_equals_server_evaluate_grid36(trained, cli, endpoint):
    policy = demogym.MlpPolicy.load(trained)
    client = demogym.evaluate(policy, ENV, protocol="grid36", sensor_noise_deg=1,
                              duration_s=15, endpoint=endpoint)
    server = demogym.evaluate_remote(trained, ENV, protocol="grid36", sensor_noise_deg=1,
                                     duration_s=15, endpoint=endpoint)
    assert client["episodes"] == 36 and client["protocol"] == "grid36"
    assert [e["initial_state"][2] for e in client["per_episode"]] == \
        [k * np.pi / 18 for k in range(36)]
    assert [e["seed"] for e in client["per_episode"]] == list(range(1000000, 1000036))
    assert_same_outcomes(client, server)
    # and the CLI's JSON (the same server-side Evaluate)
    out = cli("evaluate", ENV, "--policy", trained, "--protocol", "grid36",
              "--sensor-noise-deg", 1, "--duration", 15, "--json", "--endpoint", endpoint)
    assert_same_outcomes(client, json.loads(out.stdout))


def test_client_evaluate_equals_server_evaluate_random(trained, endpoint):
    policy = demogym.MlpPolicy.load(trained)
    kwargs = dict(protocol="random:6,7", sensor_noise_deg=1, duration_s=12, endpoint=endpoint)
    client = demogym.evaluate(policy, ENV, batch=4, **kwargs)  # two vector handles
    server = demogym.evaluate_remote(trained, ENV, **kwargs)
    assert [e["seed"] for e in client["per_episode"]] == list(range(7, 13))
    assert_same_outcomes(client, server)


def test_evaluate_a_plain_callable(trained, endpoint):
    policy = demogym.MlpPolicy.load(trained, observation_names=NAMES)
    kwargs = dict(protocol="random:3,1", duration_s=2, endpoint=endpoint)
    calls = []

    def controller(obs):
        calls.append(obs.shape)
        return policy(obs)
    a = demogym.evaluate(controller, ENV, **kwargs)
    assert set(calls) == {(3, 4)}  # it takes the batch, so it gets the batch
    assert_same_outcomes(a, demogym.evaluate(policy, ENV, **kwargs), tol=0)


def test_evaluate_remote_with_a_teacher(endpoint):
    r = demogym.evaluate_remote(None, ENV, teacher="bangbang-pd", protocol="random:2,0",
                                duration_s=12, endpoint=endpoint)
    assert r["episodes"] == 2 and len(r["per_episode"]) == 2
    assert r["success_rate"] == r["successes"] / 2
    with pytest.raises(demogym.DemogymError) as err:
        demogym.evaluate_remote(None, ENV, teacher="no-such-teacher", endpoint=endpoint)
    assert "no-such-teacher" in err.value.message


def test_bad_evaluations(endpoint, trained):
    policy = demogym.MlpPolicy.load(trained)
    with pytest.raises(ValueError, match="unknown execution protocol"):
        demogym.evaluate(policy, ENV, protocol="grid37", endpoint=endpoint)
    with pytest.raises(ValueError, match="trained on CartPoleSwingUp-v0"):
        demogym.evaluate(policy, "CartPoleSwingUpHome-v0", endpoint=endpoint)
    with pytest.raises(demogym.InvalidArgumentError, match="trained on"):
        demogym.evaluate_remote(policy, "CartPoleSwingUpHome-v0", endpoint=endpoint)
    with pytest.raises(demogym.InvalidArgumentError, match="protocol"):
        demogym.evaluate_remote(policy, ENV, protocol="random:0,1x", endpoint=endpoint)
    with pytest.raises(ValueError, match="one controller"):
        demogym.evaluate_remote(None, ENV, endpoint=endpoint)


def test_bad_policy_files(tmp_path, trained):
    raw = json.loads(trained.read_text())
    cases = {
        "format": ({**raw, "format": "other"}, "format"),
        "weights": ({**raw, "weights": raw["weights"][:-1]}, "weights"),
        "activation": ({**raw, "activations": ["relu", "purelin"]}, "unknown activation"),
        "layout": ({**raw, "observation_layout": ["theta"]}, "observation_layout"),
    }
    for name, (content, message) in cases.items():
        path = tmp_path / f"{name}.json"
        path.write_text(json.dumps(content))
        with pytest.raises(ValueError, match=message):
            demogym.MlpPolicy.load(path)
    (tmp_path / "broken.json").write_text("{")
    with pytest.raises(ValueError, match="not valid JSON"):
        demogym.MlpPolicy.load(tmp_path / "broken.json")
    with pytest.raises(ValueError, match="not an observation component"):
        demogym.MlpPolicy.load(trained, observation_names=["a", "b"])
