#!/usr/bin/python3
"""The README's install path, end to end (ctest test `packaging_python`).

    python_install_check.py BUILD_DIR SOURCE_DIR

In a temporary directory: `cmake --install BUILD_DIR --prefix P`, a fresh venv
`/usr/bin/python3 -m venv --system-site-packages V` (Debian's numpy, pyzmq,
protobuf, h5py, Pillow; no PyPI), `V/bin/pip install --no-build-isolation
--no-deps` of a copy of clients/python[report] (the copy is then deleted: the
installed package stands alone). Then, from a folder outside the repository
with nothing in the environment but PATH=P/bin:V/bin:/usr/bin:/bin and HOME
(no DEMOGYM_* variable, no PYTHONPATH), the Quickstart: its Python (Gymnasium
from the peers' copy, put on sys.path by this script, when it is not
installed) and its CLI commands (with smaller sizes). Checks that the
installed package imports its shipped Protobuf module (no protoc at run
time, no cache written), starts P/bin/demogym-server by itself, finds the
CLI there, that the report extra's metadata names matplotlib (and only
demogym.report loads it), and that without P/bin on PATH the error says how
to get a server.
Exits 0 when all holds, 1 with the failing step otherwise.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path
from typing import Optional

from package_check import run

HERE = Path(__file__).resolve().parent


def gymnasium_dir(source: Path) -> Optional[str]:
    """'' when Gymnasium is importable, else the peers' copy (peers.py), None
    when neither is there (the Gymnasium half of the Quickstart is then
    skipped with a message, as the peers' README asks; the rest still runs)."""
    sys.path.insert(0, str(source / "tests" / "clients" / "python"))
    from peers import gymnasium_path
    found = gymnasium_path()
    if found is None:
        print("SKIPPED: the Quickstart's gymnasium.make part: neither `import gymnasium` nor "
              "the peers' copy (../shared/peers) is there", file=sys.stderr)
    return found


def quickstart_python(venv: Path, prefix: Path, gymnasium: Optional[str]) -> str:
    """The Quickstart's Python, with the checks around it."""
    return textwrap.dedent(f"""
        import sys
        if {gymnasium!r}:
            sys.path.insert(0, {gymnasium!r})  # the peers' Gymnasium, not installed here
        import demogym
        import demogym._proto as proto, demogym.server as server, demogym._cli as cli
        assert demogym.__file__.startswith({str(venv)!r}), demogym.__file__
        assert proto.pb.__file__ == str(proto.SHIPPED_MODULE), proto.pb.__file__
        assert not proto.IN_CHECKOUT

        if {gymnasium is not None!r}:
            # the README's Quickstart, as written
            import gymnasium
            env = gymnasium.make("demogym/CartPoleSwingUp-v0", sensor_noise_deg=1)
            obs, info = env.reset(seed=0)
            for _ in range(100):
                obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
            env.close()

        # without Gymnasium's make, the same env
        env = demogym.make("CartPoleSwingUp-v0", sensor_noise_deg=1)
        # the installed server's library, run in this process (docs/design.md §2.1.1)
        assert server.server_binary() == server.pathlib.Path({str(prefix / "bin")!r}) / \\
            "demogym-server", server.server_binary()
        assert server._server.library == server.pathlib.Path({str(prefix / "lib")!r}) / \\
            server.LIBRARY, server._server.library
        first, _ = env.reset(seed=0)
        again = demogym.make("CartPoleSwingUp-v0", sensor_noise_deg=1)
        second, _ = again.reset(seed=0)
        assert (first == second).all() and first.shape == (4,)
        a = env.step([1.0]); b = again.step([1.0])
        assert (a[0] == b[0]).all() and a[1] == b[1]
        env.close(); again.close()
        assert cli.cli_binary() == server.pathlib.Path({str(prefix / "bin")!r}) / "demogym"
        print("quickstart ok", demogym.__version__)
        """)


def check_report_extra(venv: Path) -> None:
    """The installed metadata names matplotlib under the report extra (no PyPI:
    --no-deps, Debian's python3-matplotlib is what the venv sees), a plain
    import of demogym does not load it, and demogym.report does."""
    code = textwrap.dedent("""
        import re, sys
        from importlib.metadata import metadata, requires
        print(sorted(metadata("demogym").get_all("Provides-Extra") or []))
        extras = [(re.search(r"extra *== *.(\\w+)", r), re.match(r"[\\w.-]+", r).group(0))
                  for r in requires("demogym")]
        print(sorted((e.group(1), name) for e, name in extras if e))
        import demogym
        print("matplotlib" in sys.modules)
        import demogym.report
        print("matplotlib" in sys.modules)
        """)
    out = run([str(venv / "bin" / "python"), "-c", code], cwd=str(venv),
              env={"PATH": "/usr/bin:/bin", "HOME": str(venv)}).splitlines()
    expected = ["['gymnasium', 'report']",
                "[('gymnasium', 'gymnasium'), ('report', 'matplotlib')]",
                "False", "True"]
    if out != expected:
        sys.exit(f"FAILED: the installed report extra: expected {expected}, got {out}")
    print("report extra ok:", out[1])


def main(build: Path, source: Path) -> None:
    gymnasium = gymnasium_dir(source)
    with tempfile.TemporaryDirectory(prefix="demogym-pyinstall-") as temp_name:
        temp = Path(temp_name)
        prefix, venv, home, outside = temp / "prefix", temp / "venv", temp / "home", temp / "work"
        home.mkdir()
        outside.mkdir()
        run(["cmake", "--install", str(build), "--prefix", str(prefix)])
        run(["/usr/bin/python3", "-m", "venv", "--system-site-packages", str(venv)])

        # pip builds in the source tree (build/, egg-info): install from a copy
        copy = temp / "src"
        ignore = shutil.ignore_patterns("build", "*.egg-info", "__pycache__", "*.pyc")
        shutil.copytree(source / "clients" / "python", copy / "clients" / "python", ignore=ignore)
        shutil.copytree(source / "proto", copy / "proto", ignore=ignore)
        run([str(venv / "bin" / "pip"), "install", "--no-build-isolation", "--no-deps",
             "--no-index", "--disable-pip-version-check", "--quiet",
             f"{copy / 'clients' / 'python'}[report]"], cwd=str(temp))
        shutil.rmtree(copy)
        check_report_extra(venv)

        path = f"{prefix}/bin:{venv}/bin:/usr/bin:/bin"
        environment = {"PATH": path, "HOME": str(home)}
        python = str(venv / "bin" / "python")
        out = run([python, "-c", quickstart_python(venv, prefix, gymnasium)], cwd=str(outside),
                  env=environment)
        if "quickstart ok" not in out:
            sys.exit(f"FAILED: the Quickstart's Python printed {out!r}")
        print(out, end="")
        if (home / ".cache").exists():
            sys.exit(f"FAILED: the installed package wrote {home / '.cache'} (generated code?)")

        # the Quickstart's CLI commands, by name from PATH, with smaller sizes
        run(["demogym", "collect", "CartPoleSwingUp-v0", "--teacher", "bangbang-pd",
             "--episodes", "2", "--duration", "20", "--sensor-noise-deg", "1",
             "--actuator-noise-power", "0.1", "--out", "t1"], cwd=str(outside), env=environment)
        run(["demogym", "train", "t1", "--hidden", "5", "--epochs", "30", "--inputs",
             "theta,theta_dot", "--restarts", "1", "--out", "t1.json"], cwd=str(outside),
            env=environment)
        scored = json.loads(run(["demogym", "evaluate", "CartPoleSwingUp-v0", "--policy",
                                 "t1.json", "--protocol", "grid36", "--sensor-noise-deg", "1",
                                 "--json"], cwd=str(outside), env=environment))
        if scored.get("episodes") != 36:
            sys.exit(f"FAILED: evaluate's JSON has no 36 episodes: {scored}")
        # and the Python API over what the CLI wrote
        check = textwrap.dedent("""
            import demogym
            data = demogym.load_dataset("t1")
            assert data.total_episodes == 2, data.total_episodes
            policy = demogym.MlpPolicy.load("t1.json")
            result = demogym.evaluate(policy, "CartPoleSwingUp-v0", protocol="grid36",
                                      sensor_noise_deg=1)
            print("python evaluate", result["successes"], result["episodes"])
            """)
        out = run([python, "-c", check], cwd=str(outside), env=environment)
        if f"python evaluate {scored['successes']} 36" not in out:
            sys.exit(f"FAILED: Python's evaluate differs from the CLI's {scored}: {out!r}")
        print(out, end="")

        # without the prefix on PATH: the error says where it looked and how to get a server
        failed = subprocess.run([python, "-c", "import demogym; demogym.make('FlexArm-v0')"],
                                capture_output=True, text=True, timeout=60, cwd=str(outside),
                                env={"PATH": f"{venv}/bin:/usr/bin:/bin", "HOME": str(home)})
        for needed in ("no demogym-server binary found", f"PATH ({venv}/bin:/usr/bin:/bin)",
                       "cmake --install build", "DEMOGYM_SERVER=", "endpoint="):
            if failed.returncode == 0 or needed not in failed.stderr:
                sys.exit(f"FAILED: without a server on PATH, expected {needed!r} in:\n"
                         f"{failed.stderr}")
        if str(source) in failed.stderr:
            sys.exit(f"FAILED: the installed package's error names the checkout:\n"
                     f"{failed.stderr}")
        print("OK: installed into a prefix and a venv, the Quickstart ran from "
              f"{outside} with only PATH and HOME")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    sys.path.insert(0, str(HERE))
    main(Path(sys.argv[1]).resolve(), Path(sys.argv[2]).resolve())
