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
