"""Copies the protocol schema (<repo>/proto/demogym.proto) into the built
package, where demogym._proto finds it after `pip install ./clients/python`;
everything else is in pyproject.toml."""
import pathlib
import shutil

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = pathlib.Path(__file__).resolve().parent
SCHEMA = HERE.parents[1] / "proto" / "demogym.proto"


class BuildWithSchema(build_py):
    def run(self) -> None:
        super().run()
        if not SCHEMA.is_file():
            raise FileNotFoundError(f"{SCHEMA}: build the package from a demogym checkout")
        target = pathlib.Path(self.build_lib) / "demogym" / "demogym.proto"
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(SCHEMA, target)


setup(cmdclass={"build_py": BuildWithSchema})
