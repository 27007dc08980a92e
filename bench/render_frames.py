#!/usr/bin/python3
"""Drawing time per frame of demogym.render (docs/design.md, rendering).

For each drawn env id: draws `--frames` 600x400 RGB frames from states along
a made-up trajectory (no server: the drawers take the state array) and
prints the mean wall time and its 95th percentile, and the mean CPU time of
the process (what the drawing costs, whatever else the machine runs), in ms
per frame. The budget is 5 ms.

    /usr/bin/python3 bench/render_frames.py [--frames 500]
"""
from __future__ import annotations

import argparse
import pathlib
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "clients" / "python"))
from demogym import render  # noqa: E402

STATE_DIMS = {"MuscleArmReach-v0": 5}  # the rest have 4


def states(env_id: str, n: int) -> np.ndarray:
    """n states swinging every component through its range."""
    t = np.linspace(0.0, 2 * np.pi, n)[:, None]
    dim = STATE_DIMS.get(env_id, 4)
    return np.sin(t * np.arange(1, dim + 1)) * np.array([2.0, 1.0, 3.0, 2.0, 0.8])[:dim]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--frames", type=int, default=500)
    args = parser.parse_args()
    print(f"{'env':<24} {'wall ms':>8} {'p95 ms':>7} {'cpu ms':>7}  "
          f"({args.frames} frames, 600x400)")
    for env_id in render.DRAWERS:
        xs = states(env_id, args.frames)
        render.draw(env_id, xs[0])  # warm up (fonts, imports)
        times = np.empty(len(xs))
        cpu0 = time.process_time()
        for i, x in enumerate(xs):
            t0 = time.perf_counter()
            render.draw(env_id, x)
            times[i] = time.perf_counter() - t0
        cpu = (time.process_time() - cpu0) / len(xs)
        print(f"{env_id:<24} {1e3 * times.mean():8.2f} {1e3 * np.percentile(times, 95):7.2f} "
              f"{1e3 * cpu:7.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
