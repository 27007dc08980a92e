"""`pip install ./clients/python` into a venv made with
--system-site-packages (no PyPI: --no-build-isolation --no-deps over
Debian's numpy, pyzmq, protobuf, h5py and setuptools), then from that venv's
python, outside the repository: demogym imports from the venv, finds its
protocol schema there, and gymnasium.make("demogym/CartPoleSwingUp-v0")
resets and steps against the build's server. Also: one version everywhere."""
import importlib.util
import os
import pathlib
import re
import shutil
import subprocess
import sys
import textwrap

import pytest

import demogym
from demogym.client import Client
from peers import gymnasium_path

HERE = pathlib.Path(__file__).resolve().parent
REPO = HERE.parents[2]


def _copy_sources(dest: pathlib.Path) -> pathlib.Path:
    """clients/python and proto/ copied (the build writes egg-info and build/
    beside the sources; other tests run from the same tree meanwhile)."""
    ignore = shutil.ignore_patterns("build", "*.egg-info", "__pycache__", "*.pyc")
    shutil.copytree(REPO / "clients" / "python", dest / "clients" / "python", ignore=ignore)
    shutil.copytree(REPO / "proto", dest / "proto", ignore=ignore)
    return dest / "clients" / "python"


def test_version_is_one(endpoint):
    """demogym.__version__ (pyproject's dynamic version) = CMake's project
    VERSION = the server's Pong."""
    cmake = (REPO / "CMakeLists.txt").read_text()
    match = re.search(r"project\(demogym VERSION ([0-9.]+)", cmake)
    assert match, "CMakeLists.txt has no project(demogym VERSION ...)"
    assert demogym.__version__ == match.group(1)
    with Client(endpoint) as client:
        assert client.ping() == f"demogym-server {demogym.__version__}"
    pyproject = (REPO / "clients" / "python" / "pyproject.toml").read_text()
    assert 'version = {attr = "demogym.__version__"}' in pyproject


def test_pip_install_in_a_venv(tmp_path, endpoint):
    if shutil.which("protoc") is None:
        pytest.skip("needs protoc (Debian's protobuf-compiler)")
    missing = [m for m in ("pip", "setuptools", "venv") if importlib.util.find_spec(m) is None]
    if missing:
        pytest.skip(f"needs {', '.join(missing)}: apt-get install python3-pip python3-setuptools "
                    "python3-venv")
    source = _copy_sources(tmp_path / "src")
    venv = tmp_path / "venv"
    # the system's pip serves the venv (--system-site-packages): no ensurepip, no network
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", "--system-site-packages",
                    str(venv)], check=True, timeout=60)
    python = venv / "bin" / "python"
    install = subprocess.run(
        [str(python), "-m", "pip", "install", "--no-build-isolation", "--no-deps", "--no-index",
         "--quiet", "--disable-pip-version-check", str(source)],
        capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert install.returncode == 0, install.stdout + install.stderr
    shutil.rmtree(tmp_path / "src")  # the installed package stands alone

    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "DEMOGYM_PROTO")}
    env["DEMOGYM_CACHE_DIR"] = str(tmp_path / "cache")
    gymnasium = gymnasium_path()
    if gymnasium is None:
        pytest.skip("needs Gymnasium (installed or the peers' copy)")
    if gymnasium:
        env["PYTHONPATH"] = gymnasium
    code = textwrap.dedent(f"""
        import gymnasium, demogym, demogym._proto as proto
        assert demogym.__file__.startswith({str(venv)!r}), demogym.__file__
        assert str(proto.PROTO_FILE).startswith({str(venv)!r}), proto.PROTO_FILE
        env = gymnasium.make("demogym/CartPoleSwingUp-v0", endpoint={endpoint!r},
                             sensor_noise_deg=1)
        obs, info = env.reset(seed=3)
        obs, reward, terminated, truncated, info = env.step([0.0])
        assert obs.shape == (4,) and not terminated and not truncated
        env.close()
        print("ok", demogym.__version__)
        """)
    run = subprocess.run([str(python), "-c", code], capture_output=True, text=True,
                         timeout=60, env=env, cwd=tmp_path)
    assert run.returncode == 0, run.stdout + run.stderr
    assert run.stdout.strip() == f"ok {demogym.__version__}"
