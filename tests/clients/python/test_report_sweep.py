"""demogym.report on a seed sweep: a real `demogym experiment muscle-bc
--seeds 2` folder (30 LM epochs instead of 500, a few seconds a seed) gets
every seed's pictures, sweep.png and an index.md linking them all."""
import json
import os
import pathlib
import re
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from demogym import report, statistics
from demogym.report import sweep

REPO = pathlib.Path(__file__).resolve().parents[3]


@pytest.fixture(scope="module")
def sweep_dir(tmp_path_factory, cli) -> pathlib.Path:
    out = tmp_path_factory.mktemp("sweep") / "muscle-bc"
    cli("experiment", "muscle-bc", "--epochs", 30, "--seeds", 2, "--out", out, timeout=600)
    return out


def test_the_cli_draws_a_sweep_folder(sweep_dir):
    # as a user runs it; it failed with "has no results.json" before
    done = subprocess.run([sys.executable, "-m", "demogym.report", str(sweep_dir)],
                          capture_output=True, text=True, timeout=300,
                          env=dict(os.environ, PYTHONPATH=str(REPO / "clients" / "python")))
    assert done.returncode == 0, done.stderr
    printed = {pathlib.Path(line) for line in done.stdout.splitlines()}
    assert sweep_dir / "sweep.png" in printed and sweep_dir / "index.md" in printed
    summary = json.loads((sweep_dir / "summary.json").read_text())
    seeds = [r["seed"] for r in summary["runs"]]
    assert seeds == [0, 1000]
    for s in seeds:  # every seed's own pictures and page
        folder = sweep_dir / f"seed_{s}"
        assert folder / "index.md" in printed
        assert (folder / "index.md").read_text().count("](") >= 3
        assert any(p.parent == folder and p.suffix == ".png" for p in printed)


def test_the_sweep_picture_and_index_show_the_statistics(sweep_dir):
    paths = report.render(sweep_dir)
    assert paths[-2:] == [sweep_dir / "sweep.png", sweep_dir / "index.md"]
    summary = json.loads((sweep_dir / "summary.json").read_text())
    protocols = summary["protocols"]
    image = np.asarray(Image.open(sweep_dir / "sweep.png").convert("RGB"))
    assert image.shape == (400, 450 * len(protocols), 3)
    assert np.count_nonzero(np.any(image != 255, axis=2)) > 20000  # drawn, not blank
    index = (sweep_dir / "index.md").read_text()
    assert index.startswith("# Seed sweep: muscle-bc")
    assert "[seed_0](seed_0/index.md)" in index and "[seed_1000](seed_1000/index.md)" in index
    assert "![" in index and "](sweep.png)" in index
    for protocol in protocols:
        s = summary["summary"][protocol]
        k = s["successes"]
        # the statistics the page prints are the sample's, recomputed here
        low, high = statistics.wilson_interval(sum(k), sum(s["episodes"]))
        line = (f"- {protocol}: median {statistics.median(k):g} [{min(k):g}–{max(k):g}], IQM "
                f"{statistics.interquartile_mean(k):.2f}, pooled {sum(k)}/{sum(s['episodes'])}, "
                f"Wilson 95 % [{low:.3f}, {high:.3f}]")
        assert line in index
        for run in summary["runs"]:  # the per-seed table's fractions
            assert re.search(rf"\| {run['seed']} \|(.* \|)? {run['row'][protocol]} \|", index)
    assert "results.json" not in index


def test_a_missing_seed_folder_is_named(sweep_dir, tmp_path):
    partial = tmp_path / "partial"
    partial.mkdir()
    (partial / "summary.json").write_text((sweep_dir / "summary.json").read_text())
    with pytest.raises(report.ReportError, match="seed_0: .*seed_1000"):
        report.render(partial)
    index = (partial / "index.md").read_text()
    assert "not drawn" in index and (partial / "sweep.png").is_file()
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "summary.json").write_text("{}")
    with pytest.raises(report.ReportError, match="has no 'runs'"):
        sweep.render(tmp_path / "bad", report.render)
