"""The Python client's speed as ratios measured in one run (docs/design.md §10):

- make_vec(16) and make_vec(256) env-steps/s ÷ the C++ client on the same
  handle shape (`demogym bench --only client_step --json`, run between our
  rounds against the same server);
- make_vec(256) ÷ Gymnasium's SyncVectorEnv(256) of CartPole-v1 (and 16 for
  reference), when Gymnasium is importable (else the peers' copy
  <root>/shared/peers/gymnasium-1.4.0 beside the checkout);
- the single-env Step round trip, Python ÷ the C++ client.

    /usr/bin/python3 bench/python_bench.py [--json] [--quick] [--endpoint E] [--demogym PATH]

Without --endpoint an embedded demogym-server runs for the benchmark. `demogym
bench --only python` runs this script with its own binary and server.
"""
from __future__ import annotations

import argparse
import json
import os
import pathlib
import statistics
import subprocess
import sys
import time
from typing import Any, Callable, Dict, List, Optional

import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "clients" / "python"))
ENV_ID = "CartPoleSwingUp-v0"
TARGETS = {"vec256_vs_cpp": ">=0.85", "vec256_vs_gymnasium": ">=1.0", "vec16_vs_cpp": ">=0.6",
           "single_vs_cpp": "<=1.25"}


def progress(line: str) -> None:
    print("python_bench: " + line, file=sys.stderr, flush=True)


def import_gymnasium() -> Optional[Any]:
    """Gymnasium, installed or the peers' unchanged copy; None without either."""
    try:
        import gymnasium
        return gymnasium
    except ImportError:
        pass
    name = pathlib.Path("shared") / "peers" / "gymnasium-1.4.0"
    for root in REPO.parents:
        if (root / name / "gymnasium").is_dir():
            sys.path.insert(0, str(root / name))
            try:
                import gymnasium
                return gymnasium
            except ImportError:
                return None
    return None


def timed_rate(step: Callable[[], None], num_envs: int, seconds: float) -> float:
    """Env-steps/s of `step` (num_envs env-steps a call) over about `seconds`."""
    for _ in range(5):
        step()
    start = time.perf_counter()
    calls = 0
    while time.perf_counter() - start < seconds:
        step()
        calls += 1
    return calls * num_envs / (time.perf_counter() - start)


def demogym_rate(endpoint: str, num_envs: int, seconds: float) -> float:
    import demogym
    with demogym.make_vec(ENV_ID, num_envs, endpoint=endpoint) as envs:
        envs.reset(seed=0)
        box = envs.single_action_space
        actions = np.random.default_rng(12345).uniform(box.low, box.high, size=(num_envs, 1))
        return timed_rate(lambda: envs.step(actions), num_envs, seconds)


def demogym_single_us(endpoint: str, count: int) -> float:
    """Median single-env Step round trip (an ended episode is reset, untimed)."""
    import demogym
    with demogym.make(ENV_ID, endpoint=endpoint) as env:
        env.reset(seed=0)
        action = np.zeros(1)
        samples: List[float] = []
        for i in range(count + 200):
            start = time.perf_counter()
            _, _, terminated, truncated, _ = env.step(action)
            if i >= 200:
                samples.append(time.perf_counter() - start)
            if terminated or truncated:
                env.reset()
    return 1e6 * statistics.median(samples)


def gymnasium_rate(gymnasium: Any, num_envs: int, seconds: float) -> float:
    from gymnasium.vector import SyncVectorEnv
    envs = SyncVectorEnv([lambda: gymnasium.make("CartPole-v1") for _ in range(num_envs)])
    try:
        envs.reset(seed=0)
        actions = np.random.default_rng(12345).integers(0, 2, size=num_envs)
        return timed_rate(lambda: envs.step(actions), num_envs, seconds)
    finally:
        envs.close()


def cpp_client(cli: str, endpoint: str, quick: bool) -> Dict[str, float]:
    """One `demogym bench --only client_step --json` against `endpoint`."""
    command = [cli, "bench", "--only", "client_step", "--json", "--endpoint", endpoint]
    result = subprocess.run(command + (["--quick"] if quick else []), capture_output=True,
                            text=True, timeout=300)
    if result.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed: {result.stderr.strip()}")
    return json.loads(result.stdout)["client_step"]


