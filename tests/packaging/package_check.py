#!/usr/bin/python3
"""The C++ package, end to end (cmake/install.cmake; ctest test `packaging`).

    package_check.py BUILD_DIR SOURCE_DIR

Installs the built tree into a temporary prefix and builds, against it alone,
README.md's C++ program (the ```cpp block after its `packaging-test` marker)
with README's find_package lines (the ```cmake block before it) and with
README's pkg-config line (`c++ ... main.cc $(... pkg-config ...)`, P the
prefix), and tests/packaging/jobs_consumer with COMPONENTS jobs and with
pkg-config demogym-jobs. Runs them against the installed demogym-server (on a
free loopback port): the program's output must be the observation
`demogym rollout` gives for the same seed and actions, and a program using
demogym::client alone links no Bullet and no HDF5 (its link lines and ldd).
Then builds the .deb with cpack and checks its files and Depends. No network;
only the small programs are compiled. Exits 0 when all holds, 1 with the
failing step otherwise.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import tempfile
import json
import re
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "readme"))
import readme_blocks  # noqa: E402  (tests/readme/readme_blocks.py)

DEB_FILES = [
    "./usr/bin/demogym-server",
    "./usr/bin/demogym",
    "./usr/include/demogym/clients/cpp/client.h",
    "./usr/include/demogym/clients/cpp/demonstrations.h",
    "./usr/include/demogym/proto/demogym.pb.h",
    "./usr/include/demogym/envs/common/env.h",
    "./usr/lib/libdemogym_client.a",
    "./usr/lib/libdemogym_jobs.a",
    "./usr/lib/libdemogym_embedded.so",
    "./usr/lib/cmake/demogym/demogymConfig.cmake",
    "./usr/lib/cmake/demogym/demogymClientTargets.cmake",
    "./usr/lib/cmake/demogym/demogymJobsTargets.cmake",
    "./usr/lib/pkgconfig/demogym.pc",
    "./usr/lib/pkgconfig/demogym-jobs.pc",
    "./usr/lib/systemd/system/demogym-server.service",
]
# What a program using demogym::client alone must not link (docs/design.md §1.1).
NOT_FOR_A_CLIENT = re.compile(r"bullet|hdf5|demogym_(envs|teachers|learners|jobs|policy_conversion)",
                              re.IGNORECASE)
DEB_DEPENDS = ["libzmq5", "libprotobuf32", "libbullet3.24", "libhdf5-103-1", "libstdc++6",
               "libc6"]


def run(command: list[str], **kwargs) -> str:
    """Runs `command`, returning its stdout; fails the check on a non-zero exit."""
    started = time.monotonic()
    done = subprocess.run(command, capture_output=True, text=True, timeout=300, **kwargs)
    print(f"[{time.monotonic() - started:5.1f} s] {' '.join(command)}", flush=True)
    if done.returncode != 0:
        sys.exit(f"FAILED ({done.returncode}): {' '.join(command)}\n{done.stdout}\n{done.stderr}")
    return done.stdout


def start_server(binary: Path, log: Path) -> tuple[subprocess.Popen, str]:
    """Starts demogym-server on tcp://127.0.0.1:* and returns it with its endpoint."""
    with log.open("w") as sink:
        server = subprocess.Popen([str(binary), "--bind", "tcp://127.0.0.1:*"], stderr=sink,
                                  stdout=subprocess.DEVNULL)
    deadline = time.monotonic() + 30.0
    marker = "listening on "
    while time.monotonic() < deadline and server.poll() is None:
        text = log.read_text()
        if marker in text:
            return server, text.split(marker, 1)[1].split()[0]
        time.sleep(0.05)
    server.kill()
    server.wait()
    sys.exit(f"FAILED: {binary} did not listen: {log.read_text()}")


def stop_server(server: subprocess.Popen) -> None:
    if server.poll() is None:
        server.send_signal(signal.SIGTERM)
        try:
            server.wait(timeout=10)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait()


