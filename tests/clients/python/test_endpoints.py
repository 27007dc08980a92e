"""Several servers behind one client (docs/design.md §11.10) with real
processes: `demogym collect --endpoint A,B` writes the one-server dataset byte
for byte with both servers working, also when one is SIGKILLed in the middle
of the job; handles made through a two-server Python client stay on their
server, and the Python collect spreads its requests the same way. Every process is killed by PID in a finally, also on failure."""
import contextlib
import pathlib
import subprocess
import time
from typing import Iterator, List, Tuple

import pytest

import numpy as np

from demogym import collect as collect_py
from demogym._proto import pb
from demogym.client import Client
from demogym.errors import ServerUnavailableError
from test_crash_restart import ServerProcess, free_port, same_dataset

ENV = "CartPoleSwingUp-v0"


@contextlib.contextmanager
def two_servers(bin_dir: pathlib.Path, base: pathlib.Path) -> Iterator[Tuple[ServerProcess, ...]]:
    servers = tuple(ServerProcess(bin_dir, f"tcp://127.0.0.1:{free_port()}", base / f"s{i}.log")
                    for i in range(2))
    try:
        for server in servers:
            server.start()
        yield servers
    finally:
        for server in servers:
            server.kill()


def collect(bin_dir: pathlib.Path, endpoint: str, out: pathlib.Path,
            timeout: str = "3") -> List[str]:
    # 4 requests of 2 episodes with two servers; a silent server is dropped
    # after 2 tries of `timeout` + 2 x 30 s / 100
    return [str(bin_dir / "demogym"), "collect", ENV, "--teacher", "bangbang-pd",
            "--episodes", "8", "--duration", "30", "--seed", "5", "--init", "random",
            "--sensor-noise-deg", "0.5", "--endpoint", endpoint, "--out", str(out),
            "--timeout", timeout, "--tries", "2"]


def answered_by(stderr: str, endpoint: str) -> int:
    """Progress lines of requests that `endpoint` answered."""
    return sum(1 for line in stderr.splitlines()
               if line.startswith("demonstrate: ") and line.endswith(" from " + endpoint))


@pytest.fixture(scope="module")
def reference(tmp_path_factory, bin_dir) -> pathlib.Path:
    """The dataset of one server."""
    base = tmp_path_factory.mktemp("one")
    server = ServerProcess(bin_dir, f"tcp://127.0.0.1:{free_port()}", base / "server.log")
    try:
        server.start()
        subprocess.run(collect(bin_dir, server.endpoint, base / "dataset"), check=True,
                       capture_output=True, timeout=120)
    finally:
        server.kill()
    return base / "dataset"


def test_two_servers_write_the_one_server_dataset(tmp_path, bin_dir, reference) -> None:
    with two_servers(bin_dir, tmp_path) as (a, b):
        run = subprocess.run(collect(bin_dir, f"{a.endpoint},{b.endpoint}", tmp_path / "out"),
                             capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert answered_by(run.stderr, a.endpoint) > 0, run.stderr
    assert answered_by(run.stderr, b.endpoint) > 0, run.stderr
    same_dataset(reference, tmp_path / "out")


def test_a_server_killed_mid_job_leaves_the_job_to_the_other(tmp_path, bin_dir,
                                                             reference) -> None:
    with two_servers(bin_dir, tmp_path) as (a, b):
        process = subprocess.Popen(
            collect(bin_dir, f"{a.endpoint},{b.endpoint}", tmp_path / "out", timeout="1"),
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        try:
            # b's first message from the client is a Demonstrate (ListEnvs went
            # to a): kill it while it runs its requests
            deadline = time.monotonic() + 30
            while "new " not in b.log.read_text(errors="replace"):
                assert process.poll() is None, "collect ended before the kill"
                assert time.monotonic() < deadline, "b got no request"
                time.sleep(0.005)
            b.kill()
            _, stderr = process.communicate(timeout=120)
        finally:
            if process.poll() is None:
                process.kill()
                process.wait(timeout=10)
    assert process.returncode == 0, stderr
    assert answered_by(stderr, a.endpoint) == 4, stderr
    assert answered_by(stderr, b.endpoint) == 0, stderr
    same_dataset(reference, tmp_path / "out")


def test_handles_stay_on_the_server_that_made_them(tmp_path, bin_dir) -> None:
    with two_servers(bin_dir, tmp_path) as (a, b):
        client = Client([a.endpoint, b.endpoint], timeout_s=0.5, tries=1)
        try:
            handles = [client.call("make", pb.Make(env_id=ENV, num_envs=1, seed=1)).handle
                       for _ in range(2)]
            assert sorted(h >> 48 for h in handles) == [0, 1]
            first = [list(client.call("reset", pb.Reset(handle=h, seeds=[7])).obs)
                     for h in handles]
            assert first[0] == first[1]
            for i in range(20):
                obs = [list(client.call("step", pb.Step(handle=h, actions=[0.1 * (i % 5) - 0.2])).obs)
                       for h in handles]
                assert obs[0] == obs[1], i
            # with b gone, a's handle goes on and b's times out
            b.kill()
            on_a = next(h for h in handles if h >> 48 == 0)
            on_b = next(h for h in handles if h >> 48 == 1)
            client.call("step", pb.Step(handle=on_a, actions=[0.0]))
            with pytest.raises(ServerUnavailableError):
                client.call("step", pb.Step(handle=on_b, actions=[0.0]))
            client.call("close", pb.Close(handle=on_a))
            assert client.ping()  # b is dropped: Ping goes to a
        finally:
            client.close()


def test_python_collect_spreads_over_both(tmp_path, bin_dir, capfd) -> None:
    with two_servers(bin_dir, tmp_path) as (a, b):
        kwargs = dict(episodes=6, duration_s=5.0, seed=2, init="random", sensor_noise_deg=0.5)
        one = collect_py(ENV, "bangbang-pd", endpoint=a.endpoint, progress=False, **kwargs)
        two = collect_py(ENV, "bangbang-pd", endpoint=f"{a.endpoint},{b.endpoint}", **kwargs)
        stderr = capfd.readouterr().err
        # a port nobody listens on: its requests time out and move to a
        silent = f"tcp://127.0.0.1:{free_port()}"
        moved = collect_py(ENV, "bangbang-pd", endpoint=f"{silent},{a.endpoint}", timeout_s=0.5,
                           progress=False, **kwargs)
    assert answered_by(stderr, a.endpoint) > 0 and answered_by(stderr, b.endpoint) > 0, stderr
    assert len(one.episodes) == len(two.episodes) == 6
    for x, y, z in zip(one.episodes, two.episodes, moved.episodes):
        np.testing.assert_array_equal(x.observations, y.observations)
        np.testing.assert_array_equal(x.actions, y.actions)
        np.testing.assert_array_equal(x.observations, z.observations)
