#!/usr/bin/python3
"""Every command block of README.md runs as written (ctest test `readme`).

    run_readme.py BUILD_DIR SOURCE_DIR [--list] [--from LINE] [--only LINE ...]

Copies the checkout (the files git tracks, as they are in the work tree) into
a temporary folder with `build/` a link to BUILD_DIR, so that no
block rebuilds anything, and runs README.md's ```sh and ```python blocks there
in order, each in a fresh session as a user would: an sh block by
`bash -e -o pipefail` (it stops at the first failing command), a python block
by Debian's /usr/bin/python3 with PYTHONPATH=clients/python as the Quickstart
says. What a user has is what the blocks get: a fresh HOME (so `~/venv-demogym`
and the client's cache go there), PATH /usr/bin:/bin:/usr/sbin:/sbin, no
DEMOGYM_* variables. The copy's scripts/setup.sh checks the build instead of
installing packages and building (the tests run after the set-up and the build,
scripts/test.sh); Gymnasium, which is not a Debian package, comes from
../shared/peers when Python has none (as after `pip install gymnasium`).

A block that cannot run here carries `<!-- readme-test: skip: REASON -->` on
the line before it (tests/readme/readme_blocks.py); those are listed with their
reasons. Prints every block's status and wall time; exits 1 when a block
fails, with its output's tail.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import readme_blocks  # noqa: E402

RUNNABLE = {"sh", "python"}
BLOCK_TIMEOUT_S = 1500
PATH = "/usr/bin:/bin:/usr/sbin:/sbin"
SETUP_DONE = """#!/usr/bin/env bash
# tests/readme/run_readme.py: the packages are installed and build/ is built
# (scripts/test.sh ran the real set-up before the tests), so this only checks.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
for binary in demogym demogym-server; do
  [ -x "$root/build/bin/$binary" ] || { echo "setup: $root/build/bin/$binary is not built" >&2; exit 1; }
done
echo "setup: packages installed and build/ built before the tests (tests/readme/run_readme.py)" >&2
"""


def copy_checkout(source: Path, into: Path) -> None:
    """The files git tracks, as they are in the work tree: a fresh clone with
    today's edits, without the outputs of earlier runs (data/, t1.json, ...)."""
    listed = subprocess.run(["git", "-C", str(source), "ls-files", "-z", "--cached"],
                            capture_output=True, check=True).stdout
    for name in sorted(set(listed.decode().split("\0")) - {""}):
        if name == "build" or name.startswith("build/"):
            continue
        origin = source / name
        if not origin.is_file():  # deleted in the work tree
            continue
        target = into / name
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(origin, target)


def gymnasium_path(source: Path) -> str | None:
    """The peers' Gymnasium when /usr/bin/python3 has none, else None."""
    has = subprocess.run(["/usr/bin/python3", "-c", "import gymnasium"],
                         capture_output=True).returncode == 0
    if has:
        return None
    for parent in (source.parent, source.parent.parent):
        peers = parent / "shared" / "peers" / "gymnasium-1.4.0"
        if peers.is_dir():
            return str(peers)
    return None


def environment(home: Path) -> dict[str, str]:
    """A user's environment: the locale and the terminal kept, nothing of ours."""
    keep = {k: v for k, v in os.environ.items()
            if k in {"LANG", "LC_ALL", "TERM", "TZ", "USER", "LOGNAME", "TMPDIR"}}
    return dict(keep, HOME=str(home), PATH=PATH, USER=os.environ.get("USER", "root"))


