"""A ZeroMQ DEALER client of demogym-server (docs/design.md §2, §3.8): the
transport alone, with its requests in flight and call_spread. The option
codecs are demogym._options, EnvSpec and Limits demogym.specs, the CURVE key
files demogym._curve and the endpoint check demogym._endpoint; their public
names stay importable from here."""
from __future__ import annotations

import dataclasses
import itertools
import os
import time
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from demogym import server as _server
from demogym._curve import load_curve
from demogym._endpoint import check_endpoint
from demogym._options import option_from_wire, option_to_wire, options_to_wire
from demogym.errors import InternalError, InvalidArgumentError, ServerUnavailableError, \
    error_from_server
from demogym.specs import EnvSpec, Limits, limits_from_wire, spec_from_wire

__all__ = ["DEFAULT_TIMEOUT_S", "DEFAULT_TRIES", "Client", "EnvSpec", "Limits", "check_endpoint",
           "list_envs", "option_from_wire", "option_to_wire", "options_to_wire", "spec_from_wire"]

DEFAULT_TIMEOUT_S = 2.5  # per try
DEFAULT_TRIES = 3
_SERVER_SHIFT = 48  # Make's handles carry the server in bits 48..63 (docs/design.md §11.10)
_HANDLE_BODIES = ("reset", "step", "close")  # pinned to the server that made the handle
# pyzmq and the wire modules (Protobuf's generated module, the reply readers
# and the Step encoder), imported by the first Client (_import_transport), so
# that `import demogym` does without them (docs/design.md §3.8); and pyzmq's
# Cython socket calls, without the Python layer of zmq.Socket's send
zmq: Any = None
pb: Any = None
_reply_reader: Any = None
_step_request: Any = None
_send: Any = None
_recv: Any = None
_set: Any = None
_NOBLOCK = _RCVTIMEO = 0
_CODE_NAMES: Dict[int, str] = {}


def _import_transport() -> None:
    """Imports pyzmq and the wire modules into this module's names, once."""
    global zmq, pb, _reply_reader, _step_request, _send, _recv, _set, _NOBLOCK, _RCVTIMEO
    if zmq is not None:
        return
    import zmq as zmq_module

    from demogym import _proto
    from demogym import _reply_reader as reader, _step_request as encoder
    pb, _reply_reader, _step_request = _proto.pb, reader, encoder
    _CODE_NAMES.update({v: k for k, v in pb.Error.Code.items()})
    _send, _recv, _set = zmq_module.backend.Socket.send, zmq_module.backend.Socket.recv, \
        zmq_module.backend.Socket.set
    _NOBLOCK, _RCVTIMEO = int(zmq_module.NOBLOCK), int(zmq_module.RCVTIMEO)
    zmq = zmq_module
# os.fork()s into this process so far: a Client made before a fork refuses to
# work in the child (checked without a getpid system call per request)
_FORKS = [0]
os.register_at_fork(after_in_child=lambda: _FORKS.__setitem__(0, _FORKS[0] + 1))



def _wait_ms(seconds: float) -> int:
    """A ZMQ_RCVTIMEO that ends after `seconds`: whole ms rounded up, 1 ms to
    2^30 ms (never 0, no wait, or -1, no end)."""
    return max(1, min(int(seconds * 1000) + 1, 1 << 30))


@dataclasses.dataclass
class _Pending:
    """A request on a server's socket whose reply is not read yet (Client.send,
    call_spread): re-sent with the same bytes and id on a retry."""
    request_id: int
    server: int
    payload: bytes
    timeout: float
    body: str


class _Peer:
    """One server of a Client: its endpoint, DEALER socket and send poller."""

    def __init__(self, endpoint: str) -> None:
        self.endpoint = endpoint
        self.socket: Optional[zmq.Socket] = None
        self.poll_out: Any = None
        self.rcvtimeo = -1  # the socket's ZMQ_RCVTIMEO (ms), set only when it changes
        self.dropped = False  # no reply within the tries: skipped while another answers


