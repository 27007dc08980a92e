#!/usr/bin/python3
"""MuscleArmReach-v0 from Python: make, collect, the client-side
execution protocol against the server's, and a short muscle-bc run that must
beat an untrained network."""
import json
import math

import numpy as np
import pytest

import demogym
from demogym.learning.policies import MlpPolicy, evaluate, evaluate_remote

ENV = "MuscleArmReach-v0"
NOISE_DEG = 0.5  # the demonstration level (docs/decisions.md)


def test_make_reset_step(endpoint):
    with demogym.make(ENV, endpoint=endpoint) as env:
        assert env.demogym_spec.observation_names == ["theta", "theta_dot", "p1", "p2", "theta_ref"]
        assert env.demogym_spec.action_names == ["u"]
        assert len(env.demogym_spec.execution_grid) == 36
        obs, info = env.reset(seed=5)
        assert obs.shape == (5,)
        assert obs[0] == 0.0 and obs[1] == 0.0 and obs[2] == pytest.approx(3.0)
        assert abs(obs[4]) <= math.radians(50) + 1e-12
        # a full-duty step fills muscle 1, vents muscle 2 and turns the arm towards +theta
        for _ in range(3):
            obs, reward, terminated, truncated, info = env.step([1.0])
        assert obs[2] > 5.0 and obs[3] < 1.0 and obs[0] > 0.0
        assert reward == pytest.approx(-(obs[0] - obs[4]) ** 2)
        assert not terminated and not truncated


def test_collect_writes_a_readable_dataset(endpoint, tmp_path):
    data = demogym.collect(ENV, "muscle-pid", episodes=2, out=tmp_path / "d", init="random",
                           duration_s=5.0, sensor_noise_deg=NOISE_DEG,
                           actuator_noise_power=2.5e-5, endpoint=endpoint, progress=False)
    assert data.total_steps == 100
    loaded = demogym.load_dataset(tmp_path / "d")
    assert loaded.observation_names == ["theta", "theta_dot", "p1", "p2", "theta_ref"]
    for a, b in zip(data.episodes, loaded.episodes):
        assert a.observations.shape == (51, 5)
        np.testing.assert_array_equal(a.observations, b.observations)
        np.testing.assert_array_equal(a.actions, b.actions)
        # theta_ref is the command: never noisy, constant over the episode
        assert np.all(b.observations[:, 4] == b.observations[0, 4])
        # the disturbance makes the applied u differ from the teacher's
        assert np.any(b.actions[:, 0] != b.teacher_actions[:-1, 0])


def test_client_side_grid36_equals_the_servers_episode_by_episode(muscle_bc_run, endpoint):
    """The trained net stepped here (demogym.evaluate) and on the server
    (Evaluate) on the same grid and noise seeds: same outcomes, same final
    windows (the Python net equals the C++ one bit for bit)."""
    policy = MlpPolicy.load(muscle_bc_run / "policy.json")
    client = evaluate(policy, ENV, protocol="grid36", sensor_noise_deg=NOISE_DEG,
                      endpoint=endpoint)
    server = evaluate_remote(policy, ENV, protocol="grid36", sensor_noise_deg=NOISE_DEG,
                             endpoint=endpoint)
    assert client["episodes"] == server["episodes"] == 36
    targets = [e["initial_state"][4] for e in client["per_episode"]]
    np.testing.assert_allclose(np.degrees(targets), np.linspace(-50, 50, 36), atol=1e-9)
    for c, s in zip(client["per_episode"], server["per_episode"]):
        assert c["seed"] == s["seed"]
        assert c["initial_state"] == pytest.approx(s["initial_state"], abs=1e-12)
        assert c["success"] == s["success"], c["index"]
        assert c["final_window_mean"] == pytest.approx(s["final_window_mean"], abs=1e-9)
    assert client["successes"] == server["successes"]


def test_short_muscle_bc_beats_an_untrained_network(muscle_bc_run, endpoint):
    results = json.loads((muscle_bc_run / "results.json").read_text())
    assert results["env_id"] == ENV and results["row"]["target"] == "teacher"
    trained = results["evaluations"]["grid36"]["successes"]
    trained_policy = MlpPolicy.load(muscle_bc_run / "policy.json")
    # the same net, scaling and layout with seeded random weights
    untrained = MlpPolicy.from_dict(dict(trained_policy.to_dict(), weights=np.random.default_rng(
        3).normal(0.0, 0.5, trained_policy.weights.size).tolist()))
    before = evaluate_remote(untrained, ENV, protocol="grid36", sensor_noise_deg=NOISE_DEG,
                             endpoint=endpoint)["successes"]
    assert trained > before, f"trained {trained}/36, untrained {before}/36"
    assert trained >= 18, f"30 epochs should reach at least half of grid36, got {trained}/36"


def test_muscle_pid_through_python_meets_its_bar(endpoint):
    """The teacher itself, server-side, at the demonstration noise (docs/design.md §5: >= 35/36)."""
    r = evaluate_remote(None, ENV, teacher="muscle-pid", protocol="grid36",
                        sensor_noise_deg=NOISE_DEG, endpoint=endpoint)
    assert r["successes"] >= 35
