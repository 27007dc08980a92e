"""Client-side protocol evaluation against the server's, measured in one run
(docs/design.md §8.8): grid36 of one MLP on cart-pole

- server-side: the Evaluate message (demogym.evaluate_remote) with the MLP
  sent as a demogym.v1.Mlp;
- client-side: demogym.benchmark's evaluation (its default: all 36
  episodes in one handle stepped synchronously where the server is on this
  machine of <= 2 cores, else as two double-buffered halves of 18, one
  stepping while the callable runs on the other: double_buffer_pays; and,
  for comparison, each of the two forced) of the same MLP as a plain numpy callable
  (the weights read out of the MlpPolicy: no demogym code in the forward
  pass), and of the MlpPolicy itself;

each the median of --rounds alternating rounds, and the ratio client ÷
server (target ≤ 2.5). The outcomes of the MlpPolicy both ways are checked
equal. The machine's load average is printed beside the times.

Without --endpoint it runs on the embedded server (docs/design.md §2.1.1):
--embedded in-process (its library in this process, inproc://), process (a
demogym-server child on a loopback port) or both, one after the other, each
ratio against the Evaluate of its own server; default: DEMOGYM_EMBEDDED's.

    /usr/bin/python3 bench/python_eval_bench.py [--rounds 3] [--json] [--endpoint E]
        [--embedded in-process|process|both]
"""
from __future__ import annotations

import argparse
import json
import os
import pathlib
import statistics
import sys
import time
from typing import Any, Callable, Dict, List

import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "clients" / "python"))
os.environ.setdefault("DEMOGYM_SERVER", str(REPO / "build" / "bin" / "demogym-server"))

import demogym  # noqa: E402
from demogym import double_buffer  # noqa: E402
from demogym.benchmark.evaluation import run_protocol  # noqa: E402
from demogym.learning.policies import Scaling  # noqa: E402

ENV_ID = "CartPoleSwingUp-v0"
NAMES = ["x", "x_dot", "theta", "theta_dot"]
OPTIONS = {"sensor_noise_deg": 1.0}
TARGET = 2.5


def mlp() -> demogym.MlpPolicy:
    """A fixed 4-8-1 tansig net on the whole observation (weights seeded)."""
    rng = np.random.default_rng(3)
    sizes = [4, 8, 1]
    n = sum(sizes[i] * (sizes[i - 1] + 1) for i in range(1, len(sizes)))
    return demogym.MlpPolicy(sizes, ["tansig", "purelin"], 0.5 * rng.normal(size=n),
                             Scaling.identity(4), Scaling.identity(1), ENV_ID, NAMES, ["force"])


def numpy_callable(policy: demogym.MlpPolicy) -> Callable[[np.ndarray], np.ndarray]:
    """The net as two matrix products in plain numpy (its identity scalings dropped)."""
    coefs = [W.T.copy() for W, _, _ in policy._layers]
    intercepts = [b.copy() for _, b, _ in policy._layers]

    def act(obs: np.ndarray) -> np.ndarray:
        h = np.tanh(obs @ coefs[0] + intercepts[0])
        return h @ coefs[1] + intercepts[1]
    return act


def one_handle(f: Callable[[], Any]) -> Callable[[], Any]:
    """f with the client-side evaluation in one handle, stepped synchronously
    (the loop before double buffering), for comparison in the same run."""
    def run() -> Any:
        pays, double_buffer.double_buffer_pays = double_buffer.double_buffer_pays, lambda e: False
        try:
            return f()
        finally:
            double_buffer.double_buffer_pays = pays
    return run


def two_halves(f: Callable[[], Any]) -> Callable[[], Any]:
    """f with the client-side evaluation as two double-buffered halves
    wherever it runs, for comparison in the same run."""
    def run() -> Any:
        pays, double_buffer.double_buffer_pays = double_buffer.double_buffer_pays, lambda e: True
        try:
            return f()
        finally:
            double_buffer.double_buffer_pays = pays
    return run


def timed(f: Callable[[], Any], cpu: List[float]) -> tuple:
    """(wall seconds, result); this process's CPU seconds appended to `cpu`."""
    start, start_cpu = time.perf_counter(), time.process_time()
    result = f()
    cpu.append(time.process_time() - start_cpu)
    return time.perf_counter() - start, result


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--endpoint", default=None)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--embedded", choices=["in-process", "process", "both"], default=None)
    args = parser.parse_args()
    from demogym import server
    if args.endpoint is not None:
        report(measure(args.endpoint, args.rounds), args.json)
        return 0
    modes = ["in-process", "process"] if args.embedded == "both" else [args.embedded]
    for mode in modes:
        if mode is not None:
            os.environ["DEMOGYM_EMBEDDED"] = mode
        endpoint = server.acquire()
        try:
            result = measure(endpoint, args.rounds)
            result["server"] = type(server._server).__name__
        finally:
            server.release()
        report(result, args.json)
    return 0


