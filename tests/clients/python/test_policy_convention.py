"""A policy carries its observation convention (docs/design.md §7.4): an
MlpPolicy loaded from a file `demogym train` wrote on angle_wrap=pi data runs
under angle_wrap=pi client-side and server-side without being told, refuses
another value, and a file without the record behaves as before."""
import json

import pytest

import demogym
from demogym._proto import pb
from demogym.client import Client, options_to_wire
from outcomes import assert_same_outcomes

ENV = "CartPoleSwingUp-v0"
PROTOCOL = "random:4,3"
DURATION = 3.0


@pytest.fixture(scope="module")
def files(cli, endpoint, tmp_path_factory):
    """A policy trained on angle_wrap=pi demonstrations, and the same
    document without its record (a file of an older build)."""
    root = tmp_path_factory.mktemp("convention")
    cli("collect", ENV, "--teacher", "bangbang-pd", "--episodes", 2, "--duration", 4,
        "--sensor-noise-deg", 1, "--option", "angle_wrap=pi", "--out", root / "data",
        "--endpoint", endpoint)
    cli("train", root / "data", "--hidden", 3, "--epochs", 20, "--inputs", "theta,theta_dot",
        "--out", root / "policy.json")
    doc = json.loads((root / "policy.json").read_text())
    del doc["observation_options"]
    (root / "old.json").write_text(json.dumps(doc))
    return root / "policy.json", root / "old.json"


def run(policy, endpoint, remote=False, **options):
    evaluate = demogym.evaluate_remote if remote else demogym.evaluate
    return evaluate(policy, ENV, protocol=PROTOCOL, duration_s=DURATION, endpoint=endpoint,
                    **options)


def differs(a, b):
    return any(x["total_reward"] != pytest.approx(y["total_reward"], rel=1e-9)
               for x, y in zip(a["per_episode"], b["per_episode"], strict=True))


def test_the_file_and_the_policy_carry_the_record(files):
    path, old = files
    policy = demogym.MlpPolicy.load(path)
    assert policy.observation_options == {"angle_wrap": "pi"}
    assert policy.to_dict()["observation_options"] == {"angle_wrap": "pi"}
    assert dict(policy.to_wire().observation_options)["angle_wrap"].text == "pi"
    legacy = demogym.MlpPolicy.load(old)
    assert legacy.observation_options == {}
    assert "observation_options" not in legacy.to_dict()
    assert len(legacy.to_wire().observation_options) == 0


def test_client_side_and_server_side_apply_the_record(files, endpoint):
    path, old = files
    policy = demogym.MlpPolicy.load(path)
    implicit = run(policy, endpoint)
    assert_same_outcomes(implicit, run(policy, endpoint, angle_wrap="pi"))
    assert_same_outcomes(implicit, run(path, endpoint, remote=True))
    assert_same_outcomes(implicit, run(policy, endpoint, remote=True, angle_wrap="pi"))
    # the old file runs under the default [0, 2 pi) as before, and differently
    legacy = run(demogym.MlpPolicy.load(old), endpoint)
    assert_same_outcomes(legacy, run(demogym.MlpPolicy.load(old), endpoint,
                                     angle_wrap="two_pi"))
    assert_same_outcomes(legacy, run(old, endpoint, remote=True))
    assert differs(legacy, implicit)


def test_the_server_applies_the_record_of_an_mlp_message(files, endpoint):
    """An Evaluate whose options do not name angle_wrap runs under the Mlp's
    record; one that names another value is INVALID_ARGUMENT."""
    path, _ = files
    policy = demogym.MlpPolicy.load(path)
    message = pb.Evaluate(env_id=ENV, protocol=PROTOCOL, duration_s=DURATION)
    message.policy.CopyFrom(policy.to_wire())
    with Client(endpoint) as client:
        reply = client.call("evaluate", message)
        expected = run(policy, endpoint)
        assert [o.total_reward for o in reply.outcomes] == pytest.approx(
            [e["total_reward"] for e in expected["per_episode"]], rel=1e-9)
        options_to_wire({"angle_wrap": "two_pi"}, message.options)
        with pytest.raises(demogym.InvalidArgumentError) as e:
            client.call("evaluate", message)
    assert 'angle_wrap = "pi"' in str(e.value) and 'angle_wrap = "two_pi"' in str(e.value)


def test_a_conflicting_option_is_refused(files, endpoint):
    path, _ = files
    policy = demogym.MlpPolicy.load(path)
    for remote in (False, True):
        with pytest.raises(ValueError) as e:
            run(policy, endpoint, remote=remote, angle_wrap="two_pi")
        message = str(e.value)
        assert 'angle_wrap = "pi"' in message and 'angle_wrap = "two_pi"' in message
        assert str(path) in message


def test_the_spec_names_the_convention_options(endpoint):
    with Client(endpoint) as client:
        specs, _ = client.list_envs()
    assert specs[ENV].observation_convention == ["angle_wrap"]
    assert specs["FlexArm-v0"].observation_convention == ["accel_units", "observe_deflection",
                                                          "observe_estimate", "task"]
    assert specs["FurutaSwingUp-v0"].observation_convention == []


def test_a_pupil_collect_records_the_pupil_convention(files, endpoint):
    """collect(policy=MlpPolicy) runs the pupil under its convention and the
    dataset says so, so that `train` on it records the same convention."""
    path, _ = files
    pupil = demogym.MlpPolicy.load(path)
    data = demogym.collect(ENV, "bangbang-pd", 1, duration_s=0.5, policy=pupil, beta=0.5,
                           endpoint=endpoint, progress=False)
    assert data.metadata["demogym"]["env_options"]["angle_wrap"] == "pi"
    with pytest.raises(ValueError, match='angle_wrap = "none"'):
        demogym.collect(ENV, "bangbang-pd", 1, duration_s=0.5, policy=pupil,
                        endpoint=endpoint, progress=False, angle_wrap="none")
