"""demogym against the real Gymnasium (gymnasium_checks.py): check_env on
every env, gymnasium.make / make_vec by the registered demogym/<EnvId> ids,
the common wrappers, AsyncVectorEnv over demogym.make and the vector env's
autoreset against Gymnasium's SyncVectorEnv, also stepped asynchronously
(step_async / step_wait, send / recv). Each check runs in a Python
subprocess that imports Gymnasium (installed, else the peers' copy:
peers.py); without either, the tests skip."""
import os
import pathlib
import subprocess
import sys

import pytest

from peers import PEERS, gymnasium_path

HERE = pathlib.Path(__file__).resolve().parent
REPO = HERE.parents[2]
GYMNASIUM = gymnasium_path()
pytestmark = pytest.mark.skipif(
    GYMNASIUM is None, reason=f"needs Gymnasium: neither `import gymnasium` nor {PEERS} works")

CHECKS = ["check_registry_matches_server", "check_env_every_env", "check_make_and_make_vec",
          "check_wrappers", "check_autoreset_matches_sync", "check_async_vector_env",
          "check_pickle", "check_step_async_matches_gymnasium", "check_send_recv_matches_sync"]


def test_every_check_is_run():
    text = (HERE / "gymnasium_checks.py").read_text()
    defined = [line.split("(")[0][4:] for line in text.splitlines()
               if line.startswith("def check_")]
    assert sorted(defined) == sorted(CHECKS)


@pytest.mark.parametrize("check", CHECKS)
def test_gymnasium(check: str, endpoint: str) -> None:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        p for p in (str(REPO / "clients" / "python"), GYMNASIUM) if p)
    result = subprocess.run([sys.executable, str(HERE / "gymnasium_checks.py"), check, endpoint],
                            capture_output=True, text=True, timeout=120, env=env)
    assert result.returncode == 0 and f"ok {check}" in result.stdout, \
        f"{check}:\n{result.stdout}\n{result.stderr}"
