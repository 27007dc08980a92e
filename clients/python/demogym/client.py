"""A ZeroMQ DEALER client of demogym-server (docs/design.md §2) and the conversions
between Python values and the wire messages."""
from __future__ import annotations

import dataclasses
import itertools
import math
import os
import time
from typing import Any, Dict, List, Mapping, Optional, Tuple

import numpy as np
import zmq

from demogym import server as _server
from demogym._proto import pb
from demogym.errors import InternalError, InvalidArgumentError, ServerUnavailableError, \
    error_from_server
from demogym.spaces import box

DEFAULT_TIMEOUT_S = 2.5  # per try
DEFAULT_TRIES = 3


# ---------------------------------------------------------------- options

def option_to_wire(name: str, value: Any) -> Any:
    """One Python option value as an OptionValue: bool -> flag, number ->
    number, str -> text, sequences/arrays (nested ones flattened) -> list."""
    out = pb.OptionValue()
    if isinstance(value, (bool, np.bool_)):
        out.flag = bool(value)
    elif isinstance(value, (int, float, np.integer, np.floating)):
        out.number = float(value)
    elif isinstance(value, str):
        out.text = value
    else:
        try:
            values = np.asarray(value, dtype=np.float64).ravel()
        except (TypeError, ValueError) as e:
            raise InvalidArgumentError(
                f"option '{name}' must be a number, bool, string or list of numbers, "
                f"got {type(value).__name__}") from e
        out.list.values.extend(values.tolist())
        out.list.SetInParent()
    return out


def options_to_wire(options: Optional[Mapping[str, Any]], target: Any) -> None:
    """Fills a map<string, OptionValue> field."""
    for name, value in (options or {}).items():
        target[name].CopyFrom(option_to_wire(name, value))


def option_from_wire(value: Any) -> Any:
    kind = value.WhichOneof("kind")
    if kind == "number":
        return value.number
    if kind == "text":
        return value.text
    if kind == "flag":
        return value.flag
    if kind == "list":
        return list(value.list.values)
    return None


# ---------------------------------------------------------------- specs

@dataclasses.dataclass
class EnvSpec:
    """What the server reports about an env (EnvSpec message). `id` and
    `max_episode_steps` are named as in gymnasium's EnvSpec."""
    id: str
    description: str
    observation_space: Any
    action_space: Any
    observation_names: List[str]
    observation_units: List[str]
    action_names: List[str]
    action_units: List[str]
    dt: float
    max_episode_steps: int
    teachers: List[str]
    tasks: List[str]
    options: Dict[str, Any]  # name -> default
    option_descriptions: Dict[str, str]
    state_dim: int
    state_names: List[str]
    source: str
    # grid36's start states (docs/design.md §8) for the options the env was made with
    execution_grid: List[np.ndarray] = dataclasses.field(default_factory=list)

    @property
    def obs_dim(self) -> int:
        return int(self.observation_space.shape[0])

    @property
    def act_dim(self) -> int:
        return int(self.action_space.shape[0])


def _space_from_wire(space: Any) -> Any:
    shape = tuple(space.shape) or (len(space.low),)
    if len(space.low) != math.prod(shape) or len(space.high) != math.prod(shape):
        raise InternalError("the server sent a Space whose bounds do not match its shape")
    return box(list(space.low), list(space.high))


def spec_from_wire(spec: Any) -> EnvSpec:
    return EnvSpec(
        id=spec.id, description=spec.description,
        observation_space=_space_from_wire(spec.observation_space),
        action_space=_space_from_wire(spec.action_space),
        observation_names=list(spec.observation_space.names),
        observation_units=list(spec.observation_space.units),
        action_names=list(spec.action_space.names),
        action_units=list(spec.action_space.units),
        dt=spec.dt, max_episode_steps=int(spec.max_episode_steps),
        teachers=list(spec.teachers), tasks=list(spec.tasks),
        options={o.name: option_from_wire(o.default_value) for o in spec.options},
        option_descriptions={o.name: o.description for o in spec.options},
        state_dim=int(spec.state_dim), state_names=list(spec.state_names), source=spec.source,
        execution_grid=[np.array(s.values, dtype=np.float64) for s in spec.execution_grid])


@dataclasses.dataclass
class Limits:
    max_message_bytes: int
    max_envs_per_client: int
    max_batch: int
    max_clients: int
    threads: int
    idle_expiry_s: float
    max_episodes: int


