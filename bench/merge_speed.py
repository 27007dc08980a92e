#!/usr/bin/python3
"""`demogym merge` speed in MB/s (docs/design.md §6.5; target >= 200 MB/s).

Collects one job as N shards (`demogym collect --shard I/N`), merges them
with `demogym merge --json` and reports the merged main_data.hdf5 bytes over
merge's own seconds (reading the shards, writing and fsyncing the merge),
plus whether the merge equals the unsharded collect byte for byte when
--check is given.

    /usr/bin/python3 bench/merge_speed.py [--episodes 200] [--shards 4]
        [--duration 50] [--check]
"""
from __future__ import annotations

import argparse
import json
import pathlib
import shutil
import subprocess
import sys
import tempfile
from typing import List

ROOT = pathlib.Path(__file__).resolve().parent.parent


def run(command: List[str]) -> str:
    """stdout of `command`; stderr (progress) dropped."""
    return subprocess.run(command, check=True, capture_output=True, text=True).stdout


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bin", default=str(ROOT / "build" / "bin" / "demogym"))
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--shards", type=int, default=4)
    parser.add_argument("--duration", type=float, default=50.0)
    parser.add_argument("--check", action="store_true",
                        help="also collect unsharded and compare the bytes")
    args = parser.parse_args()
    job = [args.bin, "collect", "CartPoleSwingUp-v0", "--teacher", "bangbang-pd",
           "--episodes", str(args.episodes), "--duration", str(args.duration),
           "--init", "random", "--sensor-noise-deg", "1", "--actuator-noise-power", "0.1"]
    work = pathlib.Path(tempfile.mkdtemp(prefix="demogym_merge_speed_"))
    try:
        shards = [str(work / f"shard{i}") for i in range(args.shards)]
        for i, out in enumerate(shards):
            run(job + ["--shard", f"{i}/{args.shards}", "--out", out])
        result = json.loads(run([args.bin, "merge", "--json", "--out", str(work / "merged"),
                                 *shards]))
        mb = result["bytes"] / 1e6
        speed = mb / result["seconds"]
        print(f"merge of {args.shards} shards, {result['episodes']} episodes: {mb:.1f} MB in "
              f"{result['seconds']:.3f} s = {speed:.0f} MB/s (target >= 200)")
        if args.check:
            run(job + ["--out", str(work / "whole")])
            same = ((work / "whole/data/main_data.hdf5").read_bytes() ==
                    (work / "merged/data/main_data.hdf5").read_bytes())
            print(f"merged main_data.hdf5 equals the unsharded collect: {same}")
            if not same:
                return 1
        return 0 if speed >= 200 else 1
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
