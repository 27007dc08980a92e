#!/usr/bin/env python3
"""The floors of docs/design.md §1, checked on the source tree.

A floor includes only the floors below it: this reads every `#include "..."`
of the C++ sources (tests aside: a test may reach any floor) and exits 1 on
one that runs upward, naming the file, the line and the include. The build
runs it (target demogym_layering), so such an include fails the build;
tests/layout/test_layering.py tests it.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# Folder -> the folders its files may include (itself included).
FLOORS: dict[str, set[str]] = {
    "core": {"core"},
    "envs": {"core", "envs"},
    "teachers": {"core", "envs", "teachers"},
    # learners/policy_controller.h runs a Policy as the teachers' Controller
    "learners": {"core", "envs", "teachers", "learners"},
    # the protocol alone: the schema, its code and message <-> type conversions
    # (env types of envs/common/env.h, the learners' Policy)
    "proto": {"core", "envs", "learners", "proto"},
    "server": {"core", "envs", "teachers", "learners", "proto", "server"},
    "clients/cpp": {"core", "envs", "teachers", "learners", "proto", "clients/cpp"},
    "experiments": {"core", "envs", "teachers", "learners", "proto", "clients/cpp", "experiments"},
    "bench": {"core", "envs", "teachers", "learners", "proto", "server", "clients/cpp", "bench"},
    "cli": {"core", "envs", "teachers", "learners", "proto", "server", "clients/cpp",
            "experiments", "bench", "cli"},
}
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"')



def floor_of(relative: str) -> str | None:
    """The floor a repository path belongs to (the longest matching folder)."""
    for folder in sorted(FLOORS, key=len, reverse=True):
        if relative == folder or relative.startswith(folder + "/"):
            return folder
    return None


def sources(root: Path = ROOT) -> list[Path]:
    return sorted(p for p in root.rglob("*")
                  if p.suffix in {".h", ".cc", ".py"} and p.is_file()
                  and not any(part.startswith("build") or part.startswith(".")
                              for part in p.relative_to(root).parts))


def upward_includes(root: Path = ROOT) -> list[str]:
    found = []
    for path in sources(root):
        if path.suffix == ".py":
            continue
        relative = path.relative_to(root).as_posix()
        floor = floor_of(relative)
        if floor is None:
            continue
        for number, line in enumerate(path.read_text().splitlines(), start=1):
            match = INCLUDE.match(line)
            if not match:
                continue
            target = floor_of(match.group(1))
            if target is not None and target not in FLOORS[floor]:
                found.append(f"{relative}:{number} includes {match.group(1)} "
                             f"({floor} may include only {sorted(FLOORS[floor])})")
    return found


def main() -> int:
    found = upward_includes()
    for line in found:
        print(f"layering: {line}", file=sys.stderr)
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
