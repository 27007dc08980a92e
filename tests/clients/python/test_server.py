"""The embedded demogym-server: started without an endpoint, shared by the
process's envs, stopped with the last one or at interpreter exit; in this
process (the server's library) or as a child process (DEMOGYM_EMBEDDED)."""
import os
import pathlib

import numpy as np
import pytest

import demogym
from demogym import server

ENV = "CartPoleSwingUp-v0"
# each mode's endpoint: inproc:// in this process, a loopback port for the child
ENDPOINT_OF = {"in-process": "inproc://demogym-embedded-", "process": "tcp://127.0.0.1:"}
# the tests of the in-process server need its library beside the binary under test
needs_library = pytest.mark.skipif(
    server.server_library(pathlib.Path(os.environ["DEMOGYM_SERVER"])) is None,
    reason="no libdemogym_embedded.so beside the server binary (a sanitized build has none)")


@pytest.mark.parametrize("mode", [pytest.param("in-process", marks=needs_library), "process"])
def test_shared_embedded_server_starts_and_stops(monkeypatch, mode):
    monkeypatch.setenv("DEMOGYM_EMBEDDED", mode)
    assert not server.running()
    a = demogym.make(ENV)
    b = demogym.make_vec(ENV, 2)
    assert server.running()
    assert isinstance(server._server, server.InProcessServer if mode == "in-process"
                      else server.EmbeddedServer)
    assert a.endpoint == b.endpoint and a.endpoint.startswith(ENDPOINT_OF[mode])
    assert a.endpoint != "tcp://127.0.0.1:*"
    a.reset(seed=0)
    a.close()
    assert server.running()  # b still uses it
    b.reset(seed=0)
    b.close()
    assert not server.running()
    with demogym.make(ENV) as c:  # a new one on demand
        c.reset(seed=0)
    assert not server.running()


def _no_binary_anywhere(monkeypatch, tmp_path, checkout: bool) -> None:
    """No $DEMOGYM_SERVER, an empty PATH, no installed prefix: nothing to find."""
    monkeypatch.delenv("DEMOGYM_SERVER", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path / "empty-path"))
    monkeypatch.setattr(server, "IN_CHECKOUT", checkout)
    monkeypatch.setattr(server, "REPO_ROOT", tmp_path / "repo")
    monkeypatch.setattr(server, "SYSTEM_BIN_DIRS", (tmp_path / "usr-local-bin",))
    monkeypatch.setattr(server.sys, "prefix", str(tmp_path / "venv"))
    monkeypatch.setattr(server.sysconfig, "get_path", lambda name: str(tmp_path / "scripts"))


@pytest.mark.parametrize("checkout", [True, False])
def test_missing_binary_lists_where_it_looked_and_how_to_get_one(monkeypatch, tmp_path,
                                                                 checkout):
    _no_binary_anywhere(monkeypatch, tmp_path, checkout)
    with pytest.raises(demogym.ServerUnavailableError) as err:
        demogym.make(ENV)
    message = str(err.value)
    looked = message.split("looked at ", 1)[1].split("; get it:", 1)[0]
    expected = ["$DEMOGYM_SERVER (unset)"] + \
        ([f"{tmp_path}/repo/build/bin/demogym-server (this checkout's build)"] if checkout
         else []) + \
        [f"PATH ({tmp_path}/empty-path)", f"{tmp_path}/venv/bin/demogym-server",
         f"{tmp_path}/scripts/demogym-server", f"{tmp_path}/usr-local-bin/demogym-server"]
    assert looked.split(", ") == expected
    for how in ("bash scripts/setup.sh", "cmake --install build", "apt install ./demogym_",
                "DEMOGYM_SERVER=", "endpoint="):
        assert how in message
    assert not server.running()


def test_explicit_binary_must_exist(monkeypatch, tmp_path):
    monkeypatch.setenv("DEMOGYM_SERVER", str(tmp_path / "nope"))
    with pytest.raises(demogym.ServerUnavailableError,
                       match=f"DEMOGYM_SERVER={tmp_path}/nope is not an executable file"):
        demogym.make(ENV)


@pytest.mark.parametrize("where", ["path", "prefix", "system"])
def test_binary_found_on_path_and_beside_an_installed_prefix(monkeypatch, tmp_path, bin_dir,
                                                             where):
    """The real server, reached only through PATH, <sys.prefix>/bin or a
    system bin directory: it starts and an env steps on it."""
    _no_binary_anywhere(monkeypatch, tmp_path, checkout=False)
    place = {"path": tmp_path / "empty-path", "prefix": tmp_path / "venv" / "bin",
             "system": tmp_path / "usr-local-bin"}[where]
    place.mkdir(parents=True)
    (place / "demogym-server").symlink_to(bin_dir / "demogym-server")
    assert server.server_binary() == place / "demogym-server"
    with demogym.make(ENV) as env:
        obs, _ = env.reset(seed=0)
        assert obs.shape == (4,)
    assert not server.running()


