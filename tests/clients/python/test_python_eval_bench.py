"""bench/python_eval_bench.py runs on both embedded servers (a bench that
breaks silently measures nothing): the client-side outcomes equal the
server-side Evaluate's (the bench raises otherwise), and the two servers give
the same outcomes. No timing is asserted: the ratios are the bench's to report.
About 6 s."""
import json
import os
import pathlib
import subprocess
import sys

from demogym import server

BENCH = pathlib.Path(__file__).resolve().parents[3] / "bench" / "python_eval_bench.py"


def test_the_bench_runs_on_each_embedded_server_with_the_evaluates_outcomes():
    library = server.server_library(pathlib.Path(os.environ["DEMOGYM_SERVER"])) is not None
    result = subprocess.run([sys.executable, str(BENCH), "--rounds", "1", "--json", "--embedded",
                             "both" if library else "process"],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    decoder, text, docs = json.JSONDecoder(), result.stdout.strip(), []
    while text:
        doc, end = decoder.raw_decode(text)
        docs.append(doc)
        text = text[end:].strip()
    expected = ["InProcessServer", "EmbeddedServer"] if library else ["EmbeddedServer"]
    assert [d["server"] for d in docs] == expected
    for d in docs:
        assert d["protocol"] == "grid36" and d["rounds"] == 1
        assert set(d["seconds"]) >= {"server", "client_callable", "client_mlp"}
        assert d["ratio_callable"] > 0 and d["client_callable_split"]["steps"] > 0
    assert len({d["successes"] for d in docs}) == 1