class Client:
    """One DEALER socket per server. Every call has a deadline: a server
    that does not answer raises ServerUnavailableError, never hangs.

    `endpoint` may name several servers ("A,B,C" or a list, docs/design.md
    §11.10): Reset/Step/Close go to the server that made the handle (Make's
    handle carries it in bits 48..63), other requests round-robin over the
    servers still answering, a server silent for all tries is dropped and the
    request goes to the next; with CURVE every server has the same key.

    Calls are retried the Lazy Pirate way (ZeroMQ guide, ch. 4): after
    `timeout_s` without a reply the socket is closed and reopened (same
    routing id) and the same request, with the same request_id, is sent
    again, `tries` times in all. The server answers a retry from its reply
    cache, so a retried Step is applied once. A reply is awaited by one
    blocking receive with ZMQ_RCVTIMEO (the C++ client's way: fewer system
    calls than poll and a non-blocking receive); replies to older request
    ids are dropped.

    Several requests may be in flight (docs/design.md §3.8): send() and
    send_step() put a request on its server's socket and return its id,
    wait(ids) returns the first of them answered, with the same deadline,
    tries and errors as call(); call_spread runs on the same machinery.

    Without `endpoint`, the process's embedded server is used (started if
    needed, released by close()). Not thread-safe: one Client per thread."""

    # what replies are parsed into: pb.Reply unless set (envs: demogym._reply_reader.Reply)
    reply_type: Any = None

    def __init__(self, endpoint: Union[None, str, Sequence[str]] = None,
                 timeout_s: float = DEFAULT_TIMEOUT_S, tries: int = DEFAULT_TRIES,
                 curve_server_key: Optional[str] = None,
                 curve_secret_key: Optional[str] = None) -> None:
        if not (timeout_s > 0):
            raise InvalidArgumentError(f"timeout_s must be > 0, got {timeout_s}")
        if int(tries) < 1:
            raise InvalidArgumentError(f"tries must be >= 1, got {tries}")
        _import_transport()
        if self.reply_type is None:
            self.reply_type = pb.Reply
        self.timeout_s = float(timeout_s)
        self.tries = int(tries)
        self._curve = load_curve(curve_server_key, curve_secret_key)
        self._embedded = endpoint is None
        if endpoint is None:
            endpoint = _server.acquire(max(timeout_s, 30.0))
        names = endpoint.split(",") if isinstance(endpoint, str) else list(endpoint)
        self.endpoint = ",".join(e.strip() for e in names)
        self._peers = [_Peer(check_endpoint(e.strip())) for e in names]
        self._next_peer = 0
        self._ids = itertools.count(1)
        self._routing_id = b"dg" + os.urandom(8).hex().encode()
        self._socket: Optional[zmq.Socket] = None
        self._peer = self._peers[0]
        self._forks = _FORKS[0]
        # step()'s request templates: (handle, action bytes) -> (bytes after request_id, server)
        self._step_templates: Dict[Tuple[int, int], Tuple[bytes, int]] = {}
        # requests in flight (send, call_spread): by id, in send order; replies read
        # for them, by id; the endpoint of the server that gave none, by id
        self._pending: Dict[int, _Pending] = {}
        self._arrived: Dict[int, Tuple[Any, _Pending]] = {}
        self._failed: Dict[int, str] = {}
        # per server: when its oldest pending request's try began, and which try it is
        self._since = [0.0] * len(self._peers)
        self._tries = [0] * len(self._peers)
        for i, peer in enumerate(self._peers):
            try:
                self._open(i)
            except zmq.ZMQError as e:
                self.close()
                raise InvalidArgumentError(
                    f"cannot connect to '{peer.endpoint}': {e}; use an endpoint like "
                    "tcp://127.0.0.1:5555") from e
        self._use(0)

    def _use(self, i: int) -> None:
        """Makes server i's socket the one _try_once uses."""
        peer = self._peers[i]
        self._peer, self._socket, self._poll_out = peer, peer.socket, peer.poll_out

    def _open(self, i: int) -> None:
        """(Re)opens server i's DEALER socket with this client's routing id."""
        peer = self._peers[i]
        if peer.socket is not None:
            peer.socket.close(linger=0)
            peer.socket = None
        # the in-process embedded server's inproc:// endpoint: in its context
        socket = (_server.context_for(peer.endpoint) or zmq.Context.instance()).socket(zmq.DEALER)
        socket.setsockopt(zmq.LINGER, 0)
        socket.setsockopt(zmq.ROUTING_ID, self._routing_id)
        if self._curve is not None:
            server_public, public, secret = self._curve
            socket.curve_serverkey = server_public
            socket.curve_publickey = public
            socket.curve_secretkey = secret
        peer.socket = socket
        peer.poll_out = zmq.Poller()
        peer.poll_out.register(socket, zmq.POLLOUT)
        peer.rcvtimeo = -1
        socket.connect(peer.endpoint)

    @property
    def closed(self) -> bool:
        return self._socket is None

    def server_alive(self) -> bool:
        """False once an embedded server has been stopped (e.g. at exit)."""
        return not self._embedded or _server.running()

    def close(self) -> None:
        """Closes the socket and releases the embedded server; idempotent."""
        if self._socket is not None or any(p.socket is not None for p in self._peers):
            for peer in self._peers:
                if peer.socket is not None:
                    peer.socket.close(linger=0)
                    peer.socket = None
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
        self._check_usable()
        timeout = self.timeout_s if timeout_s is None else float(timeout_s)
        tries = self.tries if tries is None else max(1, int(tries))
        request = pb.Request(request_id=next(self._ids))
        getattr(request, body).CopyFrom(message)
        servers = self._route(body, request)
        return self._exchange(body, servers, request.SerializeToString(), request.request_id,
                              timeout, tries)

    def step(self, handle: int, actions: np.ndarray) -> Any:
        """call("step", Step{handle, actions}) with the request's bytes built
        directly: request_id's varint, a template kept for the last (handle,
        action count) and the actions' float64 bytes, the bytes
        pb.Request.SerializeToString writes (the template strips the
        handle's server bits, as _route does)."""
        payload, request_id, server = self._step_payload(handle, actions)
        return self._exchange("step", [server], payload, request_id, self.timeout_s, self.tries)

    def _step_payload(self, handle: int, actions: np.ndarray) -> Tuple[bytes, int, int]:
        """A Step request's bytes, id and server (step(), send_step())."""
        self._check_usable()
        data = np.ascontiguousarray(actions, dtype=_step_request.WIRE_F8)
        key = (handle, data.nbytes)
        template = self._step_templates.get(key)
        if template is None:
            if len(self._step_templates) >= 64:
                self._step_templates.clear()
            template = (_step_request.step_prefix(handle & ((1 << _SERVER_SHIFT) - 1), data.nbytes),
                        self._handle_server(handle))
            self._step_templates[key] = template
        request_id = next(self._ids)
        payload = b"".join((_step_request.request_id_bytes(request_id), template[0], data))
        return payload, request_id, template[1]

    # ------------------------------------------------------------ in flight

    def send(self, body: str, message: Any, timeout_s: Optional[float] = None) -> int:
        """Puts Request{`body`: message} on its server's socket (routed as
        call() routes it) without waiting for the reply; its request id, for
        wait()."""
        self._check_usable()
        request = pb.Request(request_id=next(self._ids))
        getattr(request, body).CopyFrom(message)
        server = self._route(body, request)[0]
        timeout = self.timeout_s if timeout_s is None else float(timeout_s)
        self._post(_Pending(request.request_id, server, request.SerializeToString(), timeout,
                            body))
        return request.request_id

    def send_step(self, handle: int, actions: np.ndarray) -> int:
        """send("step", Step{handle, actions}) with step()'s bytes; the request id."""
        payload, request_id, server = self._step_payload(handle, actions)
        self._post(_Pending(request_id, server, payload, self.timeout_s, "step"))
        return request_id

    def wait(self, request_ids: Sequence[int]) -> Tuple[int, Any]:
        """(id, reply body) of the first of `request_ids` answered (in the
        order given when several are): the body checked as call() checks it
        (a server error raises its DemogymError). A request unanswered
        within timeout_s is re-sent with the same id and bytes after
        reopening its server's socket (every request pending there goes
        again; the server's reply cache answers each once), `tries` times
        in all; then ServerUnavailableError names the server, and every
        request pending on it is forgotten."""
        while True:
            for request_id in request_ids:
                if request_id in self._arrived:
                    reply, entry = self._arrived.pop(request_id)
                    return request_id, self._answer(entry.body, entry.server, reply)
                if request_id in self._failed:
                    endpoint = self._failed.pop(request_id)
                    raise ServerUnavailableError(
                        f"no reply from {endpoint} within {self.timeout_s:g} s, {self.tries} "
                        f"{'try' if self.tries == 1 else 'tries'}; is demogym-server running "
                        "there? (raise timeout_s if requests are slow)")
            if not any(i in self._pending for i in request_ids):
                raise InvalidArgumentError(
                    f"wait: none of the requests {list(request_ids)} is in flight; wait for "
                    "ids that send()/send_step() returned and wait() has not returned yet")
            self._pump()

    def forget(self, request_ids: Sequence[int]) -> None:
        """Stops waiting for `request_ids`: a reply that comes later is discarded."""
        for request_id in request_ids:
            self._pending.pop(request_id, None)
            self._arrived.pop(request_id, None)
            self._failed.pop(request_id, None)

    def _post(self, entry: _Pending) -> None:
        """Sends `entry` without blocking (a full queue: its try times out)
        and keeps it pending; its server's clock starts if it had none."""
        server = entry.server
        if not self._pending or (len(self._peers) > 1 and
                                 not any(e.server == server for e in self._pending.values())):
            self._since[server], self._tries[server] = time.monotonic(), 1
        self._pending[entry.request_id] = entry
        try:
            _send(self._peers[server].socket, entry.payload, _NOBLOCK)
        except zmq.Again:
            pass

    def _pump(self) -> None:
        """Reads the replies that arrive until the first pending server's
        deadline (its oldest request's timeout from its last reply, as
        docs/design.md §11.10): each pending one goes to _arrived. Then a
        server past its deadline is retried (socket reopened, its requests
        re-sent) or, after every try, marked dropped and its requests moved
        to _failed."""
        oldest = self._oldest()
        now = time.monotonic()
        first = min(self._since[s] + e.timeout for s, e in oldest.items())
        if len(oldest) == 1:  # one socket: one blocking receive, as _try_once
            server = next(iter(oldest))
            peer = self._peers[server]
            wait = _wait_ms(max(0.0, first - now))
            if wait != peer.rcvtimeo:
                _set(peer.socket, _RCVTIMEO, wait)
                peer.rcvtimeo = wait
            try:
                self._take(server, _recv(peer.socket))
            except zmq.Again:
                pass
            if time.monotonic() >= first:
                self._expire(time.monotonic())
            return
        poller = zmq.Poller()
        for s in oldest:
            poller.register(self._peers[s].socket, zmq.POLLIN)
        polled = dict(poller.poll(max(0.0, first - now) * 1000 + 1))
        for s in oldest:  # every reply that has arrived
            while self._peers[s].socket in polled:
                try:
                    self._take(s, _recv(self._peers[s].socket, _NOBLOCK))
                except zmq.Again:
                    break
        self._expire(time.monotonic())

    def _oldest(self) -> Dict[int, _Pending]:
        """Each server's oldest pending request."""
        if len(self._peers) == 1:
            return {0: next(iter(self._pending.values()))}
        oldest: Dict[int, _Pending] = {}
        for entry in self._pending.values():
            oldest.setdefault(entry.server, entry)
        return oldest

    def _take(self, server: int, frame: bytes) -> None:
        """One frame read from `server`: the reply of a pending request is
        kept in _arrived; anything else (a late reply, an empty delimiter) is
        dropped."""
        if not frame:
            return
        reply = self.reply_type()
        try:
            reply.ParseFromString(frame)
        except Exception as e:  # google.protobuf.message.DecodeError
            raise InternalError(
                f"malformed reply from {self._peers[server].endpoint}; is it a "
                "demogym-server?") from e
        self._keep(server, reply)

    def _keep(self, server: int, reply: Any) -> bool:
        """Moves the pending request `reply` answers, if any, to _arrived."""
        entry = self._pending.get(reply.request_id)
        if entry is None or entry.server != server:
            return False
        del self._pending[reply.request_id]
        self._arrived[reply.request_id] = (reply, entry)
        self._since[server], self._tries[server] = time.monotonic(), 1
        return True

    def _expire(self, now: float) -> None:
        """Retries or drops the servers past their deadline (_pump)."""
        oldest = self._oldest() if self._pending else {}
        for s, entry in oldest.items():
            if now < self._since[s] + entry.timeout:
                continue
            mine = [e for e in self._pending.values() if e.server == s]
            if self._tries[s] < self.tries:
                self._open(s)
                self._use(s)
                for e in mine:
                    try:
                        _send(self._peers[s].socket, e.payload, _NOBLOCK)
                    except zmq.Again:
                        pass
                self._since[s], self._tries[s] = now, self._tries[s] + 1
            else:
                self._peers[s].dropped = True
                for e in mine:
                    del self._pending[e.request_id]
                    self._failed[e.request_id] = self._peers[s].endpoint

    def _check_usable(self) -> None:
        if self._socket is None:
            raise InvalidArgumentError("the client is closed")
        if _FORKS[0] != self._forks:
            raise InvalidArgumentError("a demogym client cannot be used after fork; make a new one")

    def _exchange(self, body: str, servers: List[int], payload: bytes, request_id: int,
                  timeout: float, tries: int) -> Any:
        """Sends the serialized request to the first of `servers` that
        answers (every try on each); the reply's `body` field, checked."""
        for server in servers:
            reply = self._try_server(server, payload, request_id, timeout, tries)
            if reply is not None:
                break
        else:
            where = self._peers[servers[0]].endpoint if len(servers) == 1 else \
                f"any of {self.endpoint}"
            raise ServerUnavailableError(
                f"no reply from {where} within {timeout:g} s, {tries} "
                f"{'try' if tries == 1 else 'tries'}; is demogym-server running there? "
                "(raise timeout_s if requests are slow)")
        return self._answer(body, server, reply)

    def _answer(self, body: str, server: int, reply: Any, rotate: bool = True) -> Any:
        """The `body` field of `server`'s reply, checked: a server error
        raises its DemogymError, another body InternalError. A Make's handle
        gets the server's bits; `rotate`: a request not pinned to a handle
        moves the round-robin on."""
        if type(reply) is _reply_reader.Reply:
            batch = reply.batch(body)
            if batch is not None:
                return batch
        if rotate and body not in _HANDLE_BODIES:
            self._next_peer = (server + 1) % len(self._peers)
        if body == "make" and server > 0:
            reply.make.handle |= server << _SERVER_SHIFT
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

    @property
    def num_servers(self) -> int:
        return len(self._peers)

    def server_endpoint(self, server: int) -> str:
        return self._peers[server].endpoint

    def call_spread(self, body: str, count: int, build: Callable[[int], Any],
                    timeout_s: Callable[[int], float],
                    on_reply: Callable[[int, Any, int], None], per_server: int = 2) -> None:
        """Requests 0..count-1 of one stateless kind (Demonstrate: seeded per
        episode) spread over the servers still answering, at most `per_server`
        in flight on each; on_reply(i, reply body, server) in order i = 0, 1, ...
        A server silent for all tries (its oldest request's timeout, counted
        from its last reply) is dropped and its requests go to the others.
        With one server: one call after the other (docs/design.md §11.10)."""
        n = len(self._peers)
        if n == 1:
            for i in range(count):
                on_reply(i, self.call(body, build(i), timeout_s=timeout_s(i)), 0)
            return
        if all(p.dropped for p in self._peers):
            for p in self._peers:
                p.dropped = False
        lanes: List[List[int]] = [[] for _ in range(n)]  # request ids in flight per server
        sent: Dict[int, Tuple[int, bytes, float]] = {}  # request id -> (i, bytes, timeout)
        requeued: Dict[int, Tuple[int, bytes, float]] = {}  # i -> (request id, bytes, timeout)
        answered: Dict[int, Tuple[Any, int]] = {}
        next_new = next_out = 0
        window = 2 * max(1, per_server) * n  # bounds `answered`
        try:
            while next_out < count:
                for s in range(n):  # fill every live server
                    while not self._peers[s].dropped and len(lanes[s]) < max(1, per_server):
                        if requeued:
                            i = min(requeued)
                            request_id, payload, timeout = requeued.pop(i)
                        elif next_new < min(count, next_out + window):
                            request = pb.Request(request_id=next(self._ids))
                            getattr(request, body).CopyFrom(build(next_new))
                            i, request_id = next_new, request.request_id
                            payload, timeout = request.SerializeToString(), float(timeout_s(i))
                            next_new += 1
                        else:
                            break
                        self._post(_Pending(request_id, s, payload, timeout, body))
                        lanes[s].append(request_id)
                        sent[request_id] = (i, payload, timeout)
                if not any(lanes):
                    raise ServerUnavailableError(
                        f"no reply from any of {self.endpoint} within {self.tries} tries; is "
                        "demogym-server running there? (raise timeout_s if requests are slow)")
                self._pump()
                for s in range(n):  # take every reply that arrived; requeue a dropped server's
                    for request_id in [r for r in lanes[s]
                                       if r in self._arrived or r in self._failed]:
                        lanes[s].remove(request_id)
                        i, payload, timeout = sent.pop(request_id)
                        if request_id in self._failed:
                            del self._failed[request_id]
                            requeued[i] = (request_id, payload, timeout)
                        else:
                            reply, _ = self._arrived.pop(request_id)
                            answered[i] = (self._answer(body, s, reply, rotate=False), s)
                while next_out in answered:  # hand over in order
                    value, s = answered.pop(next_out)
                    on_reply(next_out, value, s)
                    next_out += 1
        finally:
            self.forget([r for lane in lanes for r in lane])

    def _route(self, body: str, request: Any) -> List[int]:
        """The servers to try for `request`, in order: a handle's own server
        (its bits are stripped from the request), else round-robin over the
        servers still answering (all when none is)."""
        if body in _HANDLE_BODIES:
            inner = getattr(request, body)
            server = self._handle_server(inner.handle)
            inner.handle &= (1 << _SERVER_SHIFT) - 1
            return [server]
        n = len(self._peers)
        order = [(self._next_peer + i) % n for i in range(n)]
        return [i for i in order if not self._peers[i].dropped] or order

    def _handle_server(self, handle: int) -> int:
        """The server that made `handle` (its bits 48..63)."""
        server = handle >> _SERVER_SHIFT
        if server >= len(self._peers):
            from demogym.errors import NotFoundError
            raise NotFoundError(f"handle {handle} was not made by this client")
        return server

    def _try_server(self, server: int, payload: bytes, request_id: int, timeout: float,
                    tries: int) -> Any:
        """Every try of one request on `server` (Lazy Pirate: a fresh socket,
        the same request); the reply, or None (the server is then dropped)."""
        self._use(server)
        for attempt in range(1, tries + 1):
            reply = self._try_once(payload, request_id, timeout)
            if reply is not None:
                self._peers[server].dropped = False
                return reply
            if attempt < tries:
                self._open(server)
                self._use(server)
        self._peers[server].dropped = True
        return None

    def _try_once(self, payload: bytes, request_id: int, timeout: float) -> Any:
        """Sends `payload` once; the reply to `request_id`, or None after
        `timeout` seconds. The server answers a DEALER with one frame; an
        empty frame (a REQ-style delimiter) is skipped, not parsed."""
        deadline = time.monotonic() + timeout
        socket, peer = self._socket, self._peer
        wait = _wait_ms(timeout)  # the send below does not block
        try:
            _send(socket, payload, _NOBLOCK)
        except zmq.Again:  # no connection yet, or a full queue
            while True:
                remaining = deadline - time.monotonic()
                if remaining <= 0 or not self._poll_out.poll(remaining * 1000 + 1):
                    return None
                try:
                    _send(socket, payload, _NOBLOCK)
                    break
                except zmq.Again:
                    pass
            wait = _wait_ms(deadline - time.monotonic())
        while True:
            if wait != peer.rcvtimeo:
                _set(socket, _RCVTIMEO, wait)
                peer.rcvtimeo = wait
            try:
                frame = _recv(socket)
            except zmq.Again:
                frame = None  # the wait is over (capped waits: perhaps not the deadline)
            if frame:  # else an empty delimiter: the payload follows
                reply = self.reply_type()
                try:
                    reply.ParseFromString(frame)
                except Exception as e:  # google.protobuf.message.DecodeError
                    raise InternalError(
                        f"malformed reply from {self.endpoint}; is it a demogym-server?") from e
                if reply.request_id == request_id:
                    return reply
                if self._pending:  # a request sent by send(): kept for its wait()
                    self._keep(self._peers.index(peer), reply)
            # a late reply to an earlier, timed-out request: wait on for ours
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return None
            wait = _wait_ms(remaining)

    # convenience calls

    def ping(self) -> str:
        return self.call("ping", pb.Ping()).server

    def list_envs(self) -> Tuple[Dict[str, EnvSpec], Limits]:
        reply = self.call("list_envs", pb.ListEnvs())
        specs = {s.id: spec_from_wire(s) for s in reply.envs}
        return specs, limits_from_wire(reply.limits)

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
