#!/usr/bin/python3
"""Resident memory per env of each plant (docs/design.md §11, budgets).

For each env id: starts build/bin/demogym-server on a free loopback port,
reads its VmRSS with no envs, makes `--envs` envs in vector handles of
`--handle` through the Python client (clients/python), resets them and steps
them once, reads VmRSS again and prints

    (RSS with the envs - RSS without) / envs   [bytes per env]

The server is killed by PID in a finally, also on failure.

    /usr/bin/python3 bench/rss_per_env.py [--envs 1024] [--handle 256]
"""
from __future__ import annotations

import argparse
import os
import pathlib
import signal
import socket
import subprocess
import sys
import time
from typing import List

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "clients" / "python"))

import demogym  # noqa: E402  (after the path above)

PLANTS = ["CartPoleSwingUp-v0", "FurutaSwingUp-v0", "MuscleArmReach-v0"]


def free_port() -> int:
    """A loopback port nobody listens on (the kernel's choice)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def rss_bytes(pid: int) -> int:
    """VmRSS of process `pid` [bytes] (/proc/PID/status)."""
    for line in pathlib.Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) * 1024
    raise RuntimeError(f"no VmRSS in /proc/{pid}/status")


def wait_listening(endpoint: str, process: subprocess.Popen, timeout_s: float) -> None:
    """Pings until the server answers (or fails when it exits or times out)."""
    deadline = time.monotonic() + timeout_s
    while True:
        if process.poll() is not None:
            raise RuntimeError(f"demogym-server exited with status {process.returncode}")
        try:
            with demogym.Client(endpoint, timeout_s=1.0, tries=1) as client:
                client.ping()
                return
        except demogym.DemogymError:
            if time.monotonic() > deadline:
                raise


def measure(binary: pathlib.Path, env_id: str, envs: int, handle: int) -> float:
    """Bytes of resident memory per env of `env_id`."""
    endpoint = f"tcp://127.0.0.1:{free_port()}"
    process = subprocess.Popen(
        [str(binary), "--bind", endpoint, "--quiet", "--threads", "2"],
        stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    handles: List[demogym.envs.RemoteVectorEnv] = []
    try:
        wait_listening(endpoint, process, 30.0)
        demogym.list_envs(endpoint)  # warm the server's reply path
        before = rss_bytes(process.pid)
        made = 0
        while made < envs:
            n = min(handle, envs - made)
            vec = demogym.make_vec(env_id, n, endpoint=endpoint, seed=made, timeout_s=60.0)
            handles.append(vec)
            vec.reset()
            vec.step(np.zeros((n,) + vec.single_action_space.shape))
            made += n
        after = rss_bytes(process.pid)
        return (after - before) / envs
    finally:
        for vec in handles:
            try:
                vec.close()
            except demogym.DemogymError:
                pass
        process.send_signal(signal.SIGKILL)
        process.wait()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", type=int, default=1024, help="envs made of each plant")
    parser.add_argument("--handle", type=int, default=256, help="envs per vector handle")
    parser.add_argument("--binary", default=str(ROOT / "build" / "bin" / "demogym-server"))
    args = parser.parse_args()
    binary = pathlib.Path(args.binary)
    if not os.access(binary, os.X_OK):
        print(f"no server binary at {binary}; build it first", file=sys.stderr)
        return 1
    print(f"{'env':24s} {'bytes/env':>12s}  ({args.envs} envs in handles of {args.handle})")
    for env_id in PLANTS:
        per_env = measure(binary, env_id, args.envs, args.handle)
        print(f"{env_id:24s} {per_env:12.0f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
