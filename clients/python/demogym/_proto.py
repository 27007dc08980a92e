"""The generated Protobuf module for proto/demogym.proto, built on first use.

Generated code is never committed. At import, this module looks for
``demogym_pb2.py`` generated from the current ``proto/demogym.proto`` in a
cache directory keyed by a hash of the schema (``$DEMOGYM_CACHE_DIR``, else
``$XDG_CACHE_HOME/demogym``, else ``~/.cache/demogym``); if there is none, it
runs Debian's ``protoc --python_out`` once and keeps the result there.

The schema is ``$DEMOGYM_PROTO``, else the copy ``demogym/demogym.proto`` that
``pip install ./clients/python`` puts in the installed package (setup.py),
else ``<repo>/proto/demogym.proto`` of a checkout.
"""
from __future__ import annotations

import hashlib
import importlib.util
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
from types import ModuleType

PACKAGE_DIR = pathlib.Path(__file__).resolve().parent
# <repo>/clients/python/demogym -> <repo>
REPO_ROOT = PACKAGE_DIR.parents[2]


def _schema() -> pathlib.Path:
    explicit = os.environ.get("DEMOGYM_PROTO")
    if explicit:
        return pathlib.Path(explicit)
    installed = PACKAGE_DIR / "demogym.proto"
    return installed if installed.is_file() else REPO_ROOT / "proto" / "demogym.proto"


PROTO_FILE = _schema()


def cache_root() -> pathlib.Path:
    """Where generated modules are kept."""
    explicit = os.environ.get("DEMOGYM_CACHE_DIR")
    if explicit:
        return pathlib.Path(explicit)
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = pathlib.Path(xdg) if xdg else pathlib.Path.home() / ".cache"
    return base / "demogym"


def _protobuf_version() -> str:
    try:
        import google.protobuf
    except ImportError as e:  # pragma: no cover - depends on the system
        raise ImportError(
            "demogym needs the Protobuf runtime: apt-get install python3-protobuf") from e
    return google.protobuf.__version__


def _generate(proto: pathlib.Path, target: pathlib.Path) -> None:
    """Runs protoc into a temp dir next to `target`, then renames it in place."""
    protoc = shutil.which("protoc")
    if protoc is None:
        raise ImportError(
            "demogym needs `protoc` to generate its Protobuf module from " + str(proto) +
            "; install Debian's protobuf-compiler (apt-get install protobuf-compiler)")
    target.parent.mkdir(parents=True, exist_ok=True)
    temp = pathlib.Path(tempfile.mkdtemp(prefix=target.name + ".tmp-", dir=target.parent))
    try:
        # a copy, so that the module's name is always demogym_pb2 whatever the source path
        include = temp / "src"
        include.mkdir()
        shutil.copyfile(proto, include / "demogym.proto")
        out = temp / "out"
        out.mkdir()
        result = subprocess.run(
            [protoc, f"--python_out={out}", f"-I{include}", str(include / "demogym.proto")],
            capture_output=True, text=True, timeout=120)
        if result.returncode != 0:
            raise ImportError(f"protoc failed on {proto}: {result.stderr.strip()}")
        try:
            os.rename(out, target)
        except OSError:
            if not (target / "demogym_pb2.py").exists():  # someone else won the race: fine
                raise
    finally:
        shutil.rmtree(temp, ignore_errors=True)


def _load() -> ModuleType:
    if not PROTO_FILE.is_file():
        raise ImportError(
            f"demogym cannot find its protocol schema {PROTO_FILE}; run it from a checkout "
            "(PYTHONPATH=<repo>/clients/python) or set DEMOGYM_PROTO to proto/demogym.proto")
    text = PROTO_FILE.read_bytes()
    key = hashlib.sha256(text + b"\0protobuf " + _protobuf_version().encode()).hexdigest()[:16]
    target = cache_root() / f"pb2-{key}"
    module_file = target / "demogym_pb2.py"
    if not module_file.is_file():
        try:
            _generate(PROTO_FILE, target)
        except OSError:
            # an unwritable cache: generate into a private temp dir instead
            target = pathlib.Path(tempfile.mkdtemp(prefix="demogym-pb2-")) / "gen"
            _generate(PROTO_FILE, target)
            module_file = target / "demogym_pb2.py"
    spec = importlib.util.spec_from_file_location("demogym.demogym_pb2", module_file)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["demogym.demogym_pb2"] = module
    spec.loader.exec_module(module)
    return module


pb = _load()
