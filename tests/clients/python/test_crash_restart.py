"""Crash and restart with real processes (docs/design.md §11): demogym-server
SIGKILLed in the middle of a `demogym collect` and started again on the same
endpoint, and the collect itself SIGKILLed and started again; both end with
the dataset of an uninterrupted run, byte for byte. Every process is killed
by PID in a finally, also on failure."""
import contextlib
import filecmp
import pathlib
import signal
import socket
import subprocess
import time
from typing import Iterator, List

import pytest

ENV = "CartPoleSwingUp-v0"
EPISODES = 8
DURATION = 150  # s: a request of 2 episodes takes most of a second


def free_port() -> int:
    """A loopback port free now; the test binds it itself, twice."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class ServerProcess:
    """build/bin/demogym-server on a fixed endpoint, startable again after a kill."""

    def __init__(self, bin_dir: pathlib.Path, endpoint: str, log: pathlib.Path) -> None:
        self.bin_dir, self.endpoint, self.log = bin_dir, endpoint, log
        self.process: subprocess.Popen | None = None

    def start(self) -> None:
        with open(self.log, "ab") as log:
            self.process = subprocess.Popen(
                [str(self.bin_dir / "demogym-server"), "--bind", self.endpoint, "--threads", "2"],
                stdout=subprocess.DEVNULL, stderr=log)
        listening = f"listening on {self.endpoint}"
        deadline = time.monotonic() + 20
        while listening not in self.log.read_text(errors="replace"):
            assert self.process.poll() is None, self.log.read_text(errors="replace")
            assert time.monotonic() < deadline, "demogym-server did not start"
            time.sleep(0.02)

    def kill(self) -> None:
        if self.process is not None and self.process.poll() is None:
            self.process.send_signal(signal.SIGKILL)
            self.process.wait(timeout=10)


@contextlib.contextmanager
def running_server(bin_dir: pathlib.Path, log: pathlib.Path) -> Iterator[ServerProcess]:
    server = ServerProcess(bin_dir, f"tcp://127.0.0.1:{free_port()}", log)
    try:
        server.start()
        yield server
    finally:
        server.kill()


def collect_args(bin_dir: pathlib.Path, endpoint: str, out: pathlib.Path) -> List[str]:
    # default request sizing: with the journal, requests of the server's 2
    # threads; 5 tries of 1 s + 2 x 150 s / 100 each cover a restart
    return [str(bin_dir / "demogym"), "collect", ENV, "--teacher", "bangbang-pd",
            "--episodes", str(EPISODES), "--duration", str(DURATION), "--seed", "5", "--init", "random",
            "--sensor-noise-deg", "0.5", "--endpoint", endpoint, "--out", str(out),
            "--timeout", "1", "--tries", "5"]


def cpu_ticks(pid: int) -> int:
    """User + system CPU time of a process, in clock ticks (/proc/PID/stat)."""
    fields = pathlib.Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return int(fields[11]) + int(fields[12])


def progress_seconds(stderr: str) -> dict:
    """The collect's progress lines "demonstrate: K/N episodes (S s)" as {K: S}."""
    out = {}
    for line in stderr.splitlines():
        if line.startswith("demonstrate: ") and line.endswith(" s)"):
            k = int(line.split()[1].split("/")[0])
            out[k] = float(line.rsplit("(", 1)[1].split()[0])
    return out


def journalled(out: pathlib.Path) -> int:
    return len(list(pathlib.Path(str(out) + ".journal").glob("episode-*.pb")))


def wait_for_episodes(process: subprocess.Popen, out: pathlib.Path, n: int) -> int:
    """Waits until the journal holds n episodes; the collect must still run."""
    deadline = time.monotonic() + 60
    while journalled(out) < n:
        assert process.poll() is None, "collect ended before the kill"
        assert time.monotonic() < deadline, "no episode journalled"
        time.sleep(0.005)
    assert process.poll() is None, "collect ended before the kill"
    return journalled(out)


def same_dataset(a: pathlib.Path, b: pathlib.Path) -> None:
    # byte for byte: learners/dataset.cc writes no HDF5 object timestamps
    for name in ("main_data.hdf5", "metadata.json"):
        assert filecmp.cmp(a / "data" / name, b / "data" / name, shallow=False), name


@pytest.fixture(scope="module")
def reference(tmp_path_factory, bin_dir) -> pathlib.Path:
    """The uninterrupted run's dataset."""
    base = tmp_path_factory.mktemp("reference")
    out = base / "dataset"
    with running_server(bin_dir, base / "server.log") as server:
        subprocess.run(collect_args(bin_dir, server.endpoint, out), check=True,
                       capture_output=True, timeout=120)
    return out


def test_a_server_killed_and_restarted_mid_collect(tmp_path, bin_dir, reference):
    out = tmp_path / "dataset"
    log = tmp_path / "server.log"
    collect: subprocess.Popen | None = None
    with running_server(bin_dir, log) as server:
        try:
            collect = subprocess.Popen(collect_args(bin_dir, server.endpoint, out),
                                       stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            wait_for_episodes(collect, out, 2)
            # the server busy with the second request (50 ms of CPU after the
            # first reply), which dies with it: the client waits out its try
            ticks = cpu_ticks(server.process.pid)
            while cpu_ticks(server.process.pid) < ticks + 5:
                assert collect.poll() is None and journalled(out) == 2
                time.sleep(0.002)
            server.kill()
            assert collect.poll() is None and journalled(out) == 2
            time.sleep(0.5)
            server.start()    # the same endpoint: the collect's retry reaches it
            stdout, stderr = collect.communicate(timeout=120)
            assert collect.returncode == 0, stderr
        finally:
            if collect is not None and collect.poll() is None:
                collect.kill()
                collect.wait(timeout=10)
    assert f"wrote {EPISODES} episodes" in stdout
    # the second request was lost and retried: a whole try (1 s + 3 s) between
    # the first two replies
    seconds = progress_seconds(stderr)
    assert seconds[4] - seconds[2] > 3.5, stderr
    # the restarted server served the same client
    text = log.read_text()
    assert text.count("listening on") == 2
    assert text.split("listening on")[2].count("new client") == 1, text
    assert not pathlib.Path(str(out) + ".journal").exists()
    same_dataset(reference, out)


def test_a_collect_killed_and_started_again(tmp_path, bin_dir, reference):
    out = tmp_path / "dataset"
    collect: subprocess.Popen | None = None
    with running_server(bin_dir, tmp_path / "server.log") as server:
        try:
            collect = subprocess.Popen(collect_args(bin_dir, server.endpoint, out),
                                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            done = wait_for_episodes(collect, out, 3)
            collect.send_signal(signal.SIGKILL)  # in the middle of the next request
            collect.wait(timeout=10)
            assert collect.returncode == -signal.SIGKILL
            assert done < EPISODES and not (out / "data").exists()
            again = subprocess.run(collect_args(bin_dir, server.endpoint, out),
                                   capture_output=True, text=True, timeout=120)
        finally:
            if collect is not None and collect.poll() is None:
                collect.kill()
                collect.wait(timeout=10)
    assert again.returncode == 0, again.stderr
    resumed = int(again.stderr.split("resuming after ")[1].split("/")[0])
    assert resumed >= done  # by episode: nothing journalled is lost
    assert not pathlib.Path(str(out) + ".journal").exists()
    same_dataset(reference, out)