def readme_program(source: Path) -> tuple[str, str, str]:
    """README's C++ program, the find_package lines before it and the
    pkg-config command line of the block before it."""
    blocks = readme_blocks.parse((source / "README.md").read_text())
    programs = [b for b in readme_blocks.marked(blocks, "packaging-test") if b.language == "cpp"]
    if not programs:
        sys.exit("FAILED: README.md has no ```cpp block after a <!-- packaging-test: ... --> marker")
    program = programs[0]
    before = [b for b in blocks if b.line < program.line]
    cmake = next((b.text for b in reversed(before) if b.language == "cmake"), None)
    command = next((line for b in reversed(before) if b.language == "sh"
                    for line in b.text.splitlines() if line.startswith("c++ ")), None)
    if cmake is None or command is None:
        sys.exit("FAILED: README.md has no ```cmake block and `c++ ... main.cc` line before its "
                 "C++ program")
    return program.text, cmake, command


def observation(text: str) -> list[float]:
    """The numbers of a program's one line of output."""
    try:
        return [float(word) for word in text.split()]
    except ValueError:
        sys.exit(f"FAILED: the README program printed {text!r}, not numbers")


def check_client_links(what: str, link_line: str, binary: Path) -> None:
    """A demogym::client program: no Bullet, HDF5, envs, teachers, learners
    on its link line or among its shared libraries; ZeroMQ and Protobuf are."""
    bad = sorted(set(m.group(0) for m in NOT_FOR_A_CLIENT.finditer(link_line)))
    if bad:
        sys.exit(f"FAILED: {what}'s link line names {bad}:\n{link_line}")
    shared = run(["ldd", str(binary)])
    bad = sorted(set(m.group(0) for m in NOT_FOR_A_CLIENT.finditer(shared)))
    if bad or "libzmq" not in shared or "libprotobuf" not in shared:
        sys.exit(f"FAILED: {what} loads {bad or 'no libzmq/libprotobuf'}:\n{shared}")
    print(f"{what}: links libzmq and libprotobuf, no Bullet, no HDF5")