def run(endpoint: str, cli: str, quick: bool, rounds: int) -> Dict[str, Any]:
    from google.protobuf.internal import api_implementation
    gymnasium = import_gymnasium()
    seconds = 0.3 if quick else 1.0
    samples: Dict[str, List[float]] = {}

    def add(key: str, value: float) -> None:
        samples.setdefault(key, []).append(value)

    # alternate Python, Gymnasium and C++ rounds so that load drift hits all alike
    for r in range(rounds):
        progress(f"round {r + 1}/{rounds}")
        add("python_vec16_steps_per_s", demogym_rate(endpoint, 16, seconds))
        add("python_vec256_steps_per_s", demogym_rate(endpoint, 256, seconds))
        add("python_single_step_us", demogym_single_us(endpoint, 500 if quick else 2000))
        if gymnasium is not None:
            add("gymnasium_vec16_steps_per_s", gymnasium_rate(gymnasium, 16, seconds))
            add("gymnasium_vec256_steps_per_s", gymnasium_rate(gymnasium, 256, seconds))
        cpp = cpp_client(cli, endpoint, quick)
        add("cpp_vec16_steps_per_s", cpp["vec16_steps_per_s"])
        add("cpp_vec256_steps_per_s", cpp["vec256_steps_per_s"])
        add("cpp_single_step_us", cpp["single_step_us"])
    out: Dict[str, Any] = {k: statistics.median(v) for k, v in samples.items()}
    ratios = {"vec16_vs_cpp": out["python_vec16_steps_per_s"] / out["cpp_vec16_steps_per_s"],
              "vec256_vs_cpp": out["python_vec256_steps_per_s"] / out["cpp_vec256_steps_per_s"],
              "single_vs_cpp": out["python_single_step_us"] / out["cpp_single_step_us"]}
    if gymnasium is not None:
        for n in (16, 256):
            ratios[f"vec{n}_vs_gymnasium"] = (out[f"python_vec{n}_steps_per_s"] /
                                            out[f"gymnasium_vec{n}_steps_per_s"])
    out.update({"ratios": ratios, "targets": TARGETS, "rounds": rounds, "env_id": ENV_ID,
                "gymnasium": getattr(gymnasium, "__version__", None),
                "protobuf_implementation": api_implementation.Type()})
    summary = [
        f"python: make_vec(16) {out['python_vec16_steps_per_s']:.0f} env-steps/s, C++ client "
        f"{out['cpp_vec16_steps_per_s']:.0f}, ratio {ratios['vec16_vs_cpp']:.2f} (target >= 0.6)",
        f"python: make_vec(256) {out['python_vec256_steps_per_s']:.0f} env-steps/s, C++ client "
        f"{out['cpp_vec256_steps_per_s']:.0f}, ratio {ratios['vec256_vs_cpp']:.2f} "
        "(target >= 0.85)",
        f"python: single step {out['python_single_step_us']:.1f} us, C++ client "
        f"{out['cpp_single_step_us']:.1f} us, ratio {ratios['single_vs_cpp']:.2f} "
        "(target <= 1.25)"]
    if gymnasium is not None:
        summary.append(
            f"python: make_vec(256) / Gymnasium SyncVectorEnv(256) of CartPole-v1 "
            f"{out['gymnasium_vec256_steps_per_s']:.0f} env-steps/s: ratio "
            f"{ratios['vec256_vs_gymnasium']:.2f} (target >= 1.0); 16 envs: "
            f"{ratios['vec16_vs_gymnasium']:.2f}")
    else:
        summary.append("python: Gymnasium not importable; no SyncVectorEnv baseline")
    out["summary"] = summary
    return out


def main(argv: Optional[List[str]] = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--quick", action="store_true", help="a shorter, noisier run")
    parser.add_argument("--endpoint", help="a running demogym-server (default: embedded)")
    parser.add_argument("--demogym", help="the demogym CLI (default: $DEMOGYM_CLI, else "
                        "build/bin/demogym)")
    parser.add_argument("--rounds", type=int, help="rounds (default 3, 1 with --quick)")
    args = parser.parse_args(argv)
    cli = args.demogym or os.environ.get("DEMOGYM_CLI") or str(REPO / "build" / "bin" / "demogym")
    rounds = args.rounds or (1 if args.quick else 3)
    server = None
    endpoint = args.endpoint
    if endpoint is None:
        os.environ.setdefault("DEMOGYM_SERVER", str(pathlib.Path(cli).parent / "demogym-server"))
        from demogym.server import EmbeddedServer, server_binary
        server = EmbeddedServer(server_binary())
        endpoint = server.endpoint
    try:
        out = run(endpoint, cli, args.quick, rounds)
    finally:
        if server is not None:
            server.stop()
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        print("\n".join(out["summary"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
