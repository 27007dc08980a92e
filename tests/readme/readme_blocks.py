"""The fenced blocks of README.md and the markers before them.

A block is a fenced code block (```LANG ... ```). An HTML comment on the
line just before its opening fence (blank lines between allowed) marks it:

    <!-- readme-test: skip: REASON -->      tests/readme/run_readme.py does not run it
    <!-- packaging-test: WHAT -->           tests/packaging/package_check.py builds it

Used by tests/readme/run_readme.py (every sh and python block runs) and by
tests/packaging/package_check.py (the C++ program and its build lines).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

FENCE = re.compile(r"^```\s*([A-Za-z0-9_+-]*)\s*$")
MARKER = re.compile(r"^<!--\s*([a-z-]+):\s*(.*?)\s*-->\s*$")


@dataclass(frozen=True)
class Block:
    language: str  # "" for a fence without one
    text: str  # the lines between the fences, each ending in "\n"
    line: int  # 1-based line of the opening fence
    marker: str | None = None  # "readme-test", "packaging-test" or None
    directive: str = ""  # what follows "marker:"
    heading: str = ""  # the section ("## ..." / "### ...") it is in

    @property
    def skip_reason(self) -> str | None:
        """REASON of a `readme-test: skip: REASON` marker, else None."""
        if self.marker == "readme-test" and self.directive.startswith("skip:"):
            return self.directive[len("skip:"):].strip()
        return None


def parse(text: str) -> list[Block]:
    """Every fenced block of `text`, in order. ValueError for a fence left
    open or a readme-test marker that is not `skip: REASON` (a typo would
    silently run, or skip, a block)."""
    blocks: list[Block] = []
    lines = text.splitlines(keepends=True)
    heading = ""
    marker: tuple[str, str] | None = None
    i = 0
    while i < len(lines):
        line = lines[i].rstrip("\n")
        fence = FENCE.match(line)
        found = MARKER.match(line)
        if line.startswith("#"):
            heading, marker = line.lstrip("#").strip(), None
        elif found:
            marker = (found.group(1), found.group(2))
            if marker[0] == "readme-test" and not re.match(r"skip:\s*\S", marker[1]):
                raise ValueError(f"README.md:{i + 1}: a readme-test marker must read "
                                 f"'<!-- readme-test: skip: REASON -->', not {line!r}")
        elif fence:
            end = next((j for j in range(i + 1, len(lines)) if lines[j].rstrip("\n") == "```"),
                       None)
            if end is None:
                raise ValueError(f"README.md:{i + 1}: the block opened here is never closed")
            blocks.append(Block(language=fence.group(1), text="".join(lines[i + 1:end]),
                                line=i + 1, marker=marker[0] if marker else None,
                                directive=marker[1] if marker else "", heading=heading))
            marker = None
            i = end
        elif line.strip():
            marker = None  # a marker applies to the very next block only
        i += 1
    return blocks


def marked(blocks: list[Block], marker: str, after: int = 0) -> list[Block]:
    """The blocks carrying `marker`, from line `after` on."""
    return [b for b in blocks if b.marker == marker and b.line > after]
