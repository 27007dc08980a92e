"""A bare DEALER speaking demogym.v1 with a routing id and CURVE keys of the
test's choosing (the process tests of docs/design.md §11.8): it can forge
another client's routing id, drop its connection and come back."""
import subprocess
import pathlib
from typing import Any, Optional, Tuple

import zmq

from demogym._proto import pb

ENV = "CartPoleSwingUp-v0"


def keygen(bin_dir: pathlib.Path, prefix: pathlib.Path) -> Tuple[str, str]:
    """`demogym keygen --out prefix`: the (public, secret) Z85 keys."""
    subprocess.run([str(bin_dir / "demogym"), "keygen", "--out", str(prefix)], check=True,
                   capture_output=True)
    return (_key(pathlib.Path(str(prefix) + ".key.pub")), _key(pathlib.Path(str(prefix) + ".key")))


def _key(path: pathlib.Path) -> str:
    return next(line.strip() for line in path.read_text().splitlines()
                if line.strip() and not line.startswith("#"))


class RawClient:
    """One DEALER with routing id `route`; `keys` = (server public, own
    public, own secret) turns CURVE on."""

    def __init__(self, endpoint: str, route: bytes,
                 keys: Optional[Tuple[str, str, str]] = None) -> None:
        self.endpoint, self.route, self.keys = endpoint, route, keys
        self.socket: Optional[zmq.Socket] = None
        self.reopen()

    def reopen(self) -> None:
        """Closes the socket and connects a new one with the same routing id
        and keys, as a Lazy Pirate retry does."""
        self.close()
        socket = zmq.Context.instance().socket(zmq.DEALER)
        socket.setsockopt(zmq.LINGER, 0)
        socket.setsockopt(zmq.ROUTING_ID, self.route)
        if self.keys is not None:
            socket.curve_serverkey = self.keys[0].encode()
            socket.curve_publickey = self.keys[1].encode()
            socket.curve_secretkey = self.keys[2].encode()
        socket.connect(self.endpoint)
        self.socket = socket

    def close(self) -> None:
        if self.socket is not None:
            self.socket.close(linger=0)
            self.socket = None

    def call(self, request_id: int, body: str, message: Any, timeout_s: float = 5.0) -> Any:
        """Sends Request{request_id, body: message}; the Reply with that id,
        or None after `timeout_s`."""
        assert self.socket is not None
        request = pb.Request(request_id=request_id)
        getattr(request, body).CopyFrom(message)
        self.socket.send(request.SerializeToString())
        while self.socket.poll(timeout_s * 1000):
            reply = pb.Reply()
            reply.ParseFromString(self.socket.recv())
            if reply.request_id == request_id:
                return reply
        return None


def error_code(reply: Any) -> str:
    """"OK" or the reply's error code name."""
    if reply is None:
        return "NO REPLY"
    if not reply.HasField("error") or reply.error.code == pb.Error.OK:
        return "OK"
    return pb.Error.Code.Name(reply.error.code)


def step(handle: int, action: float = 0.5) -> Any:
    return pb.Step(handle=handle, actions=[action])