# ---------------------------------------------------------------- client

def _read_key_file(path: str, what: str) -> bytes:
    """The Z85 key of a `demogym keygen` file: the first non-comment line."""
    try:
        with open(path, "r", encoding="ascii") as f:
            lines = [ln.strip() for ln in f if ln.strip() and not ln.lstrip().startswith("#")]
    except OSError as e:
        raise InvalidArgumentError(f"cannot read the {what} file '{path}': {e}") from e
    if not lines or len(lines[0]) != 40:
        raise InvalidArgumentError(
            f"'{path}' holds no 40-character Z85 {what}; write one with "
            "`demogym keygen --out PREFIX`")
    return lines[0].encode("ascii")


def _load_curve(server_key: Optional[str], secret_key: Optional[str]) -> Any:
    """(server public, client public, client secret) or None without CURVE."""
    if server_key is None and secret_key is None:
        return None
    if server_key is None or secret_key is None:
        raise InvalidArgumentError(
            "CURVE needs both curve_server_key (the server's .key.pub file) and "
            "curve_secret_key (this client's .key file)")
    if not zmq.has("curve"):
        raise InvalidArgumentError("this pyzmq/libzmq has no CURVE support")
    server_public = _read_key_file(server_key, "server public key")
    secret = _read_key_file(secret_key, "client secret key")
    public = zmq.curve_public(secret)
    return server_public, public, secret


_CODE_NAMES = {v: k for k, v in pb.Error.Code.items()}


