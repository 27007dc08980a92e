"""scripts/check_layers.py (the floors of docs/design.md §1) and the size rule."""

from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("check_layers", ROOT / "scripts" / "check_layers.py")
check_layers = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(check_layers)
MAX_LINES = 700


def test_no_include_runs_up_a_floor() -> None:
    assert check_layers.upward_includes() == []


def test_every_source_folder_has_a_floor() -> None:
    folders = {p.relative_to(ROOT).parts[0] for p in check_layers.sources() if p.suffix in {".h", ".cc"}}
    assert folders - {"tests", "clients"} <= set(check_layers.FLOORS), folders


def test_the_checker_sees_an_upward_include(tmp_path: Path) -> None:
    # a small tree: envs reaching up into server, learners into proto and
    # proto into teachers (the protocol holds no controller) are refused;
    # envs down into core, learners into teachers and a test into anything
    # are not
    for folder in ("envs", "learners/sysid", "proto", "tests"):
        (tmp_path / folder).mkdir(parents=True)
    (tmp_path / "envs" / "plant.cc").write_text(
        '#include "core/status.h"\n#include "server/server.h"\n')
    (tmp_path / "learners" / "sysid" / "m.h").write_text(
        '#include "teachers/common/teacher.h"\n#include "proto/wire.h"\n')
    (tmp_path / "proto" / "c.h").write_text(
        '#include "learners/policy_file.h"\n#include "teachers/common/teacher.h"\n')
    (tmp_path / "tests" / "t.cc").write_text('#include "cli/cli.h"\n')
    found = check_layers.upward_includes(tmp_path)
    assert len(found) == 3, found
    assert found[0].startswith("envs/plant.cc:2 includes server/server.h")
    assert found[1].startswith("learners/sysid/m.h:2 includes proto/wire.h")
    assert found[2].startswith("proto/c.h:2 includes teachers/common/teacher.h")


def test_no_source_file_over_700_lines() -> None:
    long_files = [f"{p.relative_to(ROOT)}: {n} lines" for p in check_layers.sources()
                  if (n := len(p.read_text().splitlines())) > MAX_LINES]
    assert long_files == []
