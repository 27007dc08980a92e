"""One version everywhere. The install itself (`cmake --install`, `pip
install ./clients/python` into a fresh venv, the Quickstart from outside the
repository with only PATH set) is tests/packaging/python_install_check.py,
ctest `packaging_python`."""
import pathlib
import re

import demogym
from demogym.client import Client

HERE = pathlib.Path(__file__).resolve().parent
REPO = HERE.parents[2]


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