class Client:
    """One DEALER socket to one server. Every call has a deadline: a server
    that does not answer raises ServerUnavailableError, never hangs.

    Calls are retried the Lazy Pirate way (ZeroMQ guide, ch. 4): after
    `timeout_s` without a reply the socket is closed and reopened (same
    routing id) and the same request, with the same request_id, is sent
    again, `tries` times in all. The server answers a retry from its reply
    cache, so a retried Step is applied once.

    Without `endpoint`, the process's embedded server is used (started if
    needed, released by close()). Not thread-safe: one Client per thread."""

    reply_type: Any = pb.Reply  # what replies are parsed into (envs: demogym._wire.Reply)

    def __init__(self, endpoint: Optional[str] = None,
                 timeout_s: float = DEFAULT_TIMEOUT_S, tries: int = DEFAULT_TRIES,
                 curve_server_key: Optional[str] = None,
                 curve_secret_key: Optional[str] = None) -> None:
        if not (timeout_s > 0):
            raise InvalidArgumentError(f"timeout_s must be > 0, got {timeout_s}")
        if int(tries) < 1:
            raise InvalidArgumentError(f"tries must be >= 1, got {tries}")
        self.timeout_s = float(timeout_s)
        self.tries = int(tries)
        self._curve = _load_curve(curve_server_key, curve_secret_key)
        self._embedded = endpoint is None
        self.endpoint = _server.acquire(max(timeout_s, 30.0)) if endpoint is None else endpoint
        self._ids = itertools.count(1)
        self._routing_id = b"dg" + os.urandom(8).hex().encode()
        self._socket: Optional[zmq.Socket] = None
        self._pid = os.getpid()
        try:
            self._open()
        except zmq.ZMQError as e:
            self.close()
            raise InvalidArgumentError(
                f"cannot connect to '{self.endpoint}': {e}; use an endpoint like "
                "tcp://127.0.0.1:5555") from e

    def _open(self) -> None:
        """(Re)opens the DEALER socket with this client's routing id."""
        if self._socket is not None:
            self._socket.close(linger=0)
            self._socket = None
        socket = zmq.Context.instance().socket(zmq.DEALER)
        socket.setsockopt(zmq.LINGER, 0)
        socket.setsockopt(zmq.ROUTING_ID, self._routing_id)
        if self._curve is not None:
            server_public, public, secret = self._curve
            socket.curve_serverkey = server_public
            socket.curve_publickey = public
            socket.curve_secretkey = secret
        self._socket = socket
        self._poll_out = zmq.Poller()
        self._poll_out.register(socket, zmq.POLLOUT)
        self._poll_in = zmq.Poller()
        self._poll_in.register(socket, zmq.POLLIN)
        socket.connect(self.endpoint)

    @property
    def closed(self) -> bool:
        return self._socket is None

    def server_alive(self) -> bool:
        """False once an embedded server has been stopped (e.g. at exit)."""
        return not self._embedded or _server.running()

    def close(self) -> None:
        """Closes the socket and releases the embedded server; idempotent."""
        if self._socket is not None:
            self._socket.close(linger=0)
            self._socket = None
            if self._embedded:
                _server.release()

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def call(self, body: str, message: Any, timeout_s: Optional[float] = None,
             tries: Optional[int] = None) -> Any:
        """Sends Request{`body`: message} and returns the reply's matching
        field (Pong for ping); server errors raise DemogymError subclasses."""
        if self._socket is None:
            raise InvalidArgumentError("the client is closed")
        if os.getpid() != self._pid:
            raise InvalidArgumentError("a demogym client cannot be used after fork; make a new one")
        timeout = self.timeout_s if timeout_s is None else float(timeout_s)
        tries = self.tries if tries is None else max(1, int(tries))
        request = pb.Request(request_id=next(self._ids))
        getattr(request, body).CopyFrom(message)
        payload = request.SerializeToString()
        for attempt in range(1, tries + 1):
            reply = self._try_once(payload, request.request_id, timeout)
            if reply is not None:
                break
            if attempt == tries:
                raise ServerUnavailableError(
                    f"no reply from {self.endpoint} within {timeout:g} s, {tries} "
                    f"{'try' if tries == 1 else 'tries'}; is demogym-server running there? "
                    "(raise timeout_s if requests are slow)")
            self._open()  # Lazy Pirate: a fresh socket, the same request
        if reply.HasField("error") and reply.error.code != pb.Error.OK:
            raise error_from_server(_CODE_NAMES.get(reply.error.code, "INTERNAL"),
                                    reply.error.message)
        expected = "pong" if body == "ping" else body
        if reply.WhichOneof("body") != expected:
            raise InternalError(
                f"the server answered a {body} request with "
                f"{reply.WhichOneof('body') or 'nothing'}; is {self.endpoint} a "
                "demogym-server of protocol version 1?")
        return getattr(reply, expected)

    def _try_once(self, payload: bytes, request_id: int, timeout: float) -> Any:
        """Sends `payload` once; the reply to `request_id`, or None after
        `timeout` seconds."""
        deadline = time.monotonic() + timeout
        socket = self._socket
        while True:
            try:
                socket.send(payload, zmq.NOBLOCK)
                break
            except zmq.Again:
                remaining = deadline - time.monotonic()
                if remaining <= 0 or not self._poll_out.poll(remaining * 1000 + 1):
                    return None
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0 or not self._poll_in.poll(remaining * 1000 + 1):
                return None
            frames = socket.recv_multipart(zmq.NOBLOCK)
            if not frames:
                continue
            reply = self.reply_type()
            try:
                reply.ParseFromString(frames[-1])
            except Exception as e:  # google.protobuf.message.DecodeError
                raise InternalError(
                    f"malformed reply from {self.endpoint}; is it a demogym-server?") from e
            if reply.request_id != request_id:
                continue  # a late reply to an earlier, timed-out request
            return reply

    # convenience calls

    def ping(self) -> str:
        return self.call("ping", pb.Ping()).server

    def list_envs(self) -> Tuple[Dict[str, EnvSpec], Limits]:
        reply = self.call("list_envs", pb.ListEnvs())
        specs = {s.id: spec_from_wire(s) for s in reply.envs}
        lim = reply.limits
        limits = Limits(int(lim.max_message_bytes), int(lim.max_envs_per_client),
                        int(lim.max_batch), int(lim.max_clients), int(lim.threads),
                        float(lim.idle_expiry_s), int(lim.max_episodes))
        return specs, limits

    def env_spec(self, env_id: str) -> EnvSpec:
        """The spec of `env_id` from ListEnvs; NotFoundError names the known ids."""
        specs, _ = self.list_envs()
        if env_id not in specs:
            from demogym.errors import NotFoundError
            raise NotFoundError(f"unknown env id '{env_id}'; known envs: {', '.join(specs)}")
        return specs[env_id]


def list_envs(endpoint: Optional[str] = None,
              timeout_s: float = DEFAULT_TIMEOUT_S) -> Dict[str, EnvSpec]:
    """Every env's spec, by id."""
    with Client(endpoint, timeout_s) as client:
        return client.list_envs()[0]
