"""Gymnasium's own env tests (tests/envs/test_envs.py and test_rendering.py
at its commit 3f0476a8, copied into gymnasium_env_suite/ with the selection
changed to the demogym/<EnvId> ids) pass for every registered id. The suite
runs in a pytest subprocess that imports Gymnasium (installed, else the
peers' copy: peers.py); without either, the test skips."""
import os
import pathlib
import re
import subprocess
import sys

import pytest

from demogym.registration import BUILTIN_ENVS, gymnasium_id
from peers import PEERS, gymnasium_path

HERE = pathlib.Path(__file__).resolve().parent
SUITE = HERE / "gymnasium_env_suite"
REPO = HERE.parents[2]
GYMNASIUM = gymnasium_path()
# the suite's tests that run once per env id
PER_ID = ["tests/envs/test_envs.py::test_all_env_api",
          "tests/envs/test_envs.py::test_all_env_passive_env_checker",
          "tests/envs/test_envs.py::test_env_determinism_rollout",
          "tests/envs/test_envs.py::test_pickle_env",
          "tests/envs/test_rendering.py::test_render_modes"]


def test_the_copied_files_differ_from_gymnasiums_only_in_the_selection():
    peers_tests = PEERS / "tests"
    if not peers_tests.is_dir():
        pytest.skip(f"needs Gymnasium's tests at {peers_tests}")
    for name in ("__init__.py", "envs/__init__.py", "envs/test_envs.py", "envs/test_rendering.py"):
        assert (SUITE / "tests" / name).read_text() == (peers_tests / name).read_text(), name
    ours = (SUITE / "tests/envs/utils.py").read_text().splitlines()
    theirs = (peers_tests / "envs/utils.py").read_text().splitlines()
    assert [ln for ln in ours if ln not in theirs] == [
        "import demogym  # noqa: F401  (demogym: registers demogym/<EnvId>)",
        "    # demogym: the selection is the ids that `import demogym` registers, demogym/<EnvId>.",
        '    if env_spec.namespace == "demogym":']


@pytest.mark.skipif(GYMNASIUM is None,
                    reason=f"needs Gymnasium: neither `import gymnasium` nor {PEERS} works")
def test_gymnasiums_env_suite_passes_for_every_demogym_id(tmp_path):
    # only the gymnasium package of the peers' copy: its own tests/ must not shadow the suite's
    paths = [str(REPO / "clients" / "python")]
    if GYMNASIUM:
        (tmp_path / "gymnasium").symlink_to(pathlib.Path(GYMNASIUM) / "gymnasium")
        paths.append(str(tmp_path))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(paths), MPLBACKEND="Agg")
    env.pop("DISPLAY", None)
    result = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-rA", "-p", "no:cacheprovider",
         f"--rootdir={SUITE}", f"--confcutdir={SUITE}", "tests/envs"],
        cwd=SUITE, capture_output=True, text=True, timeout=540, env=env)
    output = result.stdout + result.stderr
    assert result.returncode == 0, output
    passed = set(re.findall(r"^PASSED (\S+)", result.stdout, re.MULTILINE))
    expected = {f"{test}[{gymnasium_id(env_id)}]" for test in PER_ID for env_id in BUILTIN_ENVS}
    assert expected <= passed, f"not passed: {sorted(expected - passed)}\n{output}"