def run_block(block: readme_blocks.Block, index: int, repo: Path, env: dict[str, str],
              gymnasium: str | None, logs: Path) -> tuple[str, float, str]:
    """Runs one block in `repo`: (status, seconds, output)."""
    script = logs / f"block-{index:02d}-line-{block.line}.{block.language}"
    script.write_text(block.text)
    block_env = dict(env)
    if block.language == "python":
        paths = [str(repo / "clients/python")] + ([gymnasium] if gymnasium else [])
        block_env["PYTHONPATH"] = os.pathsep.join(paths)
        if "gymnasium" in block.text and gymnasium is None and subprocess.run(
                ["/usr/bin/python3", "-c", "import gymnasium"], capture_output=True).returncode:
            return "skipped (no gymnasium here)", 0.0, ""
        command = ["/usr/bin/python3", str(script)]
    else:
        command = ["/usr/bin/bash", "-e", "-o", "pipefail", str(script)]
    started = time.monotonic()
    with (logs / f"{script.name}.log").open("w+") as log:
        process = subprocess.Popen(command, cwd=repo, env=block_env, stdout=log,
                                   stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                   start_new_session=True)
        try:
            code = process.wait(timeout=BLOCK_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            code = None
        finally:
            # the block's own processes (an embedded server it left behind)
            try:
                os.killpg(process.pid, 9)
            except ProcessLookupError:
                pass
            process.wait()
        log.seek(0)
        output = log.read()
    seconds = time.monotonic() - started
    if code is None:
        return f"FAILED (no end within {BLOCK_TIMEOUT_S} s)", seconds, output
    return ("ok" if code == 0 else f"FAILED (exit {code})"), seconds, output


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("build", type=Path)
    parser.add_argument("source", type=Path)
    parser.add_argument("--list", action="store_true", help="list the blocks, run none")
    parser.add_argument("--only", type=int, nargs="+", default=[],
                        help="run only the blocks opening on these README lines")
    parser.add_argument("--keep", action="store_true", help="keep the temporary copy")
    args = parser.parse_args()
    source, build = args.source.resolve(), args.build.resolve()
    blocks = [b for b in readme_blocks.parse((source / "README.md").read_text())
              if b.language in RUNNABLE]
    if not blocks:
        print("FAILED: README.md has no sh or python block")
        return 1
    for index, block in enumerate(blocks, 1):
        if block.skip_reason:
            print(f"skip {index:2d} README.md:{block.line} ({block.heading}): {block.skip_reason}")
    if args.list:
        for index, block in enumerate(blocks, 1):
            print(f"{index:2d} README.md:{block.line} {block.language} ({block.heading})")
        return 0

    temp = Path(tempfile.mkdtemp(prefix="demogym-readme-"))
    repo, home, logs = temp / "demogym", temp / "home", temp / "logs"
    for folder in (repo, home, logs):
        folder.mkdir()
    copy_checkout(source, repo)
    (repo / "build").symlink_to(build)
    (repo / "scripts/setup.sh").write_text(SETUP_DONE)
    env, gymnasium = environment(home), gymnasium_path(source)
    print(f"copy of the checkout: {repo} (build/ -> {build}); HOME={home}; PATH={PATH}"
          + (f"; Gymnasium from {gymnasium}" if gymnasium else ""), flush=True)

    results = []
    for index, block in enumerate(blocks, 1):
        if args.only and block.line not in args.only:
            continue
        if block.skip_reason:
            results.append((index, block, "skipped", 0.0))
            continue
        print(f"-- block {index} README.md:{block.line} {block.language} ({block.heading})",
              flush=True)
        status, seconds, output = run_block(block, index, repo, env, gymnasium, logs)
        results.append((index, block, status, seconds))
        print(f"   {status} in {seconds:.1f} s", flush=True)
        if status.startswith("FAILED"):
            tail = output.splitlines()[-30:]
            print("   " + "\n   ".join(["its commands:"] + block.text.splitlines()
                                      + ["the end of its output:"] + tail), flush=True)

    print("\nblock  README line  language  status  seconds  section")
    for index, block, status, seconds in results:
        print(f"{index:5d}  {block.line:11d}  {block.language:8s}  {status}  {seconds:7.1f}  "
              f"{block.heading}")
    failed = [r for r in results if r[2].startswith("FAILED")]
    ran = [r for r in results if r[2] == "ok" or r[2].startswith("FAILED")]
    print(f"{len(ran)} blocks ran in {sum(r[3] for r in results):.1f} s, {len(failed)} failed, "
          f"{len(results) - len(ran)} skipped")
    if args.keep or failed:
        print(f"the copy and each block's log: {temp}")
    else:
        shutil.rmtree(temp, ignore_errors=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