def main(build: Path, source: Path) -> None:
    program, cmake_lines, pkg_config_line = readme_program(source)
    with tempfile.TemporaryDirectory(prefix="demogym-package-") as temp_name:
        temp = Path(temp_name)
        prefix = temp / "prefix"
        run(["cmake", "--install", str(build), "--prefix", str(prefix)])
        unit = (prefix / "lib/systemd/system/demogym-server.service").read_text()
        if f"\nExecStart={prefix}/bin/demogym-server " not in unit:
            sys.exit("FAILED: the installed unit's ExecStart is not the installed server")
        launcher = (["-DCMAKE_CXX_COMPILER_LAUNCHER=ccache"]
                    if shutil.which("ccache") and os.environ.get("CCACHE_DIR") else [])

        # README's program with README's find_package lines
        readme = temp / "readme_program"
        readme.mkdir()
        (readme / "main.cc").write_text(program)
        (readme / "CMakeLists.txt").write_text(
            "cmake_minimum_required(VERSION 3.22)\nproject(my_program LANGUAGES CXX)\n"
            "set(CMAKE_CXX_STANDARD 17)\nadd_executable(my_program main.cc)\n"
            "target_compile_options(my_program PRIVATE -Wall -Wextra -Werror)\n" + cmake_lines)
        run(["cmake", "-S", str(readme), "-B", str(readme / "build"), "-DCMAKE_BUILD_TYPE=Release",
             f"-DCMAKE_PREFIX_PATH={prefix}"] + launcher)
        run(["cmake", "--build", str(readme / "build")])
        by_cmake = readme / "build/my_program"
        check_client_links("README's program (find_package)",
                           (readme / "build/CMakeFiles/my_program.dir/link.txt").read_text(),
                           by_cmake)

        # README's pkg-config line, P = the prefix, in the program's folder
        environment = dict(os.environ, PKG_CONFIG_PATH=str(prefix / "lib/pkgconfig"))
        command = pkg_config_line.replace("P/", f"{prefix}/")
        run(["sh", "-c", command], cwd=readme)
        by_pkg_config = readme / "a.out"
        check_client_links("README's program (pkg-config)",
                           run(["pkg-config", "--libs", "demogym"], env=environment), by_pkg_config)

        # the jobs: find_package COMPONENTS jobs, and pkg-config demogym-jobs
        jobs = source / "tests/packaging/jobs_consumer"
        run(["cmake", "-S", str(jobs), "-B", str(temp / "jobs"), "-DCMAKE_BUILD_TYPE=Release",
             f"-DCMAKE_PREFIX_PATH={prefix}"] + launcher)
        run(["cmake", "--build", str(temp / "jobs")])
        flags = run(["pkg-config", "--cflags", "--libs", "demogym-jobs"], env=environment).split()
        jobs_by_pkg_config = temp / "jobs_pkg_config"
        run(["c++", "-std=c++17", "-O1", str(jobs / "main.cc"), "-o", str(jobs_by_pkg_config)]
            + flags)

        server, endpoint = start_server(prefix / "bin/demogym-server", temp / "server.log")
        try:
            printed = [run([str(binary), endpoint]) for binary in (by_cmake, by_pkg_config)]
            rollout = json.loads(run([str(prefix / "bin/demogym"), "rollout", "CartPoleSwingUp-v0",
                                      "--seed", "7", "--constant-action", "1", "--steps", "100",
                                      "--json", "--endpoint", endpoint]))
            for binary in (temp / "jobs/jobs_consumer", jobs_by_pkg_config):
                print(run([str(binary), endpoint]), end="")
        finally:
            stop_server(server)
        expected = rollout["observations"][-1]
        for text in printed:
            print(f"README's program: {text.strip()}  (rollout: {expected})")
            got = observation(text)
            if len(got) != 4 or any(abs(g - e) > 1e-5 * max(1.0, abs(e))
                                    for g, e in zip(got, expected)):
                sys.exit(f"FAILED: the README program printed {got}, the rollout of seed 7 with "
                         f"100 steps of 1 N ends at {expected}")
        if len(rollout["observations"]) != 101 or expected == rollout["observations"][0]:
            sys.exit("FAILED: the rollout did not take 100 steps")

        # cpack -G DEB: the files and the Depends
        run(["cpack", "-G", "DEB", "--config", str(build / "CPackConfig.cmake"), "-B",
             str(temp / "deb")])
        debs = sorted((temp / "deb").glob("demogym_*.deb"))
        if len(debs) != 1:
            sys.exit(f"FAILED: expected one demogym_*.deb, found {debs}")
        listed = {line.split()[-1] for line in run(["dpkg-deb", "-c", str(debs[0])]).splitlines()}
        missing = [name for name in DEB_FILES if name not in listed]
        if missing:
            sys.exit(f"FAILED: the .deb lacks {missing}")
        info = run(["dpkg-deb", "-I", str(debs[0])])
        depends = next((line for line in info.splitlines() if line.strip().startswith("Depends:")),
                       "")
        absent = [name for name in DEB_DEPENDS if name not in depends]
        if "Package: demogym" not in info or absent:
            sys.exit(f"FAILED: the .deb's control lacks {absent or 'Package: demogym'}:\n{info}")
        unit = run(["sh", "-c", f"dpkg-deb --fsys-tarfile {debs[0]} | "
                    "tar -xO ./usr/lib/systemd/system/demogym-server.service"])
        if "\nExecStart=/usr/bin/demogym-server " not in unit:
            sys.exit("FAILED: the .deb's unit does not start /usr/bin/demogym-server")
        print(f"OK: {debs[0].name}, {depends.strip()}")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(Path(sys.argv[1]).resolve(), Path(sys.argv[2]).resolve())
