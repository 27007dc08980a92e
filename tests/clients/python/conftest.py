"""Fixtures of the Python client tests: the package on sys.path, the built
binaries (DEMOGYM_BIN_DIR, set by ctest, else <repo>/build/bin), one
demogym-server for the whole session, and runners for the C++ CLI and for
Python subprocesses."""
import os
import pathlib
import subprocess
import sys
from typing import Callable, Dict, Iterator

import pytest

REPO = pathlib.Path(__file__).resolve().parents[3]
BIN = pathlib.Path(os.environ.get("DEMOGYM_BIN_DIR", REPO / "build" / "bin"))
sys.path.insert(0, str(REPO / "clients" / "python"))
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))  # outcomes.py
# the embedded server and the CLI of the tests are the ones under test
os.environ.setdefault("DEMOGYM_SERVER", str(BIN / "demogym-server"))
os.environ.setdefault("DEMOGYM_CLI", str(BIN / "demogym"))  # demogym.sysid

from demogym.server import EmbeddedServer  # noqa: E402


@pytest.fixture(scope="session")
def bin_dir() -> pathlib.Path:
    return BIN


@pytest.fixture(scope="session")
def endpoint() -> Iterator[str]:
    """One demogym-server on a free loopback port for the session."""
    server = EmbeddedServer(BIN / "demogym-server", timeout_s=30)
    try:
        yield server.endpoint
    finally:
        server.stop()


@pytest.fixture(scope="session")
def cli() -> Callable[..., subprocess.CompletedProcess]:
    """cli("collect", ...) runs the C++ CLI, failing the test on a non-zero exit."""
    def run(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
        result = subprocess.run([str(BIN / "demogym"), *map(str, args)], capture_output=True,
                                text=True, timeout=timeout)
        assert result.returncode == 0, f"demogym {' '.join(map(str, args))}: {result.stderr}"
        return result
    return run


@pytest.fixture(scope="session")
def run_python() -> Callable[..., subprocess.CompletedProcess]:
    """run_python(code, env={...}) runs /usr/bin/python3 -c code with the package importable."""
    def run(code: str, env: Dict[str, str] | None = None,
            timeout: float = 60) -> subprocess.CompletedProcess:
        full = dict(os.environ)
        full["PYTHONPATH"] = str(REPO / "clients" / "python")
        full.update(env or {})
        return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                              timeout=timeout, env=full)
    return run


@pytest.fixture(scope="session")
def muscle_bc_run(tmp_path_factory, cli) -> pathlib.Path:
    """A short muscle-bc experiment (30 LM epochs instead of 500; about 3 s):
    its DIR/dataset, policy.json and results.json."""
    out = tmp_path_factory.mktemp("muscle") / "muscle-bc"
    cli("experiment", "muscle-bc", "--epochs", 30, "--out", out, timeout=300)
    return out

# Gymnasium's own env suite, run in a subprocess that imports Gymnasium by
# test_gymnasium_env_suite.py (this process must not import Gymnasium)
collect_ignore = ["gymnasium_env_suite"]
