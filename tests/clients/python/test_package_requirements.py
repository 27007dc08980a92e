"""clients/python/pyproject.toml names what the package imports: every
third-party module a core module imports when it is loaded is a dependency,
every one demogym.report imports is a dependency or in the `report` extra
(pip install './clients/python[report]' brings matplotlib), and each extra
names a module the package imports. Read from the source with ast; the
installed metadata is checked by tests/packaging/python_install_check.py."""
import ast
import os
import pathlib
import re
import subprocess
import sys
import textwrap
import tomllib
from typing import Dict, Set

ROOT = pathlib.Path(__file__).resolve().parents[3] / "clients" / "python"
PACKAGE = ROOT / "demogym"
# import name -> distribution name, where they differ
DISTRIBUTION = {"zmq": "pyzmq", "google": "protobuf", "PIL": "pillow"}


def project() -> Dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]


def requirement_names(requirements) -> Set[str]:
    return {re.match(r"[A-Za-z0-9_.-]+", r).group(0).lower() for r in requirements}


def third_party(tree: ast.AST, at_load_only: bool) -> Set[str]:
    """Distribution names of the non-stdlib, non-demogym top-level modules
    imported in `tree`; at_load_only: only the imports that run when the
    module is loaded (not inside a function or a try block)."""
    found: Set[str] = set()

    def visit(node: ast.AST) -> None:
        for child in ast.iter_child_nodes(node):
            if at_load_only and isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef,
                                                   ast.Lambda, ast.Try)):
                continue
            names = []
            if isinstance(child, ast.Import):
                names = [a.name for a in child.names]
            elif isinstance(child, ast.ImportFrom) and not child.level and child.module:
                names = [child.module]
            for name in names:
                top = name.split(".")[0]
                if top != "demogym" and top not in sys.stdlib_module_names:
                    found.add(DISTRIBUTION.get(top, top).lower())
            visit(child)

    visit(tree)
    return found


def trees(part: str = ""):
    for path in sorted((PACKAGE / part).rglob("*.py")):
        yield path, ast.parse(path.read_text(), str(path))


def test_the_report_extra_brings_what_the_report_imports():
    meta = project()
    dependencies = requirement_names(meta["dependencies"])
    extras = {k: requirement_names(v) for k, v in meta["optional-dependencies"].items()}
    assert extras["report"] == {"matplotlib"}
    assert "matplotlib" not in dependencies  # a plain install stays without it
    for path, tree in trees("report"):
        missing = third_party(tree, at_load_only=False) - dependencies - extras["report"]
        assert not missing, f"{path.relative_to(ROOT)} imports {missing}, which neither " \
            "dependencies nor the report extra lists"


def test_core_modules_load_with_the_dependencies_alone():
    meta = project()
    dependencies = requirement_names(meta["dependencies"])
    for path, tree in trees():
        if path.relative_to(PACKAGE).parts[0] == "report":
            continue
        missing = third_party(tree, at_load_only=True) - dependencies
        assert not missing, f"{path.relative_to(ROOT)} imports {missing} when loaded; make it " \
            "a dependency or import it where it is used"


def test_every_extra_names_a_module_the_package_imports():
    imported: Set[str] = set()
    for _, tree in trees():
        imported |= third_party(tree, at_load_only=False)
    for extra, names in project()["optional-dependencies"].items():
        assert requirement_names(names) <= imported, f"extra {extra!r}: {names}"


def test_the_walker_sees_imports_at_load_and_inside_functions():
    tree = ast.parse("import numpy\nimport zmq.sugar\nfrom demogym import x\n"
                     "def f():\n    import matplotlib.pyplot\n"
                     "try:\n    import gymnasium\nexcept ImportError:\n    pass\n")
    assert third_party(tree, at_load_only=True) == {"numpy", "pyzmq"}
    assert third_party(tree, at_load_only=False) == {"numpy", "pyzmq", "matplotlib",
                                                     "gymnasium"}


def test_without_matplotlib_the_report_names_the_extra():
    """A Python where matplotlib cannot be imported: `import demogym` works, and
    demogym.report's error says how to get it."""
    code = textwrap.dedent("""
        import sys
        sys.modules["matplotlib"] = None  # as if it were not installed
        import demogym
        try:
            import demogym.report
        except ImportError as e:
            print(e)
        """)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60, env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert done.returncode == 0, done.stderr
    assert "demogym.report draws with matplotlib" in done.stdout
    assert "pip install './clients/python[report]'" in done.stdout
