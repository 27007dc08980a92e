"""The embedded demogym-server: one per Python process, started when an env or
job is made without an endpoint, shared by all of them, and stopped when the
last one is closed or at interpreter exit (docs/design.md §2.1.1).

It runs in this process where the server's library is found beside the
server binary (InProcessServer: libdemogym_embedded.so, bound to inproc://,
a Step's request and reply cross no ZeroMQ I/O thread), else as a child
process on a free loopback port (EmbeddedServer). DEMOGYM_EMBEDDED=process
asks for the child process (a crash of the server's code then cannot take
Python down), DEMOGYM_EMBEDDED=in-process for the library or an error."""
from __future__ import annotations

import atexit
import collections
import ctypes
import os
import pathlib
import selectors
import shutil
import signal
import subprocess
import sys
import sysconfig
import threading
import time
from typing import Any, Deque, List, Optional, Sequence, Tuple

from demogym._proto import IN_CHECKOUT, REPO_ROOT
from demogym.errors import ServerUnavailableError

_PR_SET_PDEATHSIG = 1


# where `cmake --install` (default prefix) and the .deb put the binaries
SYSTEM_BIN_DIRS: Tuple[pathlib.Path, ...] = (pathlib.Path("/usr/local/bin"),
                                             pathlib.Path("/usr/bin"))


def how_to_get(name: str, variable: str) -> str:
    """The ways to get the binary `name` (part of find_binary's error)."""
    return ("get it: from a demogym checkout, `bash scripts/setup.sh` then `cmake --install "
            "build` (with `--prefix DIR`, put DIR/bin on PATH); or install the .deb (`cpack -G "
            "DEB --config build/CPackConfig.cmake`, then `sudo apt install ./demogym_*.deb`); "
            f"or set {variable}=/path/to/{name}")


HOW_TO_GET_A_SERVER = (how_to_get("demogym-server", "DEMOGYM_SERVER") +
                       "; or pass endpoint='tcp://HOST:PORT' of a running demogym-server")


def _is_executable(path: pathlib.Path) -> bool:
    return path.is_file() and os.access(path, os.X_OK)


def first_executable(candidates: List[pathlib.Path], missing: str) -> pathlib.Path:
    """The first of `candidates` that is an executable file; without one,
    ServerUnavailableError(missing)."""
    found = next((p for p in candidates if _is_executable(p)), None)
    if found is None:
        raise ServerUnavailableError(missing)
    return found


def installed_bin_dirs() -> List[pathlib.Path]:
    """The bin directories beside an installed prefix, in order: this
    Python's prefix (a venv's bin), its scripts directory, then
    /usr/local/bin and /usr/bin; without repeats."""
    dirs = [pathlib.Path(sys.prefix) / "bin", pathlib.Path(sysconfig.get_path("scripts")),
            *SYSTEM_BIN_DIRS]
    unique: List[pathlib.Path] = []
    for d in dirs:
        if d not in unique:
            unique.append(d)
    return unique


def find_binary(name: str, variable: str, how_to_get: str,
                after_variable: Sequence[pathlib.Path] = ()) -> pathlib.Path:
    """The executable `name`: $variable if set (it must be executable), then
    `after_variable`, the checkout's build/bin (only when the package runs
    from a checkout), PATH, then installed_bin_dirs(). The error lists the
    places actually looked at and `how_to_get` one."""
    explicit = os.environ.get(variable)
    if explicit:
        path = pathlib.Path(explicit)
        if not _is_executable(path):
            raise ServerUnavailableError(
                f"{variable}={explicit} is not an executable file: point it at {name} or "
                "unset it")
        return path
    looked: List[str] = [f"${variable} (unset)"]
    candidates = list(after_variable)
    looked += [str(p) for p in after_variable]
    if IN_CHECKOUT:
        candidates.append(REPO_ROOT / "build" / "bin" / name)
        looked.append(f"{candidates[-1]} (this checkout's build)")
    on_path = shutil.which(name)
    if on_path:
        candidates.append(pathlib.Path(on_path))
    looked.append(f"PATH ({os.environ.get('PATH', '')})")
    for directory in installed_bin_dirs():
        candidates.append(directory / name)
        looked.append(str(candidates[-1]))
    return first_executable(candidates, (
        f"no {name} binary found; looked at " + ", ".join(looked) + "; " + how_to_get))


def server_binary() -> pathlib.Path:
    """The demogym-server an embedded server runs (find_binary's order)."""
    return find_binary("demogym-server", "DEMOGYM_SERVER", HOW_TO_GET_A_SERVER)


