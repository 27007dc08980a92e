"""CURVE key files a client authenticates with (`demogym keygen`, docs/design.md §3.8)."""
from __future__ import annotations

from typing import Any, Optional

from demogym.errors import InvalidArgumentError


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


def load_curve(server_key: Optional[str], secret_key: Optional[str]) -> Any:
    """(server public, client public, client secret) or None without CURVE."""
    if server_key is None and secret_key is None:
        return None
    if server_key is None or secret_key is None:
        raise InvalidArgumentError(
            "CURVE needs both curve_server_key (the server's .key.pub file) and "
            "curve_secret_key (this client's .key file)")
    import zmq  # pyzmq: a Client has imported it already (demogym.client)
    if not zmq.has("curve"):
        raise InvalidArgumentError("this pyzmq/libzmq has no CURVE support")
    server_public = _read_key_file(server_key, "server public key")
    secret = _read_key_file(secret_key, "client secret key")
    public = zmq.curve_public(secret)
    return server_public, public, secret