def test_binary_that_fails_to_start(tmp_path):
    fake = tmp_path / "demogym-server"
    fake.write_text("#!/bin/sh\necho 'cannot bind' >&2\nexit 1\n")
    fake.chmod(0o755)
    with pytest.raises(demogym.ServerUnavailableError, match="cannot bind"):
        server.EmbeddedServer(fake, timeout_s=10)


@needs_library
def test_the_library_is_the_default_and_found_beside_the_binary(bin_dir, monkeypatch):
    """Unset DEMOGYM_EMBEDDED: the library of the build the binary is in
    (build/bin/demogym-server -> build/lib/), run in this process."""
    monkeypatch.delenv("DEMOGYM_EMBEDDED", raising=False)
    assert server.server_library(bin_dir / "demogym-server") == \
        bin_dir.parent / "lib" / server.LIBRARY
    with demogym.make(ENV) as env:
        env.reset(seed=0)
        assert isinstance(server._server, server.InProcessServer)
        assert server._server.library == bin_dir.parent / "lib" / server.LIBRARY


@needs_library
def test_a_forked_child_starts_its_own_in_process_server(run_python):
    """fork() while the parent's in-process server runs (multiprocessing's
    default here, Gymnasium's AsyncVectorEnv): the child forgets it and
    starts one of its own, stepping as the parent's does; both exit."""
    code = (
        "import os, demogym, demogym.server as s\n"
        f"env = demogym.make('{ENV}'); first, _ = env.reset(seed=4)\n"
        "parent = s._server\n"
        "pid = os.fork()\n"
        "if pid == 0:\n"
        f"    with demogym.make('{ENV}') as child:\n"
        "        obs, _ = child.reset(seed=4)\n"
        "        ok = (obs == first).all() and s._server is not parent and \\\n"
        "            type(s._server).__name__ == 'InProcessServer'\n"
        "    os._exit(0 if ok else 3)\n"
        "_, status = os.waitpid(pid, 0)\n"
        "print(os.waitstatus_to_exitcode(status), env.step([0.0])[0].shape, flush=True)\n"
    )
    result = run_python(code, env={"DEMOGYM_EMBEDDED": "in-process"}, timeout=60)
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == ["0", "(4,)"], result.stdout


@needs_library
def test_the_library_says_why_a_server_did_not_start(bin_dir):
    """The C interface's error path: a null server and the reason."""
    import ctypes
    lib = ctypes.CDLL(str(server.server_library(bin_dir / "demogym-server")))
    lib.demogym_embedded_start.restype = ctypes.c_void_p
    lib.demogym_embedded_start.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_size_t]
    error = ctypes.create_string_buffer(200)
    assert lib.demogym_embedded_start(-1, error, len(error)) is None
    assert b"--threads must be >= 0" in error.value, error.value
    short = ctypes.create_string_buffer(16)  # the reason cut to fit, NUL-terminated
    assert lib.demogym_embedded_start(-1, short, len(short)) is None
    assert short.value == error.value[:15]


@needs_library
def test_the_modes_give_the_same_bytes(monkeypatch):
    """The same seeds and actions: the same observations, rewards and infos
    from the server in this process as from the child process."""
    runs = {}
    for mode in ("in-process", "process"):
        monkeypatch.setenv("DEMOGYM_EMBEDDED", mode)
        with demogym.make_vec(ENV, 4, sensor_noise_deg=1.0) as env:
            obs, _ = env.reset(seed=[3, 1, 4, 1])
            rows = [obs.tobytes()]
            actions = np.random.default_rng(5).uniform(-1, 1, size=(200, 4, 1))
            for a in actions:
                obs, reward, terminated, truncated, info = env.step(a)
                rows += [obs.tobytes(), reward.tobytes(), info["state"].tobytes()]
            runs[mode] = b"".join(rows)
        assert not server.running()
    assert runs["in-process"] == runs["process"]


def test_an_unknown_mode_or_a_missing_library_is_named(monkeypatch, tmp_path, bin_dir):
    monkeypatch.setenv("DEMOGYM_EMBEDDED", "thread")
    with pytest.raises(demogym.ServerUnavailableError,
                       match="DEMOGYM_EMBEDDED=thread is not a mode .* use in-process"):
        demogym.make(ENV)
    # a binary with no library beside it: in-process is refused, unset falls back
    alone = tmp_path / "prefix" / "bin"
    alone.mkdir(parents=True)
    (alone / "demogym-server").write_bytes((bin_dir / "demogym-server").read_bytes())
    (alone / "demogym-server").chmod(0o755)
    monkeypatch.setenv("DEMOGYM_SERVER", str(alone / "demogym-server"))
    monkeypatch.setenv("DEMOGYM_EMBEDDED", "in-process")
    with pytest.raises(demogym.ServerUnavailableError,
                       match=f"no {server.LIBRARY} beside {alone}/demogym-server .*"
                             f"{tmp_path}/prefix/lib"):
        demogym.make(ENV)
    monkeypatch.delenv("DEMOGYM_EMBEDDED")
    with demogym.make(ENV) as env:
        env.reset(seed=0)
        assert isinstance(server._server, server.EmbeddedServer)


