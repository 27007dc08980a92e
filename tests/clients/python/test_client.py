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
    # the server's defaults of the shared-server bounds (docs/design.md §11.9)
    assert limits.max_step_substeps == 524288 and limits.max_unread_reply_bytes == 64 << 20
    assert limits.max_unread_reply_bytes_total == 1 << 30
    assert limits.max_queued_request_bytes == 8 << 20
    assert demogym.list_envs(endpoint)[ENV].max_episode_steps == 3000


def test_limits_read_every_field_of_the_message():
    """demogym.client.Limits has one attribute per field of pb.Limits (so a
    limit the server reports is never dropped), read with its type."""
    import dataclasses
    from demogym.specs import Limits, limits_from_wire
    fields = [f.name for f in pb.Limits.DESCRIPTOR.fields]
    assert [f.name for f in dataclasses.fields(Limits)] == fields
    message = pb.Limits(**{name: 7 for name in fields})
    message.idle_expiry_s = 2.5
    limits = limits_from_wire(message)
    assert limits.idle_expiry_s == 2.5 and isinstance(limits.max_batch, int)
    assert all(getattr(limits, name) == 7 for name in fields if name != "idle_expiry_s")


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
    with pytest.raises(demogym.InvalidArgumentError,
                       match="'not-an-endpoint' has no transport: use tcp://not-an-endpoint:5555"):
        Client("not-an-endpoint")
    with pytest.raises(demogym.InvalidArgumentError, match="timeout_s"):
        Client("tcp://127.0.0.1:1", timeout_s=0)


def test_endpoint_without_transport_is_refused():
    """"HOST:PORT" is not a ZeroMQ endpoint: the message gives the fixed one."""
    with pytest.raises(demogym.InvalidArgumentError) as err:
        Client("127.0.0.1:5602")
    assert "endpoint '127.0.0.1:5602' has no transport: use tcp://127.0.0.1:5602" in str(err.value)
    # also as one of several servers, and through make()
    with pytest.raises(demogym.InvalidArgumentError, match="'127.0.0.1:5603' has no transport"):
        Client("tcp://127.0.0.1:5602,127.0.0.1:5603")
    with pytest.raises(demogym.InvalidArgumentError, match="has no port"):
        demogym.make("CartPoleSwingUp-v0", endpoint="tcp://127.0.0.1")


def test_unresolvable_host_says_so_at_once():
    """A host name that does not resolve (the reserved .invalid domain never
    does) is named when the client is made, not after the tries time out as
    if no server were running."""
    endpoint = "tcp://no-such-host.invalid:5555"
    start = time.monotonic()
    with pytest.raises(demogym.InvalidArgumentError) as err:
        Client(endpoint, timeout_s=5, tries=3)
    assert time.monotonic() - start < 5.0  # no try was made
    message = str(err.value)
    assert f"endpoint '{endpoint}'" in message
    assert "the host 'no-such-host.invalid' does not resolve" in message
    assert "running" not in message
    assert not isinstance(err.value, TimeoutError)
    # a name that resolves is accepted (nothing listens: the usual timeout)
    with pytest.raises(demogym.ServerUnavailableError, match="running"):
        with Client(f"tcp://localhost:{free_port()}", timeout_s=0.3, tries=1) as client:
            client.call("ping", pb.Ping())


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
