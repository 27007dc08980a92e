"""Copies the protocol schema (<repo>/proto/demogym.proto) into the built
package, where demogym._proto finds it after `pip install ./clients/python`,
and the benchmark suites' files (<repo>/experiments/benchmark/*.json, the
ones the demogym binary embeds) to demogym/benchmark_suites/; everything
else is in pyproject.toml."""
import pathlib
import shutil

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = pathlib.Path(__file__).resolve().parent
SCHEMA = HERE.parents[1] / "proto" / "demogym.proto"
SUITES = HERE.parents[1] / "experiments" / "benchmark"


class BuildWithSchema(build_py):
    def run(self) -> None:
        super().run()
        if not SCHEMA.is_file():
            raise FileNotFoundError(f"{SCHEMA}: build the package from a demogym checkout")
        target = pathlib.Path(self.build_lib) / "demogym" / "demogym.proto"
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(SCHEMA, target)
        suites = pathlib.Path(self.build_lib) / "demogym" / "benchmark_suites"
        suites.mkdir(parents=True, exist_ok=True)
        for suite in sorted(SUITES.glob("*.json")):
            shutil.copyfile(suite, suites / suite.name)


setup(cmdclass={"build_py": BuildWithSchema})
