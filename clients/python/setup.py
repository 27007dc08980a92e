"""Builds the protocol into the package: copies <repo>/proto/demogym.proto and
generates demogym/demogym_pb2.py from it with protoc (Debian's
protobuf-compiler), so that an installed demogym needs no protoc
(demogym._proto imports the shipped module). Everything else is in
pyproject.toml. Generated code is never committed: it exists only in the
build tree and the installed package.
The benchmark suites' files (<repo>/experiments/benchmark/*.json, the ones
the demogym binary embeds) go to demogym/benchmark_suites/."""
import pathlib
import shutil
import subprocess
import tempfile

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = pathlib.Path(__file__).resolve().parent
SCHEMA = HERE.parents[1] / "proto" / "demogym.proto"
SUITES = HERE.parents[1] / "experiments" / "benchmark"


def generate_module(schema: pathlib.Path, package: pathlib.Path) -> None:
    """package/demogym.proto and package/demogym_pb2.py from `schema`."""
    protoc = shutil.which("protoc")
    if protoc is None:
        raise RuntimeError(
            "building demogym needs `protoc` to generate demogym_pb2.py from "
            f"{schema}: apt-get install protobuf-compiler, then pip install again")
    package.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(schema, package / "demogym.proto")
    with tempfile.TemporaryDirectory(prefix="demogym-protoc-") as temp:
        # from a copy named demogym.proto, so that the module is always demogym_pb2
        source = pathlib.Path(temp) / "demogym.proto"
        shutil.copyfile(schema, source)
        done = subprocess.run([protoc, f"--python_out={temp}", f"-I{temp}", str(source)],
                              capture_output=True, text=True, timeout=120)
        if done.returncode != 0:
            raise RuntimeError(f"protoc failed on {schema}: {done.stderr.strip()}")
        shutil.copyfile(pathlib.Path(temp) / "demogym_pb2.py", package / "demogym_pb2.py")


class BuildWithProtocol(build_py):
    def run(self) -> None:
        super().run()
        if not SCHEMA.is_file():
            raise FileNotFoundError(f"{SCHEMA}: build the package from a demogym checkout")
        generate_module(SCHEMA, pathlib.Path(self.build_lib) / "demogym")
        suites = pathlib.Path(self.build_lib) / "demogym" / "benchmark_suites"
        suites.mkdir(parents=True, exist_ok=True)
        for suite in sorted(SUITES.glob("*.json")):
            shutil.copyfile(suite, suites / suite.name)


if __name__ == "__main__":  # as pip and setuptools run it; importable for generate_module
    setup(cmdclass={"build_py": BuildWithProtocol})
