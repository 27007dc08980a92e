"""The Python client's speed as ratios measured in one run (docs/design.md §10):

- make_vec(16) and make_vec(256) env-steps/s ÷ the C++ client on the same
  handle shape (`demogym bench --only client_step --json`, run between our
  rounds against the same server);
- make_vec(256) ÷ Gymnasium's SyncVectorEnv(256) of CartPole-v1 (and 16 for
  reference), when Gymnasium is importable (else the peers' copy
  <root>/shared/peers/gymnasium-1.4.0 beside the checkout);
- the single-env Step round trip, Python ÷ the C++ client;
- asynchronous halves (docs/design.md §3.8): the Python loop `actions =
  policy(obs); step` with a fixed 200 µs of policy compute per half-step on
  make_vec(256) as two halves of 128 double-buffered (demogym.double_buffer)
  ÷ the same loop synchronous (the policy on all 256: 400 µs); the same
  loop on make_vec(16) as two halves ÷ Gymnasium's AsyncVectorEnv(16) over
  gymnasium.make("demogym/CartPoleSwingUp-v0") envs; make_vec(16) stepped
  as two halves with fixed actions ÷ Gymnasium's SyncVectorEnv(16) of
  CartPole-v1.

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
           "single_vs_cpp": "<=1.25", "loop256_async_vs_sync": ">=1.3",
           "loop16_async_vs_sync": ">=1.3", "vec16_halves_vs_gymnasium": ">=0.8"}
POLICY_S = 200e-6  # the fixed policy compute per half-step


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


def spin(seconds: float) -> None:
    """Holds the CPU for `seconds`, as a policy's forward pass would."""
    end = time.perf_counter() + seconds
    while time.perf_counter() < end:
        pass


def computing_policy(compute_s: float) -> Callable[[np.ndarray], np.ndarray]:
    """Zero actions after `compute_s` of compute (0: none)."""
    def policy(obs: np.ndarray) -> np.ndarray:
        if compute_s:
            spin(compute_s)
        return np.zeros((obs.shape[0], 1))
    return policy


