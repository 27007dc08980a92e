"""demogym.client: requests with deadlines, errors carrying the server's code
and message, option and spec conversions."""
import socket
import time

import numpy as np
import pytest

import demogym
from demogym._proto import pb
from demogym.client import Client, option_from_wire, option_to_wire

ENV = "CartPoleSwingUp-v0"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_ping_and_list_envs(endpoint):
    with Client(endpoint) as client:
        assert client.ping().startswith("demogym-server")
        specs, limits = client.list_envs()
    assert {ENV, "CartPoleSwingUpHome-v0"} <= set(specs)
    spec = specs[ENV]
    assert spec.obs_dim == 4 and spec.act_dim == 1 and spec.dt == 0.01
    assert spec.observation_units == ["m", "m/s", "rad", "rad/s"]
    assert spec.options["angle_wrap"] == "two_pi" and spec.options["sensor_noise_std"] == []
    assert limits.max_episodes >= 1 and limits.max_batch >= 1 and limits.threads >= 1
    assert demogym.list_envs(endpoint)[ENV].max_episode_steps == 3000


@pytest.mark.parametrize("make", [
    lambda e: demogym.make(ENV, endpoint=e, timeout_s=0.5),
    lambda e: demogym.make_vec(ENV, 2, endpoint=e, timeout_s=0.5),
    lambda e: demogym.collect(ENV, "bangbang-pd", 1, endpoint=e, timeout_s=0.5),
    lambda e: demogym.evaluate_remote(None, ENV, teacher="bangbang-pd", endpoint=e,
                                      timeout_s=0.5),
])
def test_unreachable_server_times_out(make):
    """Nothing listens there: a clear error within the timeout, no hang."""
    endpoint = f"tcp://127.0.0.1:{free_port()}"
    start = time.monotonic()
    with pytest.raises(demogym.ServerUnavailableError) as err:
        make(endpoint)
    elapsed = time.monotonic() - start
    assert 0.45 < elapsed < 5.0
    assert endpoint in str(err.value) and "within 0.5 s" in str(err.value)
    assert isinstance(err.value, TimeoutError)


def test_bad_endpoint():
    with pytest.raises(demogym.InvalidArgumentError, match="cannot connect"):
        Client("not-an-endpoint")
    with pytest.raises(demogym.InvalidArgumentError, match="timeout_s"):
        Client("tcp://127.0.0.1:1", timeout_s=0)


def test_error_codes_and_messages(endpoint):
    with Client(endpoint) as client:
        with pytest.raises(demogym.NotFoundError) as err:
            client.call("close", pb.Close(handle=987654))
        assert err.value.code == "NOT_FOUND" and "987654" in err.value.message
        assert str(err.value).startswith("NOT_FOUND: ")
        assert isinstance(err.value, demogym.DemogymError)
        with pytest.raises(demogym.NotFoundError, match="NoSuchEnv"):
            client.env_spec("NoSuchEnv")
        # the server keeps serving after errors
        assert client.ping()


def test_closed_client_refuses_calls(endpoint):
    client = Client(endpoint)
    client.close()
    client.close()
    with pytest.raises(demogym.InvalidArgumentError, match="closed"):
        client.ping()


@pytest.mark.parametrize("value, expected", [
    (True, True), (False, False), (3, 3.0), (0.5, 0.5), (np.float64(2.0), 2.0),
    ("pi", "pi"), ([1, 2.5], [1.0, 2.5]),
    (np.array([[1.0, 2.0], [3.0, 4.0]]), [1.0, 2.0, 3.0, 4.0]),
    ([], []),
])
def test_option_values_round_trip(value, expected):
    wire = option_to_wire("o", value)
    back = option_from_wire(wire)
    assert back == expected and type(back) is type(expected)


def test_option_of_a_bad_type():
    with pytest.raises(demogym.InvalidArgumentError, match="option 'o'"):
        option_to_wire("o", {"a": 1})


def test_list_option_reaches_the_server(endpoint):
    std = [0.0, 0.0, 0.0, 0.0]
    with demogym.make(ENV, endpoint=endpoint, sensor_noise_std=std, angle_wrap="pi") as e:
        obs, info = e.reset(seed=0, options={"initial_state": [0.0, 0.0, 4.0, 0.0]})
        assert np.isclose(obs[2], 4.0 - 2 * np.pi)  # wrapped to (-pi, pi]
