#!/usr/bin/python3
"""Peak resident memory of `demogym collect` for 100 and 1,000 episodes
(docs/design.md §6.5): collect streams episodes into the HDF5 file, so the
peak should not grow with the dataset (target: the 1,000-episode peak
within 10 % of the 100-episode one).

Runs build/bin/demogym collect (its embedded server in the same process)
under /usr/bin/time-free accounting: the child's peak RSS is
resource.getrusage(RUSAGE_CHILDREN).ru_maxrss after it exits, one child per
size (each measurement in a fresh Python process, so the maximum is that
child's alone).

    /usr/bin/python3 bench/collect_rss.py [--episodes 100,1000] [--duration 50]
"""
from __future__ import annotations

import argparse
import pathlib
import resource
import shutil
import subprocess
import sys
import tempfile
from typing import List

ROOT = pathlib.Path(__file__).resolve().parent.parent


def peak_rss_bytes(command: List[str]) -> int:
    """Peak RSS [bytes] of `command` run alone in a child Python process."""
    probe = (
        "import resource, subprocess, sys\n"
        "subprocess.run(sys.argv[1:], check=True, stdout=subprocess.DEVNULL,"
        " stderr=subprocess.DEVNULL)\n"
        "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024)\n"
    )
    out = subprocess.run([sys.executable, "-c", probe, *command], check=True,
                         capture_output=True, text=True)
    return int(out.stdout.strip())


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bin", default=str(ROOT / "build" / "bin" / "demogym"))
    parser.add_argument("--episodes", default="100,1000")
    parser.add_argument("--duration", type=float, default=50.0)
    parser.add_argument("--env", default="CartPoleSwingUp-v0")
    parser.add_argument("--teacher", default="bangbang-pd")
    args = parser.parse_args()
    sizes = [int(n) for n in args.episodes.split(",")]
    work = pathlib.Path(tempfile.mkdtemp(prefix="demogym_collect_rss_"))
    try:
        peaks = []
        for n in sizes:
            out = work / f"d{n}"
            peak = peak_rss_bytes([args.bin, "collect", args.env, "--teacher", args.teacher,
                                   "--episodes", str(n), "--duration", str(args.duration),
                                   "--init", "random", "--out", str(out)])
            size = (out / "data" / "main_data.hdf5").stat().st_size
            peaks.append(peak)
            print(f"collect {n:5d} x {args.duration:g} s: peak RSS {peak / 2**20:7.1f} MB "
                  f"(dataset {size / 2**20:.1f} MB)")
            shutil.rmtree(out)
        ratio = peaks[-1] / peaks[0]
        verdict = "ok" if ratio <= 1.10 else "over"
        print(f"peak ratio {sizes[-1]}/{sizes[0]} episodes: {ratio:.3f} "
              f"(target <= 1.10: {verdict})")
        return 0 if ratio <= 1.10 else 1
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
