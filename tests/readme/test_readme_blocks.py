"""The README block reader (tests/readme/readme_blocks.py) and README.md's
markers: what tests/readme/run_readme.py runs and skips, and the C++ program
tests/packaging builds."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "readme"))
import readme_blocks  # noqa: E402

SAMPLE = """# Title
```sh
echo one
```
<!-- readme-test: skip: needs a cluster -->

```python
print("two")
```

<!-- packaging-test: the program -->
text between: the marker no longer applies
```sh
echo three
```
"""


def test_blocks_their_lines_and_markers() -> None:
    blocks = readme_blocks.parse(SAMPLE)
    assert [(b.language, b.line, b.text) for b in blocks] == [
        ("sh", 2, "echo one\n"), ("python", 7, 'print("two")\n'), ("sh", 13, "echo three\n")]
    assert [b.skip_reason for b in blocks] == [None, "needs a cluster", None]
    assert blocks[2].marker is None and blocks[0].heading == "Title"


def test_a_misspelt_marker_or_an_open_fence_is_an_error() -> None:
    with pytest.raises(ValueError, match="must read"):
        readme_blocks.parse("<!-- readme-test: skp: typo -->\n```sh\nls\n```\n")
    with pytest.raises(ValueError, match="never closed"):
        readme_blocks.parse("```sh\nls\n")


def test_readme_markers() -> None:
    blocks = readme_blocks.parse((ROOT / "README.md").read_text())
    runnable = [b for b in blocks if b.language in {"sh", "python"}]
    assert any(b.skip_reason is None for b in runnable)
    # a skip marker only ever stands before a block the harness would run
    assert all(b.language in {"sh", "python"} for b in blocks if b.skip_reason)
    programs = [b for b in readme_blocks.marked(blocks, "packaging-test") if b.language == "cpp"]
    assert programs and '#include "clients/cpp/client.h"' in programs[0].text
