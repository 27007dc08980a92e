"""metadata.json's env_spec and eval_env_spec: Gymnasium's EnvSpec.to_json()
of demogym/<EnvId> with the collect's options as kwargs, so that Minari's
recover_environment() (EnvSpec.from_json, then gymnasium.make) gives a
working env after `import demogym`. Written by the C++ dataset writer
(learners/gymnasium_spec.cc) and by Python's demogym.collect. The Gymnasium
parts run in a subprocess that imports Gymnasium (installed, else the peers'
copy); the real Minari reader runs where `minari` is importable."""
import importlib.util
import json
import os
import pathlib
import subprocess
import sys
import textwrap

import pytest

import demogym
from demogym.registration import env_spec_json
from peers import PEERS, gymnasium_path

HERE = pathlib.Path(__file__).resolve().parent
REPO = HERE.parents[2]
GYMNASIUM = gymnasium_path()
needs_gymnasium = pytest.mark.skipif(
    GYMNASIUM is None, reason=f"needs Gymnasium: neither `import gymnasium` nor {PEERS} works")

# string, exponent and whole numbers: the layouts where C++ and Python could differ
OPTIONS = ["--sensor-noise-deg", "1", "--actuator-noise-power", "0.1",
           "--option", "angle_wrap=pi", "--option", "start_noise_std=1e-05",
           "--option", "force_limit=15"]


@pytest.fixture(scope="module")
def collected(tmp_path_factory, cli) -> pathlib.Path:
    out = tmp_path_factory.mktemp("minari") / "swingup"
    cli("collect", "CartPoleSwingUp-v0", "--teacher", "bangbang-pd", "--episodes", "2",
        "--duration", "3", *OPTIONS, "--out", out)
    return out


def _metadata(dataset: pathlib.Path) -> dict:
    return json.loads((dataset / "data" / "metadata.json").read_text())


def test_cpp_writes_the_env_spec_with_the_collects_options(collected):
    meta = _metadata(collected)
    options = meta["demogym"]["env_options"]
    assert options == {"sensor_noise_deg": 1.0, "actuator_noise_power": 0.1,
                       "angle_wrap": "pi", "start_noise_std": 1e-05, "force_limit": 15.0}
    assert isinstance(meta["env_spec"], str) and meta["eval_env_spec"] == meta["env_spec"]
    spec = json.loads(meta["env_spec"])
    assert spec["id"] == "demogym/CartPoleSwingUp-v0"
    assert spec["kwargs"] == {"env_id": "CartPoleSwingUp-v0", **options}
    # the env's own episode length under the options (the collect's --duration is provenance)
    assert spec["max_episode_steps"] == meta["demogym"]["max_episode_steps"] == 3000
    # the same bytes as Python's json.dumps of the same fields (Gymnasium's to_json layout)
    assert meta["env_spec"] == env_spec_json("CartPoleSwingUp-v0", options, 3000)


def test_python_collect_writes_the_same_env_spec(collected, tmp_path, endpoint):
    out = tmp_path / "python"
    demogym.collect("CartPoleSwingUp-v0", teacher="bangbang-pd", episodes=1, duration_s=1,
                    sensor_noise_deg=1.0, actuator_noise_power=0.1, angle_wrap="pi",
                    start_noise_std=1e-05, force_limit=15.0, out=out, endpoint=endpoint)
    meta = _metadata(out)
    assert meta["eval_env_spec"] == meta["env_spec"] == _metadata(collected)["env_spec"]


RECOVER = textwrap.dedent("""
    import dataclasses, json, sys
    import numpy as np
    import gymnasium
    from gymnasium.envs.registration import EnvSpec
    import demogym

    meta = json.load(open(sys.argv[1]))
    options = meta["demogym"]["env_options"]
    # what Minari's recover_environment() does
    spec = EnvSpec.from_json(meta["env_spec"])
    env = gymnasium.make(spec)
    assert env.unwrapped.options == options, (env.unwrapped.options, options)
    assert env.spec.max_episode_steps == env.unwrapped.max_episode_steps == 3000
    assert env.action_space.high[0] == 15.0  # force_limit
    # Gymnasium's own JSON of the registered spec re-made with the same kwargs
    registered = gymnasium.spec("demogym/CartPoleSwingUp-v0")
    expected = dataclasses.replace(registered, kwargs={**registered.kwargs, **options},
                                   max_episode_steps=3000)
    assert expected.to_json() == meta["env_spec"], (expected.to_json(), meta["env_spec"])
    assert EnvSpec.from_json(meta["eval_env_spec"]) == spec
    # a working env: the same steps as demogym.make with the same options and seed
    direct = demogym.make("CartPoleSwingUp-v0", **options)
    a, _ = env.reset(seed=5)
    b, _ = direct.reset(seed=5)
    assert np.array_equal(a, b)
    for action in np.random.default_rng(0).uniform(-15, 15, (200, 1)):
        x, y = env.step(action), direct.step(action)
        assert np.array_equal(x[0], y[0]) and x[1:4] == y[1:4], (x, y)
    env.close(); direct.close()
    if sys.argv[2] == "minari":
        import minari
        dataset = minari.MinariDataset(sys.argv[3])
        recovered = dataset.recover_environment()
        assert recovered.unwrapped.options == options
        recovered.reset(seed=0); recovered.step(recovered.action_space.sample())
        recovered.close()
        evaluation = dataset.recover_environment(eval_env=True)
        assert evaluation.unwrapped.options == options
        evaluation.close()
    print("ok")
    """)


def _recover(dataset: pathlib.Path, reader: str) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        p for p in (str(REPO / "clients" / "python"), GYMNASIUM) if p)
    return subprocess.run([sys.executable, "-c", RECOVER, str(dataset / "data" / "metadata.json"),
                           reader, str(dataset / "data")],
                          capture_output=True, text=True, timeout=120, env=env)


@needs_gymnasium
def test_gymnasium_recovers_a_working_env_with_the_collects_options(collected):
    result = _recover(collected, "gymnasium")
    assert result.returncode == 0 and result.stdout.strip() == "ok", result.stderr


@needs_gymnasium
def test_minaris_recover_environment(collected):
    if importlib.util.find_spec("minari") is None:
        pytest.skip("minari is not importable (not a Debian package; `pip install minari` "
                    "runs the real reader here); the Gymnasium part ran above")
    result = _recover(collected, "minari")
    assert result.returncode == 0 and result.stdout.strip() == "ok", result.stderr
