"""Clients that die do not lock others out (docs/design.md §11.8): the server
notices a closed connection (its socket monitor) and, after
--disconnect-grace-s without a message from that client, frees its handles
so that it no longer counts against --max-clients. A client that reconnects
within the grace period (a Lazy Pirate retry) keeps its env and its state."""
import os
import pathlib
import signal
import subprocess
import sys
import time

from demogym._proto import pb
from demogym.client import Client
from demogym.errors import ResourceExhaustedError
from demogym.server import EmbeddedServer
from raw_client import ENV, RawClient, error_code, step

REPO = pathlib.Path(__file__).resolve().parents[3]

HOLD_AN_ENV = f"""
import sys, time
from demogym._proto import pb
from demogym.client import Client
client = Client(sys.argv[1])
client.call("make", pb.Make(env_id="{ENV}", seed=1))
print("made", flush=True)
time.sleep(600)
"""


def hold_an_env(endpoint: str) -> subprocess.Popen:
    """A Python client process that makes an env and waits to be killed."""
    env = dict(os.environ, PYTHONPATH=str(REPO / "clients" / "python"))
    process = subprocess.Popen(["/usr/bin/python3", "-c", HOLD_AN_ENV, endpoint], env=env,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert process.stdout is not None
    line = process.stdout.readline()
    assert line.strip() == "made", f"{line}{process.stderr.read() if process.stderr else ''}"
    return process


def test_killed_clients_make_room_for_a_new_one_at_once(bin_dir):
    server = EmbeddedServer(bin_dir / "demogym-server", extra_args=[
        "--max-clients", "2", "--disconnect-grace-s", "2"])
    holders = []
    try:
        holders = [hold_an_env(server.endpoint) for _ in range(2)]
        with Client(server.endpoint) as third:
            try:
                third.call("make", pb.Make(env_id=ENV, seed=3))
                raise AssertionError("a third client got past --max-clients 2")
            except ResourceExhaustedError as e:
                assert "--max-clients" in str(e)
            for holder in holders:
                holder.send_signal(signal.SIGKILL)
                holder.wait(timeout=10)
            killed = time.monotonic()
            while True:
                try:
                    third.call("make", pb.Make(env_id=ENV, seed=3))
                    break
                except ResourceExhaustedError:
                    assert time.monotonic() - killed < 30, "still locked out 30 s after the kill"
                    time.sleep(0.1)
            served_after = time.monotonic() - killed
        print(f"the third client was served {served_after:.2f} s after the kill", file=sys.stderr)
        # at --max-clients the server evicts gone clients within their grace
        # (oldest first) rather than refuse a live one (docs/design.md §11.8)
        assert served_after < 1.5, "the killed clients were not evicted within their grace"
    finally:
        for holder in holders:
            if holder.poll() is None:
                holder.kill()
                holder.wait(timeout=10)
        server.stop()


def test_a_reconnect_within_the_grace_period_keeps_the_env(bin_dir):
    server = EmbeddedServer(bin_dir / "demogym-server", extra_args=["--disconnect-grace-s", "1"])
    client, reference = RawClient(server.endpoint, b"dg-reconnects"), None
    try:
        reference = RawClient(server.endpoint, b"dg-reference")
        ref_handle = reference.call(1, "make", pb.Make(env_id=ENV, seed=5)).make.handle
        expected = [list(reference.call(2, "reset", pb.Reset(handle=ref_handle)).reset.obs)]
        for k, action in enumerate([0.5, -0.5, 0.25]):
            expected.append(list(reference.call(3 + k, "step", step(ref_handle, action)).step.obs))

        handle = client.call(1, "make", pb.Make(env_id=ENV, seed=5)).make.handle
        assert list(client.call(2, "reset", pb.Reset(handle=handle)).reset.obs) == expected[0]
        assert list(client.call(3, "step", step(handle, 0.5)).step.obs) == expected[1]
        # the connection drops; the client is back within the grace period
        client.close()
        time.sleep(0.3)
        client.reopen()
        assert list(client.call(4, "step", step(handle, -0.5)).step.obs) == expected[2]
        # the old connection's close does not count against the new one:
        # idle (connected) longer than the grace period, the env stays
        time.sleep(2.0)
        assert list(client.call(5, "step", step(handle, 0.25)).step.obs) == expected[3]
        # gone for longer than the grace period: the env is freed
        client.close()
        time.sleep(2.5)
        client.reopen()
        expired = client.call(6, "step", step(handle))
        assert error_code(expired) == "NOT_FOUND", expired
        assert "disconnected" in expired.error.message and "--disconnect-grace-s" in \
            expired.error.message
    finally:
        client.close()
        if reference is not None:
            reference.close()
        server.stop()