@needs_library
def test_the_cli_is_not_given_an_endpoint_inside_this_process():
    from demogym import _cli
    with demogym.make(ENV) as env:
        assert env.endpoint.startswith("inproc://")
        with pytest.raises(demogym.InvalidArgumentError,
                           match="runs in a process of its own, which cannot reach inproc://"):
            _cli.run_cli("envs", ["--endpoint", env.endpoint])


@needs_library
def test_in_process_server_stops_at_exit_with_clients_left_open(run_python):
    """No close() of an env, a vector env or a Client: atexit closes their
    sockets in the server's context and stops it; the process exits."""
    code = (
        "import demogym, demogym.server as s\n"
        f"e = demogym.make('{ENV}'); v = demogym.make_vec('{ENV}', 3)\n"
        "e.reset(seed=0); v.reset(seed=0); c = demogym.Client()\n"
        "print(type(s._server).__name__, flush=True)\n"
    )
    result = run_python(code, env={"DEMOGYM_EMBEDDED": "in-process"}, timeout=30)
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == ["InProcessServer"]


@needs_library
def test_the_in_process_servers_threads_block_signals(monkeypatch):
    """Every thread the in-process server starts blocks SIGINT and SIGTERM,
    so no signal of Python's is taken by them; the caller's mask is as it
    was."""
    import signal

    def blocked(task: str) -> int:
        status = pathlib.Path(f"/proc/self/task/{task}/status").read_text()
        return int(next(line for line in status.splitlines()
                        if line.startswith("SigBlk:")).split()[1], 16)

    monkeypatch.setenv("DEMOGYM_EMBEDDED", "in-process")
    mine = signal.pthread_sigmask(signal.SIG_BLOCK, [])
    before = set(os.listdir("/proc/self/task"))
    with demogym.make(ENV) as env:
        env.reset(seed=0)
        new = set(os.listdir("/proc/self/task")) - before
        masks = {task: blocked(task) for task in new}
    assert len(masks) >= 3, masks  # the front end, a worker, ZeroMQ's I/O thread at least
    for sig in (signal.SIGINT, signal.SIGTERM):
        assert all(mask >> (sig - 1) & 1 for mask in masks.values()), (sig, masks)
    assert signal.pthread_sigmask(signal.SIG_BLOCK, []) == mine


@needs_library
def test_ctrl_c_interrupts_a_wait_on_the_in_process_server(run_python):
    """SIGINT while the main thread waits for a long Evaluate on the server
    in this process: the wait ends in KeyboardInterrupt at once (not when
    the reply comes), and the process exits (the job cancelled)."""
    code = (
        "import os, signal, threading, time, demogym\n"
        "from demogym.learning.policies import MlpPolicy, Scaling\n"
        f"policy = MlpPolicy([4, 1], ['purelin'], [0.0] * 5, Scaling.identity(4), "
        f"Scaling.identity(1), '{ENV}', ['x', 'x_dot', 'theta', 'theta_dot'], ['force'])\n"
        "threading.Timer(1.0, os.kill, (os.getpid(), signal.SIGINT)).start()\n"
        "start = time.monotonic()\n"
        "try:\n"
        f"    demogym.evaluate_remote(policy, '{ENV}', protocol='random:256,0', "
        "duration_s=120.0)\n"
        "    print('finished', time.monotonic() - start)\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', time.monotonic() - start)\n"
    )
    result = run_python(code, env={"DEMOGYM_EMBEDDED": "in-process"}, timeout=60)
    assert result.returncode == 0, result.stderr
    said, seconds = result.stdout.split()
    assert said == "interrupted" and float(seconds) < 3.0, result.stdout


def test_server_stops_at_interpreter_exit(run_python, tmp_path):
    code = (
        "import demogym, demogym.server as s\n"
        f"e = demogym.make('{ENV}')\n"
        "e.reset(seed=0)\n"
        "print(s._server.process.pid, flush=True)\n"
        # no close(): atexit stops the server, __del__ must not hang on it
    )
    result = run_python(code, env={"DEMOGYM_EMBEDDED": "process"}, timeout=30)
    assert result.returncode == 0, result.stderr
    pid = int(result.stdout.split()[0])
    assert not pathlib.Path(f"/proc/{pid}").exists() or \
        pathlib.Path(f"/proc/{pid}/stat").read_text().split()[2] == "Z"
