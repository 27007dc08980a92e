"""Running the C++ CLI `demogym COMMAND ... --json` from Python (used by
demogym.learning.sysid and .dagger): the binary lookup and the mapping of its
failures onto demogym's error classes, and the flag texts both pass."""
from __future__ import annotations

import json
import os
import pathlib
import subprocess
import sys
import threading
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

from demogym.errors import (DemogymError, InvalidArgumentError, ServerUnavailableError,
                            error_from_server)
from demogym.server import find_binary, how_to_get


def cli_binary() -> pathlib.Path:
    """$DEMOGYM_CLI, else `demogym` beside $DEMOGYM_SERVER, else where the
    server is looked for (the checkout's build/bin, PATH, beside an installed
    prefix: demogym.server.find_binary)."""
    server = os.environ.get("DEMOGYM_SERVER")
    beside = [pathlib.Path(server).parent / "demogym"] if server else []
    return find_binary("demogym", "DEMOGYM_CLI", how_to_get("demogym", "DEMOGYM_CLI"), beside)


def usage_message(command: str, stderr: str) -> str:
    """The message of a usage error: the CLI prints 'demogym COMMAND:
    MESSAGE', a blank line and the usage."""
    first = stderr.strip().split("\n\n", 1)[0].strip()
    prefix = f"demogym {command}: "
    return first[len(prefix):] if first.startswith(prefix) else first


def _json_reply(stdout: str) -> Any:
    """The JSON object on stdout: the whole text (a formatted document) or its
    last non-empty line (one line after other output); None if neither."""
    for text in (stdout, ([ln for ln in stdout.splitlines() if ln.strip()] or [""])[-1]):
        try:
            return json.loads(text)
        except ValueError:
            continue
    return None


def _communicate(process: "subprocess.Popen[str]", echo_stderr: bool,
                 timeout_s: Optional[float]) -> Tuple[str, str]:
    """(stdout, stderr) of the process; with echo_stderr its stderr (the
    progress) is also passed on to ours line by line as it comes."""
    if not echo_stderr:
        out, err = process.communicate(timeout=timeout_s)
        return out, err
    chunks: Dict[str, List[str]] = {"out": [], "err": []}

    def pump(stream: Any, key: str, echo: bool) -> None:
        for line in stream:
            chunks[key].append(line)
            if echo:
                sys.stderr.write(line)
                sys.stderr.flush()

    readers = [threading.Thread(target=pump, args=(process.stdout, "out", False), daemon=True),
               threading.Thread(target=pump, args=(process.stderr, "err", True), daemon=True)]
    for reader in readers:
        reader.start()
    process.wait(timeout=timeout_s)
    for reader in readers:
        reader.join()
    return "".join(chunks["out"]), "".join(chunks["err"])


def run_cli(command: str, args: Sequence[str], timeout_s: Optional[float] = None,
            echo_stderr: bool = False) -> Dict[str, Any]:
    """Runs `demogym COMMAND ARGS --json`; the parsed JSON object, or the
    CLI's error: InvalidArgumentError for bad usage (exit 2) and for the
    CLI's own (CLIENT) failures, the server's error class for a server
    error, ServerUnavailableError on a timeout or without a binary."""
    what = " ".join([command, *args[:1]])
    for arg in args:
        if str(arg).startswith("inproc://"):
            raise InvalidArgumentError(
                f"demogym {command} runs in a process of its own, which cannot reach {arg} "
                "(an endpoint inside this Python process, such as the in-process embedded "
                "server's): pass no endpoint (the CLI starts its own server) or a "
                "demogym-server's tcp:// endpoint")
    process = subprocess.Popen([str(cli_binary()), command, *args, "--json"],
                               stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    try:
        stdout, stderr = _communicate(process, echo_stderr, timeout_s)
    except subprocess.TimeoutExpired as e:
        process.kill()
        process.wait()
        raise ServerUnavailableError(f"demogym {what} did not finish within {timeout_s} s") from e
    if process.returncode == 2:  # bad usage: message and usage on stderr, no JSON
        raise InvalidArgumentError(usage_message(command, stderr))
    reply = _json_reply(stdout)
    if process.returncode == 0 and isinstance(reply, dict) and "error" not in reply:
        return reply
    if isinstance(reply, dict) and isinstance(reply.get("error"), dict):
        code = str(reply["error"].get("code", ""))
        message = str(reply["error"].get("message", ""))
        if code == "CLIENT":  # a local failure of the CLI: always about its input here
            raise InvalidArgumentError(message)
        raise error_from_server(code, message)
    said = stderr.strip().splitlines()[-1:] or ["(no message)"]
    raise DemogymError(f"demogym {what} exited with status {process.returncode}: {said[0]}")


def hidden_flag(hidden: Union[int, Sequence[int]]) -> str:
    """--hidden's text: (5,) -> '5', (2, 2) -> '2,2', 0 or () -> '0' (a linear network)."""
    sizes = [hidden] if isinstance(hidden, int) else list(hidden)
    if sizes in ([], [0]):
        return "0"
    for h in sizes:
        if isinstance(h, bool) or not isinstance(h, int) or h < 1:
            raise InvalidArgumentError(f"hidden takes layer sizes >= 1 such as (5,) or (2, 2), "
                                       f"or 0 for a linear network; got {hidden!r}")
    return ",".join(map(str, sizes))


def names_flag(name: str, names: Optional[Sequence[str]]) -> Optional[str]:
    """A comma list of column or feature names (--inputs, --outputs); None
    leaves the flag out."""
    if names is None:
        return None
    if isinstance(names, str):
        names = [names]
    if not names or any(not isinstance(n, str) or not n or "," in n for n in names):
        raise InvalidArgumentError(f"{name} must be a non-empty list of column names, "
                                   f"got {names!r}")
    return ",".join(names)
