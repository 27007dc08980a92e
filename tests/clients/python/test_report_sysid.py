#!/usr/bin/python3
"""demogym.report renders the pictures of an identification run."""
import contextlib
import io
import json
import pathlib
import struct
import subprocess
from typing import List

import pytest

from demogym import report


def png_size(path: pathlib.Path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    width, height = struct.unpack(">II", data[16:24])
    return width, height, len(data)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory, bin_dir) -> pathlib.Path:
    out = tmp_path_factory.mktemp("run") / "sysid-flexarm"
    subprocess.run([str(bin_dir / "demogym"), "experiment", "sysid-flexarm", "--quick",
                    "--out", str(out)], check=True, capture_output=True, timeout=120)
    return out


@pytest.fixture(scope="module")
def printed(run_dir: pathlib.Path) -> List[str]:
    """report.main renders the run once (17 pictures); what it printed."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert report.main([str(run_dir)]) == 0
    return out.getvalue().split()


def test_every_sysid_picture_is_rendered(run_dir: pathlib.Path, printed: List[str]) -> None:
    results = json.loads((run_dir / "results.json").read_text())
    names = {pathlib.Path(p).name for p in printed}
    expected = set(report.sysid_figure_names(results))
    assert names == expected | {"index.md"}
    # four SISO outputs, an MLP and an ENN each
    keys = [f"{net}_{out}" for out in ("theta1", "theta2", "a1", "a2") for net in ("mlp", "elman")]
    assert ({f"predictions_{k}.png" for k in keys} | {"kstep.png"} |
            {f"correlation_{k}.png" for k in keys}) == expected
    for name in expected:
        width, height, size = png_size(run_dir / name)
        assert width >= 700 and height >= 250, name
        assert size > 10_000, f"{name} looks empty ({size} bytes)"
    index = (run_dir / "index.md").read_text()
    assert "| MLP theta1 | Hub 1: correlation test | Unbiased |" in index
    for name in expected:
        assert f"]({name})" in index


def test_report_main_prints_the_paths(run_dir: pathlib.Path, printed: List[str]) -> None:
    assert str(run_dir / "kstep.png") in printed