def _die_with_parent() -> None:  # pragma: no cover - runs in the child
    # the server gets SIGTERM if this Python process dies without cleaning up
    try:
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)
    except (OSError, AttributeError):
        pass


class EmbeddedServer:
    """A demogym-server child process bound to tcp://127.0.0.1:<free port>."""

    def __init__(self, binary: pathlib.Path, timeout_s: float = 30.0,
                 extra_args: Optional[List[str]] = None) -> None:
        self.binary = binary
        self.log: Deque[str] = collections.deque(maxlen=50)
        args = [str(binary), "--bind", "tcp://127.0.0.1:*", "--quiet"] + (extra_args or [])
        # PR_SET_PDEATHSIG fires when the forking *thread* ends: only ask for
        # it from the main thread, which lives as long as the process
        main_thread = threading.current_thread() is threading.main_thread()
        self.process = subprocess.Popen(
            args, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
            start_new_session=True, preexec_fn=_die_with_parent if main_thread else None)
        try:
            self.endpoint = self._wait_listening(timeout_s)
        except BaseException:
            self.stop()
            raise
        # keep draining stderr so that the server never blocks on a full pipe
        self._drain = threading.Thread(target=self._drain_stderr, daemon=True)
        self._drain.start()

    def _wait_listening(self, timeout_s: float) -> str:
        assert self.process.stderr is not None
        stream = self.process.stderr
        deadline = time.monotonic() + timeout_s
        buffer = b""
        with selectors.DefaultSelector() as selector:
            selector.register(stream, selectors.EVENT_READ)
            while True:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    raise ServerUnavailableError(
                        f"{self.binary} did not report its endpoint within {timeout_s} s")
                if not selector.select(remaining):
                    continue
                chunk = os.read(stream.fileno(), 4096)
                if not chunk:
                    self.process.wait(timeout=5)
                    said = " ".join(list(self.log) + [buffer.decode(errors="replace")]).strip()
                    raise ServerUnavailableError(
                        f"{self.binary} exited with status {self.process.returncode} before "
                        f"listening: {said or '(no message)'}")
                buffer += chunk
                while b"\n" in buffer:
                    line, buffer = buffer.split(b"\n", 1)
                    text = line.decode(errors="replace")
                    self.log.append(text)
                    marker = "listening on "
                    if marker in text:
                        return text.split(marker, 1)[1].strip()

    def _drain_stderr(self) -> None:
        stream = self.process.stderr
        assert stream is not None
        try:
            for line in stream:
                self.log.append(line.decode(errors="replace").rstrip())
        except (OSError, ValueError):
            pass

    def alive(self) -> bool:
        return self.process.poll() is None

    def stop(self, timeout_s: float = 5.0) -> None:
        """SIGTERM, wait, SIGKILL if it does not go."""
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        if self.process.stderr is not None:
            try:
                self.process.stderr.close()
            except OSError:
                pass


LIBRARY = "libdemogym_embedded.so"
EMBEDDED_MODES = ("in-process", "process")


def library_dirs(binary: pathlib.Path) -> List[pathlib.Path]:
    """Where the server library of `binary` is: its build's lib/ (a
    checkout's build/bin/ -> build/lib/) or its prefix's libdir
    (PREFIX/bin/ -> PREFIX/lib/ or PREFIX/lib/<multiarch>/, as CMake's
    GNUInstallDirs puts it)."""
    prefix = binary.resolve().parent.parent
    dirs = [prefix / "lib"]
    multiarch = sysconfig.get_config_var("MULTIARCH")
    if multiarch:
        dirs.append(prefix / "lib" / str(multiarch))
    return dirs


def server_library(binary: pathlib.Path) -> Optional[pathlib.Path]:
    """The libdemogym_embedded.so beside `binary`, or None."""
    return next((d / LIBRARY for d in library_dirs(binary) if (d / LIBRARY).is_file()), None)