def measure(endpoint: str, rounds: int) -> Dict[str, Any]:
    """The runs of the module's docstring on `endpoint`, --rounds times."""
    policy = mlp().bind(NAMES)
    plain = numpy_callable(policy)
    probe = np.random.default_rng(0).normal(size=(36, 4))
    if not np.allclose(plain(probe), policy(probe), rtol=1e-9, atol=1e-9):
        raise AssertionError("the numpy callable is not the MLP")
    runs: Dict[str, Callable[[], Any]] = {
        "server": lambda: demogym.evaluate_remote(policy, ENV_ID, endpoint=endpoint,
                                                  **OPTIONS),
        "client_callable": lambda: run_protocol(plain, ENV_ID, OPTIONS, "grid36", endpoint),
        "client_callable_one_handle": one_handle(
            lambda: run_protocol(plain, ENV_ID, OPTIONS, "grid36", endpoint)),
        "client_callable_halves": two_halves(
            lambda: run_protocol(plain, ENV_ID, OPTIONS, "grid36", endpoint)),
        "client_mlp": lambda: run_protocol(policy, ENV_ID, OPTIONS, "grid36", endpoint),
        # demogym.evaluate, the general client-side protocol, for comparison
        "evaluate_callable": lambda: demogym.evaluate(plain, ENV_ID, endpoint=endpoint,
                                                      vectorized=True, **OPTIONS)}
    times: Dict[str, List[float]] = {k: [] for k in runs}
    cpu: Dict[str, List[float]] = {k: [] for k in runs}
    results: Dict[str, Any] = {}
    for _ in range(rounds):
        for key, f in runs.items():
            t, results[key] = timed(f, cpu[key])
            times[key].append(t)
    srv, cli = results["server"], results["client_mlp"]
    # one more client-side round with Client.wait timed: the time blocked on a half's
    # Step reply (the server's Step and the round trip not hidden behind the other
    # half's policy, and the reply's decoding) against the rest (the callable, the
    # loop, sending, Reset, Make and Close)
    from demogym.client import Client
    original, in_step = Client.wait, [0.0, 0]

    def timed_wait(self: Any, request_ids: Any) -> Any:
        start = time.perf_counter()
        try:
            return original(self, request_ids)
        finally:
            in_step[0] += time.perf_counter() - start
            in_step[1] += 1
    Client.wait = timed_wait  # type: ignore[method-assign]
    try:
        wall, _ = timed(runs["client_callable"], [])
    finally:
        Client.wait = original  # type: ignore[method-assign]
    split = {"wall": wall, "in_step": in_step[0], "steps": in_step[1],
             "rest": wall - in_step[0]}
    for a, b in zip(cli["per_episode"], srv["per_episode"]):
        for key in ("index", "seed", "initial_state", "success", "terminated", "steps"):
            if a[key] != b[key]:
                raise AssertionError(f"episode {a['index']}: {key} differs client-side")
    median = {k: statistics.median(v) for k, v in times.items()}
    result = {"env_id": ENV_ID, "protocol": "grid36", "rounds": rounds, "endpoint": endpoint,
              "seconds": median, "rounds_seconds": times,
              "client_cpu_seconds": {k: statistics.median(v) for k, v in cpu.items()},
              "client_callable_split": split,
              "ratio_callable": median["client_callable"] / median["server"],
              "ratio_mlp": median["client_mlp"] / median["server"],
              "ratio_callable_one_handle": (median["client_callable_one_handle"] /
                                            median["server"]),
              "ratio_callable_halves": (median["client_callable_halves"] /
                                        median["server"]),
              "default_split": "halves" if double_buffer.double_buffer_pays(endpoint)
              else "one handle",
              "target": f"<={TARGET}", "load_average": list(os.getloadavg()),
              "successes": srv["successes"]}
    return result


def report(result: Dict[str, Any], as_json: bool) -> None:
    """Prints `result`, as JSON or as text."""
    if as_json:
        print(json.dumps(result, indent=2))
    else:
        s, split = result["seconds"], result["client_callable_split"]
        print(f"grid36 on {ENV_ID} at {result['endpoint']} ({result.get('server', 'a server')}; "
              f"median of {result['rounds']} rounds, load average "
              f"{result['load_average'][0]:.2f}):\n"
              f"  server-side Evaluate        {s['server']:.3f} s\n"
              f"  client-side numpy callable  {s['client_callable']:.3f} s  "
              f"({result['ratio_callable']:.2f}x, target <= {TARGET}; "
              f"{result['default_split']})\n"
              f"  client-side MlpPolicy       {s['client_mlp']:.3f} s  "
              f"({result['ratio_mlp']:.2f}x)\n"
              f"  client-side callable, one handle synchronous "
              f"{s['client_callable_one_handle']:.3f} s  "
              f"({result['ratio_callable_one_handle']:.2f}x)\n"
              f"  client-side callable, two double-buffered halves "
              f"{s['client_callable_halves']:.3f} s  "
              f"({result['ratio_callable_halves']:.2f}x)\n"
              f"  demogym.evaluate (callable) {s['evaluate_callable']:.3f} s  "
              f"({s['evaluate_callable'] / s['server']:.2f}x)\n"
              "  this process's CPU s (with an in-process server's): " + ", ".join(
                  f"{k} {v:.3f}" for k, v in result["client_cpu_seconds"].items()) +
              f"\n  client-side callable, timed once more: {split['wall']:.3f} s, of which "
              f"{split['in_step']:.3f} s waiting for {split['steps']} replies ("
              f"{1e6 * split['in_step'] / max(1, split['steps']):.0f} us each), "
              f"{split['rest']:.3f} s the rest")


if __name__ == "__main__":
    sys.exit(main())
