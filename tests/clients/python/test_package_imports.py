"""The Python package's import graph (docs/design.md §1.1, §3.8): no import
cycle between its modules, no import up a floor, and `import demogym` loads
neither h5py nor matplotlib nor pyzmq nor Protobuf (nor data/ and learning/,
whose names load on first use; pyzmq and Protobuf with the first Client).

The graph is read from the source with ast, every import statement of every
module (also the ones inside functions: a lazy import is still a
dependency), relative and absolute, resolved to the package's own modules:
`from demogym.x import y` is an edge to the module demogym.x.y when y is
one, else to demogym.x. Importing a submodule runs its parent packages'
__init__ too, but that is not counted (every module would then depend on
demogym/__init__.py)."""
import ast
import os
import pathlib
import subprocess
import sys
from typing import Dict, Iterable, List, Set

PACKAGE = pathlib.Path(__file__).resolve().parents[3] / "clients" / "python" / "demogym"

def module_names(root: pathlib.Path) -> Dict[str, pathlib.Path]:
    """Dotted module name -> file, for every .py under `root` (a package)."""
    names = {}
    for path in sorted(root.rglob("*.py")):
        parts = list(path.relative_to(root.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        names[".".join(parts)] = path
    return names


def imports_of(name: str, path: pathlib.Path, known: Iterable[str]) -> Set[str]:
    """The package modules that module `name` (at `path`) imports."""
    known = set(known)
    is_package = path.name == "__init__.py"
    here = name if is_package else name.rpartition(".")[0]
    found: Set[str] = set()

    def add(target: str) -> None:
        # the deepest known module that `target` names (a.b.c -> a.b when c is a name in a.b)
        while target and target not in known:
            target = target.rpartition(".")[0]
        if target and target != name:
            found.add(target)

    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                add(alias.name)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base_parts = here.split(".")
                base_parts = base_parts[:len(base_parts) - (node.level - 1)]
                base = ".".join(base_parts + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            for alias in node.names:
                full = f"{base}.{alias.name}"
                add(full if full in known else base)
    return found


def import_cycles(graph: Dict[str, Set[str]]) -> List[List[str]]:
    """The strongly connected components with more than one module (or a
    module importing itself), each sorted (Tarjan's algorithm)."""
    index: Dict[str, int] = {}
    low: Dict[str, int] = {}
    stack: List[str] = []
    on_stack: Set[str] = set()
    cycles: List[List[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1 or v in graph.get(v, ()):
                cycles.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return cycles


def package_graph(root: pathlib.Path) -> Dict[str, Set[str]]:
    names = module_names(root)
    return {name: imports_of(name, path, names) for name, path in names.items()}


def test_the_walker_finds_a_cycle_through_a_lazy_relative_import(tmp_path):
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("from pkg.a import f\n")
    (pkg / "a.py").write_text("from pkg.sub import b\n\ndef f():\n    return b\n")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "sub" / "b.py").write_text("def g():\n    from .. import a  # lazy\n    return a\n")
    (pkg / "c.py").write_text("import pkg.sub.b\nfrom pkg.a import f\n")
    graph = package_graph(pkg)
    assert graph["pkg"] == {"pkg.a"}
    assert graph["pkg.c"] == {"pkg.sub.b", "pkg.a"}
    assert import_cycles(graph) == [["pkg.a", "pkg.sub.b"]]


def test_the_package_has_no_import_cycle():
    graph = package_graph(PACKAGE)
    assert {"demogym.data.datasets", "demogym.learning.policies", "demogym.client"} <= set(graph)
    cycles = {frozenset(c) for c in import_cycles(graph)}
    found = sorted(sorted(c) for c in cycles)
    assert not found, f"import cycles in clients/python/demogym: {found}"


# The package's floors (docs/design.md §1.1): a module imports only from its
# own floor and the ones below; demogym/__init__.py, the facade, is above all.
# The core is every top-level module and render/ (an env's frames).
FLOORS = ("core", "demogym.data", "demogym.learning", ("demogym.benchmark", "demogym.report"))


def floor_of(module: str) -> int:
    for level, names in enumerate(FLOORS):
        for prefix in (names if isinstance(names, tuple) else (names,)):
            if module == prefix or module.startswith(prefix + "."):
                return level
    return 0  # the core


def test_no_import_runs_up_a_floor():
    graph = package_graph(PACKAGE)
    upward = sorted(f"{m} -> {t}" for m, targets in graph.items() if m != "demogym"
                    for t in targets if floor_of(t) > floor_of(m))
    assert not upward, f"imports that run up a floor: {upward}"


def test_data_and_learning_take_no_private_name_from_another_module():
    """`from demogym.x import _name` in demogym/data and demogym/learning: a
    helper two modules share has one public home."""
    names = module_names(PACKAGE)
    offenders = []
    for name, path in names.items():
        if not name.startswith(("demogym.data", "demogym.learning")):
            continue
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.ImportFrom) and node.module in names and \
                    node.module != name:
                private = [a.name for a in node.names if a.name.startswith("_") and
                           f"{node.module}.{a.name}" not in names]
                if private:
                    offenders.append(f"{name} takes {private} from {node.module}")
    assert not offenders, offenders


def _modules_after(code: str) -> str:
    """What `code` prints, run in a fresh interpreter on the checkout's package."""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60, env=dict(os.environ, PYTHONPATH=str(PACKAGE.parent)))
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def test_import_demogym_loads_neither_h5py_nor_matplotlib_nor_zmq_nor_protobuf():
    heavy = ("print(','.join(m for m in ('h5py', 'matplotlib', 'zmq', 'google.protobuf') "
             "if m in sys.modules))")
    assert _modules_after("import sys, demogym\n" + heavy) == ""
    # the check sees them where they are meant to be loaded: pyzmq and Protobuf with the
    # first Client (it connects without a server listening), matplotlib with the report
    report = _modules_after("import sys, demogym.report\n" + heavy).split(",")
    assert "matplotlib" in report and "h5py" not in report
    client = "demogym.Client('tcp://127.0.0.1:9', timeout_s=0.1).close()\n"
    assert _modules_after("import sys, demogym\n" + client + heavy) == "zmq,google.protobuf"


def test_data_and_learning_load_on_first_use_and_every_export_resolves():
    code = ("import sys, demogym\n"
            "print(sorted(m for m in sys.modules if m.startswith(('demogym.data', "
            "'demogym.learning'))))\n"
            "from demogym import *\n"
            "missing = [n for n in demogym.__all__ if n not in globals()]\n"
            "print(missing, demogym.dagger.__module__, demogym.sysid.__name__, "
            "demogym.Episode is demogym.data.datasets.Episode)")
    first, second = _modules_after(code).splitlines()
    assert first == "[]"
    assert second == "[] demogym.learning.dagger demogym.learning.sysid True"