class InProcessServer:
    """The server's library (server/embedded.h) run in this process, bound to
    inproc://demogym-embedded-<n> in a ZeroMQ context of its own that the
    clients' sockets are made in (`context`: pyzmq's shadow of it)."""

    def __init__(self, library: pathlib.Path) -> None:
        import zmq
        self.library = library
        self._lib = ctypes.CDLL(str(library))
        self._lib.demogym_embedded_start.restype = ctypes.c_void_p
        self._lib.demogym_embedded_start.argtypes = [ctypes.c_int, ctypes.c_char_p,
                                                     ctypes.c_size_t]
        self._lib.demogym_embedded_endpoint.restype = ctypes.c_char_p
        self._lib.demogym_embedded_endpoint.argtypes = [ctypes.c_void_p]
        self._lib.demogym_embedded_context.restype = ctypes.c_void_p
        self._lib.demogym_embedded_context.argtypes = [ctypes.c_void_p]
        self._lib.demogym_embedded_stop.argtypes = [ctypes.c_void_p]
        error = ctypes.create_string_buffer(1024)
        handle = self._lib.demogym_embedded_start(0, error, len(error))
        if not handle:
            raise ServerUnavailableError(
                f"the in-process server of {library} did not start: "
                f"{error.value.decode(errors='replace')}")
        self._handle: Optional[int] = handle
        self.endpoint: str = self._lib.demogym_embedded_endpoint(handle).decode()
        self.context = zmq.Context.shadow(self._lib.demogym_embedded_context(handle))

    def alive(self) -> bool:
        return self._handle is not None

    def stop(self, timeout_s: float = 5.0) -> None:
        """Closes the sockets still open in its context (a client not closed
        before exit), then stops and joins the server (`timeout_s`, for
        EmbeddedServer.stop's signature: the join has no timeout, the
        server's threads end when its context does)."""
        if self._handle is None:
            return
        # pyzmq's Context keeps a weak set of the sockets made through it
        for socket in list(self.context._sockets):
            if not socket.closed:
                socket.close(linger=0)
        handle, self._handle = self._handle, None
        self._lib.demogym_embedded_stop(handle)


def embedded_mode() -> str:
    """DEMOGYM_EMBEDDED's choice: "in-process", "process" or "" (unset: the
    library where it is found, else the process)."""
    mode = os.environ.get("DEMOGYM_EMBEDDED", "").strip()
    if mode and mode not in EMBEDDED_MODES:
        raise ServerUnavailableError(
            f"DEMOGYM_EMBEDDED={mode} is not a mode of the embedded server: use in-process "
            "(the server's library inside this process) or process (a demogym-server child "
            "process), or unset it (the library where it is found)")
    return mode


def start_embedded(timeout_s: float = 30.0) -> Any:
    """A new embedded server, in this process or as a child (embedded_mode)."""
    mode = embedded_mode()
    binary = server_binary()
    if mode != "process":
        library = server_library(binary)
        if library is not None:
            return InProcessServer(library)
        if mode == "in-process":
            raise ServerUnavailableError(
                f"DEMOGYM_EMBEDDED=in-process, but there is no {LIBRARY} beside {binary} (looked "
                "in " + ", ".join(str(d) for d in library_dirs(binary)) + "); build it "
                "(`cmake --build build` makes build/lib/" + LIBRARY + "; a sanitized build "
                "has none) or unset DEMOGYM_EMBEDDED")
    return EmbeddedServer(binary, timeout_s)


def context_for(endpoint: str) -> Optional[Any]:
    """The ZeroMQ context a socket to `endpoint` is made in: the in-process
    server's for its endpoint, else None (the process's own)."""
    server = _server
    if isinstance(server, InProcessServer) and server.alive() and server.endpoint == endpoint \
            and _owner_pid == os.getpid():
        return server.context
    return None


_lock = threading.Lock()
_server: Any = None  # an InProcessServer or an EmbeddedServer
_users = 0
_owner_pid = os.getpid()


def _forget_if_forked() -> None:
    """In a forked child (AsyncVectorEnv's workers), the parent's server is
    the parent's to stop: the child forgets it and starts its own. Call
    with _lock held."""
    global _server, _users, _owner_pid
    if _owner_pid != os.getpid():
        _server, _users, _owner_pid = None, 0, os.getpid()


def acquire(timeout_s: float = 30.0) -> str:
    """The shared embedded server's endpoint, starting it if needed; pair
    every call with release()."""
    global _server, _users
    with _lock:
        _forget_if_forked()
        if _server is not None and not _server.alive():
            _server.stop()
            _server = None
        if _server is None:
            _server = start_embedded(timeout_s)
        _users += 1
        return _server.endpoint


def release() -> None:
    """Drops one user; the last one stops the server."""
    global _server, _users
    with _lock:
        _forget_if_forked()
        _users = max(0, _users - 1)
        if _users == 0 and _server is not None:
            _server.stop()
            _server = None


def running() -> bool:
    """Whether the shared embedded server is up."""
    with _lock:
        return _server is not None and _server.alive()


def shutdown() -> None:
    """Stops the shared server whatever its users (atexit)."""
    global _server, _users
    with _lock:
        _forget_if_forked()
        if _server is not None:
            _server.stop()
        _server = None
        _users = 0


atexit.register(shutdown)
