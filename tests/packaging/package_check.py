#!/usr/bin/python3
"""The C++ package, end to end (cmake/install.cmake; ctest test `packaging`).

    package_check.py BUILD_DIR SOURCE_DIR

Installs the built tree into a temporary prefix, builds tests/packaging/consumer
against it with find_package(demogym) and once more with pkg-config, runs both
against the installed demogym-server (on a free loopback port), then builds the
.deb with cpack and checks its files and Depends. No network; only the tiny
consumer is compiled. Exits 0 when all holds, 1 with the failing step otherwise.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

DEB_FILES = [
    "./usr/bin/demogym-server",
    "./usr/bin/demogym",
    "./usr/include/demogym/clients/cpp/client.h",
    "./usr/include/demogym/clients/cpp/demonstrations.h",
    "./usr/include/demogym/proto/demogym.pb.h",
    "./usr/include/demogym/envs/common/env.h",
    "./usr/lib/libdemogym_client.a",
    "./usr/lib/cmake/demogym/demogymConfig.cmake",
    "./usr/lib/cmake/demogym/demogymTargets.cmake",
    "./usr/lib/pkgconfig/demogym.pc",
    "./usr/lib/systemd/system/demogym-server.service",
]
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


def main(build: Path, source: Path) -> None:
    with tempfile.TemporaryDirectory(prefix="demogym-package-") as temp_name:
        temp = Path(temp_name)
        prefix = temp / "prefix"
        run(["cmake", "--install", str(build), "--prefix", str(prefix)])
        unit = (prefix / "lib/systemd/system/demogym-server.service").read_text()
        if f"\nExecStart={prefix}/bin/demogym-server " not in unit:
            sys.exit("FAILED: the installed unit's ExecStart is not the installed server")

        # find_package(demogym CONFIG) and demogym::client
        consumer = source / "tests/packaging/consumer"
        configure = ["cmake", "-S", str(consumer), "-B", str(temp / "consumer"),
                     "-DCMAKE_BUILD_TYPE=Release", f"-DCMAKE_PREFIX_PATH={prefix}"]
        if shutil.which("ccache") and os.environ.get("CCACHE_DIR"):
            configure.append("-DCMAKE_CXX_COMPILER_LAUNCHER=ccache")
        run(configure)
        run(["cmake", "--build", str(temp / "consumer")])

        # pkg-config --cflags --libs demogym
        environment = dict(os.environ, PKG_CONFIG_PATH=str(prefix / "lib/pkgconfig"))
        flags = run(["pkg-config", "--cflags", "--libs", "demogym"], env=environment).split()
        by_pkg_config = temp / "consumer_pkg_config"
        run(["c++", "-std=c++17", "-O1", str(consumer / "main.cc"), "-o", str(by_pkg_config)]
            + flags)

        server, endpoint = start_server(prefix / "bin/demogym-server", temp / "server.log")
        try:
            print(run([str(temp / "consumer/consumer"), endpoint]), end="")
            print(run([str(by_pkg_config), endpoint]), end="")
        finally:
            stop_server(server)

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
