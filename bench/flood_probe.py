#!/usr/bin/python3
"""A hostile client against a fresh demogym-server: the server's peak RSS.

Scenarios (docs/design.md §11.9; loopback, the server's default flags):
  slow-reader  a DEALER with RCVHWM 1 and a 4 KiB receive buffer sends a
               Demonstrate (200 episodes x 30 s of cart-pole, ~54 MB reply)
               every 0.5 s and never reads; then reads everything.
  padded       Steps on a 1-env handle, each padded with an unknown 64 MB field.
  wrong-length 64 MB Steps of the wrong length on a handle busy with a long Step.
Prints the server's VmHWM, the replies by kind and the pings another
client got answered meanwhile.

  /usr/bin/python3 bench/flood_probe.py --server build/bin/demogym-server \\
      --scenario slow-reader --seconds 30
"""
from __future__ import annotations

import argparse
import pathlib
import subprocess
import sys
import threading
import time
from typing import Dict, List

import zmq

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "clients" / "python"))
from demogym._proto import pb  # noqa: E402
from demogym._wire_bytes import encode_varint  # noqa: E402


def status_mib(pid: int, field: str) -> float:
    for line in pathlib.Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


def dealer(context: zmq.Context, endpoint: str, slow: bool) -> zmq.Socket:
    s = context.socket(zmq.DEALER)
    s.setsockopt(zmq.LINGER, 0)
    if slow:
        s.setsockopt(zmq.RCVHWM, 1)
        s.setsockopt(zmq.RCVBUF, 4096)
    s.connect(endpoint)
    return s


def call(s: zmq.Socket, request: "pb.Request", timeout_ms: int = 60000) -> "pb.Reply":
    s.send(request.SerializeToString())
    if not s.poll(timeout_ms):
        raise RuntimeError(f"no reply to {request.request_id}")
    reply = pb.Reply()
    reply.ParseFromString(s.recv())
    return reply


def padded(request: "pb.Request", padding: int) -> bytes:
    """The request with an unknown length-delimited field 1000 of `padding` bytes."""
    return (request.SerializeToString() + encode_varint((1000 << 3) | 2) + encode_varint(padding) +
            b"x" * padding)


def make_reset(s: zmq.Socket, env: str, n: int, options: Dict[str, float], ids: List[int]) -> int:
    make = pb.Request(request_id=ids[0])
    make.make.env_id = env
    make.make.num_envs = n
    for k, v in options.items():
        make.make.options[k].number = v
    handle = call(s, make).make.handle
    reset = pb.Request(request_id=ids[0] + 1)
    reset.reset.handle = handle
    call(s, reset)
    ids[0] += 2
    return handle


class Pinger(threading.Thread):
    def __init__(self, context: zmq.Context, endpoint: str) -> None:
        super().__init__(daemon=True)
        self.socket = dealer(context, endpoint, False)
        self.stop = False
        self.latencies: List[float] = []
        self.lost = 0

    def run(self) -> None:
        i = 1
        while not self.stop:
            t = time.monotonic()
            self.socket.send(pb.Request(request_id=i, ping=pb.Ping()).SerializeToString())
            if self.socket.poll(5000):
                self.socket.recv()
                self.latencies.append(time.monotonic() - t)
            else:
                self.lost += 1
                return
            i += 1
            time.sleep(0.05)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--server", required=True)
    parser.add_argument("--scenario", choices=["slow-reader", "padded", "wrong-length"],
                        required=True)
    parser.add_argument("--seconds", type=float, default=30.0)
    parser.add_argument("--count", type=int, default=40, help="Steps of a flood")
    parser.add_argument("--settle", type=float, default=0.0,
                        help="seconds to wait after sending, before reading")
    parser.add_argument("--flags", default="", help="more server flags")
    args = parser.parse_args()
    server = subprocess.Popen([args.server, "--bind", "tcp://127.0.0.1:*", "--quiet"] +
                              args.flags.split(), stderr=subprocess.PIPE, text=True)
    try:
        line = server.stderr.readline()
        endpoint = line.split("listening on ")[1].strip()
        context = zmq.Context()
        pinger = Pinger(context, endpoint)
        pinger.start()
        kinds: Dict[str, int] = {}
        s = dealer(context, endpoint, args.scenario == "slow-reader")
        ids = [1]
        sent = 0
        if args.scenario == "slow-reader":
            end = time.monotonic() + args.seconds
            while time.monotonic() < end:
                r = pb.Request(request_id=ids[0])
                ids[0] += 1
                d = r.demonstrate
                d.env_id, d.teacher_id = "CartPoleSwingUp-v0", "bangbang-pd"
                d.episodes, d.duration_s, d.seed = 200, 30.0, ids[0]
                d.init_mode = pb.Demonstrate.INIT_RANDOM
                s.send(r.SerializeToString())
                sent += 1
                time.sleep(0.5)
        else:
            if args.scenario == "padded":
                handle = make_reset(s, "CartPoleSwingUp-v0", 1, {}, ids)
                actions = 1
            else:
                handle = make_reset(s, "FlexArm-v0", 6, {"segments": 16, "physics_dt": 1e-6},
                                    ids)
                actions = 12
                slow = pb.Request(request_id=ids[0])
                ids[0] += 1
                slow.step.handle = handle
                slow.step.actions.extend([0.0] * actions)
                s.send(slow.SerializeToString())
                sent += 1
            # one body serialized once; each request its own request_id in front
            # (concatenated messages merge)
            body = pb.Request()
            body.step.handle = handle
            if args.scenario == "padded":
                body.step.actions.extend([0.0] * actions)
                tail = padded(body, 64_000_000)
            else:
                body.step.actions.extend([0.0] * 8_000_000)
                tail = body.SerializeToString()
            for _ in range(args.count):
                s.send(pb.Request(request_id=ids[0]).SerializeToString() + tail)
                ids[0] += 1
                sent += 1
        time.sleep(args.settle)
        peak_before_read = status_mib(server.pid, "VmHWM")
        got = 0
        largest = 0
        messages: Dict[str, str] = {}
        while got < sent and s.poll(120000):
            reply = pb.Reply()
            reply.ParseFromString(s.recv())
            kind = reply.WhichOneof("body")
            if reply.HasField("error"):
                kind = pb.Error.Code.Name(reply.error.code)
                messages.setdefault(kind, reply.error.message)
            else:
                largest = max(largest, len(reply.SerializeToString()))
            kinds[str(kind)] = kinds.get(str(kind), 0) + 1
            got += 1
        pinger.stop = True
        pinger.join()
        lat = sorted(pinger.latencies) or [float("nan")]
        print(f"{args.scenario}: sent {sent}, replies {got} {kinds}; server VmHWM "
              f"{peak_before_read:.0f} MiB before reading, {status_mib(server.pid, 'VmHWM'):.0f} "
              f"MiB at the end; pings answered {len(pinger.latencies)}, lost {pinger.lost}, "
              f"max {1000 * lat[-1]:.0f} ms; largest reply {largest / 1e6:.1f} MB")
        for kind, message in messages.items():
            print(f"  {kind}: {message[:300]}")
    finally:
        server.kill()
        server.wait()


if __name__ == "__main__":
    main()