def halves_rate(endpoint: str, num_envs: int, compute_s: float, seconds: float) -> float:
    """Env-steps/s of make_vec(num_envs) as two double-buffered halves, the
    policy spending `compute_s` per half-step."""
    import demogym
    from demogym.double_buffer import DoubleBuffer
    with demogym.make_vec(ENV_ID, num_envs, endpoint=endpoint, batch_size=num_envs // 2) as envs:
        obs, _ = envs.reset(seed=0)
        loop = DoubleBuffer(envs, computing_policy(compute_s))
        count, start = -num_envs, 0.0  # from the second full step on
        for half in loop.run(obs):
            count += len(half.env_ids)
            if count == 0:
                start = time.perf_counter()
            elif count > 0 and time.perf_counter() - start > seconds:
                loop.stop(half.env_ids)
        return count / (time.perf_counter() - start)


def loop_rate(envs: Any, num_envs: int, compute_s: float, seconds: float) -> float:
    """Env-steps/s of the synchronous loop obs = step(policy(obs)) (the
    policy spending `compute_s` on all envs), by step or, for an
    AsyncVectorEnv, step_async / step_wait."""
    policy = computing_policy(compute_s)
    obs, _ = envs.reset(seed=0)
    box = [obs]

    def step() -> None:
        box[0] = envs.step(policy(box[0]))[0]
    return timed_rate(step, num_envs, seconds)


def gymnasium_async_rate(gymnasium: Any, endpoint: str, num_envs: int, compute_s: float,
                         seconds: float) -> float:
    """Gymnasium's AsyncVectorEnv over gymnasium.make's demogym envs, the loop
    with the policy spending `compute_s` on all envs."""
    import demogym
    from gymnasium.vector import AsyncVectorEnv
    demogym.register_envs()  # demogym/<EnvId>, also if demogym was imported before Gymnasium
    envs = AsyncVectorEnv([lambda: gymnasium.make("demogym/" + ENV_ID, endpoint=endpoint)
                           for _ in range(num_envs)])
    try:
        return loop_rate(envs, num_envs, compute_s, seconds)
    finally:
        envs.close()


def demogym_loop_rate(endpoint: str, num_envs: int, compute_s: float, seconds: float) -> float:
    import demogym
    with demogym.make_vec(ENV_ID, num_envs, endpoint=endpoint) as envs:
        return loop_rate(envs, num_envs, compute_s, seconds)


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
        add("python_loop256_sync_steps_per_s",
            demogym_loop_rate(endpoint, 256, 2 * POLICY_S, seconds))
        add("python_loop256_async_steps_per_s", halves_rate(endpoint, 256, POLICY_S, seconds))
        add("python_loop16_sync_steps_per_s",
            demogym_loop_rate(endpoint, 16, 2 * POLICY_S, seconds))
        add("python_loop16_async_steps_per_s", halves_rate(endpoint, 16, POLICY_S, seconds))
        add("python_vec16_halves_steps_per_s", halves_rate(endpoint, 16, 0.0, seconds))
        if gymnasium is not None:
            add("gymnasium_vec16_steps_per_s", gymnasium_rate(gymnasium, 16, seconds))
            add("gymnasium_vec256_steps_per_s", gymnasium_rate(gymnasium, 256, seconds))
            add("gymnasium_async16_loop_steps_per_s",
                gymnasium_async_rate(gymnasium, endpoint, 16, 2 * POLICY_S, seconds))
        cpp = cpp_client(cli, endpoint, quick)
        add("cpp_vec16_steps_per_s", cpp["vec16_steps_per_s"])
        add("cpp_vec256_steps_per_s", cpp["vec256_steps_per_s"])
        add("cpp_single_step_us", cpp["single_step_us"])
    out: Dict[str, Any] = {k: statistics.median(v) for k, v in samples.items()}
    ratios = {"vec16_vs_cpp": out["python_vec16_steps_per_s"] / out["cpp_vec16_steps_per_s"],
              "vec256_vs_cpp": out["python_vec256_steps_per_s"] / out["cpp_vec256_steps_per_s"],
              "single_vs_cpp": out["python_single_step_us"] / out["cpp_single_step_us"],
              "loop256_async_vs_sync": (out["python_loop256_async_steps_per_s"] /
                                        out["python_loop256_sync_steps_per_s"]),
              "loop16_async_vs_sync": (out["python_loop16_async_steps_per_s"] /
                                       out["python_loop16_sync_steps_per_s"])}
    if gymnasium is not None:
        for n in (16, 256):
            ratios[f"vec{n}_vs_gymnasium"] = (out[f"python_vec{n}_steps_per_s"] /
                                            out[f"gymnasium_vec{n}_steps_per_s"])
        ratios["vec16_halves_vs_gymnasium"] = (out["python_vec16_halves_steps_per_s"] /
                                               out["gymnasium_vec16_steps_per_s"])
        ratios["loop16_async_vs_gymnasium_async"] = (out["python_loop16_async_steps_per_s"] /
                                                     out["gymnasium_async16_loop_steps_per_s"])
    out.update({"ratios": ratios, "targets": TARGETS, "rounds": rounds, "env_id": ENV_ID,
                "load_average": list(os.getloadavg()),
                "gymnasium": getattr(gymnasium, "__version__", None),
                "protobuf_implementation": api_implementation.Type()})
    summary = [
        f"python: load average {out['load_average'][0]:.2f} at the end of the run",
        f"python: make_vec(16) {out['python_vec16_steps_per_s']:.0f} env-steps/s, C++ client "
        f"{out['cpp_vec16_steps_per_s']:.0f}, ratio {ratios['vec16_vs_cpp']:.2f} (target >= 0.6)",
        f"python: make_vec(256) {out['python_vec256_steps_per_s']:.0f} env-steps/s, C++ client "
        f"{out['cpp_vec256_steps_per_s']:.0f}, ratio {ratios['vec256_vs_cpp']:.2f} "
        "(target >= 0.85)",
        f"python: single step {out['python_single_step_us']:.1f} us, C++ client "
        f"{out['cpp_single_step_us']:.1f} us, ratio {ratios['single_vs_cpp']:.2f} "
        "(target <= 1.25)",
        f"python: the loop with {1e6 * POLICY_S:.0f} us of policy per half-step, make_vec(256) "
        f"as 2 x 128 async halves {out['python_loop256_async_steps_per_s']:.0f} env-steps/s, "
        f"synchronous {out['python_loop256_sync_steps_per_s']:.0f}: ratio "
        f"{ratios['loop256_async_vs_sync']:.2f} (target >= 1.3); make_vec(16) as two halves "
        f"{out['python_loop16_async_steps_per_s']:.0f}, synchronous "
        f"{out['python_loop16_sync_steps_per_s']:.0f}: ratio {ratios['loop16_async_vs_sync']:.2f}"
        " (target >= 1.3, as the C++ client's 16 envs)"]
    if gymnasium is not None:
        summary.append(
            f"python: make_vec(256) / Gymnasium SyncVectorEnv(256) of CartPole-v1 "
            f"{out['gymnasium_vec256_steps_per_s']:.0f} env-steps/s: ratio "
            f"{ratios['vec256_vs_gymnasium']:.2f} (target >= 1.0); 16 envs: "
            f"{ratios['vec16_vs_gymnasium']:.2f}")
        summary.append(
            f"python: make_vec(16) as two async halves {out['python_vec16_halves_steps_per_s']:.0f}"
            f" env-steps/s / Gymnasium SyncVectorEnv(16) of CartPole-v1: ratio "
            f"{ratios['vec16_halves_vs_gymnasium']:.2f} (target >= 0.8)")
        summary.append(
            f"python: the loop with {1e6 * POLICY_S:.0f} us of policy per half-step, make_vec(16) "
            f"as two async halves {out['python_loop16_async_steps_per_s']:.0f} env-steps/s, "
            f"Gymnasium AsyncVectorEnv(16) of gymnasium.make(demogym/{ENV_ID}) "
            f"{out['gymnasium_async16_loop_steps_per_s']:.0f}: ratio "
            f"{ratios['loop16_async_vs_gymnasium_async']:.2f}")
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
    import_gymnasium()  # before demogym's import, so that its envs are Gymnasium's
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
