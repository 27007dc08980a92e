"""A ZeroMQ DEALER client of demogym-server (SPEC §2) and the conversions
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

DEFAULT_TIMEOUT_S = 30.0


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
    # grid36's start states (SPEC §8) for the options the env was made with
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


def info_from_wire(info: Any) -> Dict[str, Any]:
    """One Info message as a dict; `success` only on an episode's final step,
    `teacher_action`/`applied_action` only when the server sent them."""
    out: Dict[str, Any] = {
        "action_clipped": bool(info.action_clipped),
        "episode_seed": int(info.episode_seed),
        "elapsed_steps": int(info.elapsed_steps),
        "state": np.array(info.state, dtype=np.float64),
    }
    if info.has_success:
        out["success"] = bool(info.success)
    if info.autoreset:
        out["autoreset"] = True
    if len(info.teacher_action):
        out["teacher_action"] = np.array(info.teacher_action, dtype=np.float64)
    if len(info.applied_action):
        out["applied_action"] = np.array(info.applied_action, dtype=np.float64)
    return out


# ---------------------------------------------------------------- client

_CODE_NAMES = {v: k for k, v in pb.Error.Code.items()}


class Client:
    """One DEALER socket to one server. Every call has a deadline: a server
    that does not answer raises ServerUnavailableError, never hangs.

    Without `endpoint`, the process's embedded server is used (started if
    needed, released by close()). Not thread-safe: one Client per thread."""

    def __init__(self, endpoint: Optional[str] = None,
                 timeout_s: float = DEFAULT_TIMEOUT_S) -> None:
        if not (timeout_s > 0):
            raise InvalidArgumentError(f"timeout_s must be > 0, got {timeout_s}")
        self.timeout_s = float(timeout_s)
        self._embedded = endpoint is None
        self.endpoint = _server.acquire(timeout_s) if endpoint is None else endpoint
        self._ids = itertools.count(1)
        self._socket: Optional[zmq.Socket] = zmq.Context.instance().socket(zmq.DEALER)
        self._socket.setsockopt(zmq.LINGER, 0)
        self._poll_out = zmq.Poller()
        self._poll_out.register(self._socket, zmq.POLLOUT)
        self._poll_in = zmq.Poller()
        self._poll_in.register(self._socket, zmq.POLLIN)
        self._pid = os.getpid()
        try:
            self._socket.connect(self.endpoint)
        except zmq.ZMQError as e:
            self.close()
            raise InvalidArgumentError(
                f"cannot connect to '{self.endpoint}': {e}; use an endpoint like "
                "tcp://127.0.0.1:5555") from e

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

    def call(self, body: str, message: Any, timeout_s: Optional[float] = None) -> Any:
        """Sends Request{`body`: message} and returns the reply's matching
        field (Pong for ping); server errors raise DemogymError subclasses."""
        if self._socket is None:
            raise InvalidArgumentError("the client is closed")
        if os.getpid() != self._pid:
            raise InvalidArgumentError("a demogym client cannot be used after fork; make a new one")
        timeout = self.timeout_s if timeout_s is None else float(timeout_s)
        request = pb.Request(request_id=next(self._ids))
        getattr(request, body).CopyFrom(message)
        payload = request.SerializeToString()
        deadline = time.monotonic() + timeout
        socket = self._socket

        def unavailable() -> ServerUnavailableError:
            return ServerUnavailableError(
                f"no reply from {self.endpoint} within {timeout:g} s; is demogym-server "
                "running there?")

        while True:
            try:
                socket.send(payload, zmq.NOBLOCK)
                break
            except zmq.Again:
                remaining = deadline - time.monotonic()
                if remaining <= 0 or not self._poll_out.poll(remaining * 1000 + 1):
                    raise unavailable() from None
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0 or not self._poll_in.poll(remaining * 1000 + 1):
                raise unavailable()
            frames = socket.recv_multipart(zmq.NOBLOCK)
            if not frames:
                continue
            reply = pb.Reply()
            try:
                reply.ParseFromString(frames[-1])
            except Exception as e:  # google.protobuf.message.DecodeError
                raise InternalError(
                    f"malformed reply from {self.endpoint}; is it a demogym-server?") from e
            if reply.request_id != request.request_id:
                continue  # a late reply to an earlier, timed-out request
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
