"""Endpoint checks before ZeroMQ sees an endpoint (docs/design.md §3.8)."""
from __future__ import annotations

import re

from demogym.errors import InvalidArgumentError

_PORT = re.compile(r"[0-9]{1,5}")


def check_endpoint(endpoint: str) -> str:
    """Checks one endpoint a client connects to, "tcp://HOST:PORT",
    "ipc://PATH" or "inproc://NAME", before ZeroMQ sees it (ZeroMQ accepts a
    host that does not resolve and retries it silently until the timeout).
    Raises InvalidArgumentError naming the endpoint and the fix for a missing
    or other transport, a missing or bad port, "*" and a host name that does
    not resolve (an IP address is not looked up). The C++ client's check is
    core/endpoint.h. Returns `endpoint`."""
    quoted = f"endpoint '{endpoint}'"
    transport, sep, rest = endpoint.partition("://")
    if not sep:
        fixed = ("tcp://HOST:5555" if not endpoint else
                 f"tcp://{endpoint}" if ":" in endpoint else f"tcp://{endpoint}:5555")
        raise InvalidArgumentError(f"{quoted} has no transport: use {fixed}")
    if transport in ("ipc", "inproc"):
        if not rest:
            raise InvalidArgumentError(f"{quoted} names no path: use e.g. {transport}://NAME")
        return endpoint
    if transport != "tcp":
        raise InvalidArgumentError(
            f"{quoted}: '{transport}' is not a transport demogym uses: use tcp://HOST:PORT, "
            "or ipc://PATH on this machine")
    address = rest.rpartition(";")[2]  # ZeroMQ's "SOURCE;HOST:PORT"
    host, colon, port = address.rpartition(":")
    if not colon or address.endswith("]"):
        raise InvalidArgumentError(f"{quoted} has no port: use e.g. tcp://{address or 'HOST'}:5555")
    if host.startswith("[") and host.endswith("]"):
        host = host[1:-1]
    if not host:
        raise InvalidArgumentError(f"{quoted} has no host: use e.g. tcp://HOST:{port or 5555}")
    if not _PORT.fullmatch(port) or not 0 < int(port) <= 65535:
        raise InvalidArgumentError(f"{quoted}: the port '{port}' is not a number from 1 to 65535")
    if host == "*":
        raise InvalidArgumentError(
            f"{quoted}: '*' (every interface) is for binding; connect to the server's host, "
            f"e.g. tcp://127.0.0.1:{port}")
    import ipaddress  # here, not at `import demogym` (docs/design.md §3.8)
    import socket as _socket

    try:
        ipaddress.ip_address(host)
    except ValueError:
        try:
            _socket.getaddrinfo(host, None, type=_socket.SOCK_STREAM)
        except _socket.gaierror as e:
            raise InvalidArgumentError(
                f"{quoted}: the host '{host}' does not resolve ({e.strerror}): check its "
                "spelling, or use the server's IP address instead") from None
    return endpoint

