"""The embedded demogym-server: started without an endpoint, shared by the
process's envs, stopped with the last one or at interpreter exit."""
import pathlib

import pytest

import demogym
from demogym import server

ENV = "CartPoleSwingUp-v0"


def test_shared_embedded_server_starts_and_stops():
    assert not server.running()
    a = demogym.make(ENV)
    b = demogym.make_vec(ENV, 2)
    assert server.running()
    assert a.endpoint == b.endpoint and a.endpoint.startswith("tcp://127.0.0.1:")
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


def test_missing_binary_names_both_places(monkeypatch, tmp_path):
    monkeypatch.setenv("DEMOGYM_SERVER", str(tmp_path / "nope"))
    monkeypatch.setattr(server, "REPO_ROOT", tmp_path)
    with pytest.raises(demogym.ServerUnavailableError) as err:
        demogym.make(ENV)
    message = str(err.value)
    assert str(tmp_path / "nope") in message
    assert str(tmp_path / "build" / "bin" / "demogym-server") in message
    assert "endpoint=" in message
    assert not server.running()


def test_binary_that_fails_to_start(tmp_path):
    fake = tmp_path / "demogym-server"
    fake.write_text("#!/bin/sh\necho 'cannot bind' >&2\nexit 1\n")
    fake.chmod(0o755)
    with pytest.raises(demogym.ServerUnavailableError, match="cannot bind"):
        server.EmbeddedServer(fake, timeout_s=10)


def test_server_stops_at_interpreter_exit(run_python, tmp_path):
    code = (
        "import demogym, demogym.server as s\n"
        f"e = demogym.make('{ENV}')\n"
        "e.reset(seed=0)\n"
        "print(s._server.process.pid, flush=True)\n"
        # no close(): atexit stops the server, __del__ must not hang on it
    )
    result = run_python(code, timeout=30)
    assert result.returncode == 0, result.stderr
    pid = int(result.stdout.split()[0])
    assert not pathlib.Path(f"/proc/{pid}").exists() or \
        pathlib.Path(f"/proc/{pid}/stat").read_text().split()[2] == "Z"
