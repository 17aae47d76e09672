"""The import contract of the layers: models and numerics are pure, jobs never reach the
CLI, and each third-party dependency has one home (balancecli/ layout, README)."""

from __future__ import annotations

import ast
from pathlib import Path

import balancecli

PACKAGE = Path(balancecli.__file__).parent
IO_AND_UI = {"click", "yaml", "h5py", "matplotlib", "tqdm", "multiprocessing", "concurrent",
             "distributed", "dask", "threadpoolctl", "markdown"}
ONLY_IN = {"h5py": {"h5io.py"}, "matplotlib": {"plotting.py"},
           "tqdm": {"runner.py"}, "multiprocessing": {"runner.py"}, "click": {"cli.py"},
           "distributed": {"runner.py"}, "dask": {"runner.py"}, "threadpoolctl": {"runner.py"},
           "yaml": {"fields.py", "yamlio.py"}, "markdown": {"report.py"}, "numba": {"kernels.py"}}


def imports(path: Path) -> set[str]:
    """Every module ``path`` imports: third-party top-level names and, for the package's
    own modules, dotted names under ``balancecli`` (relative imports resolved)."""
    tree = ast.parse(path.read_text())
    here = ["balancecli", *path.relative_to(PACKAGE).parent.parts]
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name if a.name.startswith("balancecli") else a.name.split(".")[0]
                      for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level == 0:
                mod = node.module or ""
                names.add(mod if mod.startswith("balancecli") else mod.split(".")[0])
                continue
            base = here[:len(here) - node.level + 1]
            if node.module:
                names.add(".".join(base + node.module.split(".")))
            else:
                names |= {".".join(base + [a.name]) for a in node.names}
    return names


def layer(path: Path) -> str:
    rel = path.relative_to(PACKAGE)
    return rel.parts[0] if len(rel.parts) > 1 else rel.stem


def own(names: set[str]) -> set[str]:
    """The package's own modules among ``names``, as their layer (first part)."""
    return {n.split(".")[1] for n in names if n.startswith("balancecli.")}


FILES = sorted(PACKAGE.rglob("*.py"))


def test_numerics_are_pure():
    """Numerics import no I/O, CLI, plotting, progress or process pools, and no other
    layer: they are generic over the model contract (duck-typed), not bound to a model."""
    for path in FILES:
        if layer(path) == "numerics":
            names = imports(path)
            assert not names & IO_AND_UI, path
            assert own(names) <= {"numerics"}, (path, own(names))


def test_models_import_only_numerical_primitives():
    for path in FILES:
        if layer(path) == "models":
            names = imports(path)
            assert not names & IO_AND_UI, path
            assert own(names) <= {"models", "numerics"}, (path, own(names))


def test_jobs_never_import_the_cli_or_plotting():
    for path in FILES:
        if layer(path) == "jobs":
            assert not own(imports(path)) & {"cli", "plotting", "reports"}, path
            assert not imports(path) & {"click", "matplotlib"}, path


def test_only_the_cli_imports_the_cli():
    for path in FILES:
        if path.name != "cli.py":
            assert "cli" not in own(imports(path)), path


def test_each_dependency_has_one_home():
    for path in FILES:
        for lib, homes in ONLY_IN.items():
            if lib in imports(path):
                assert path.name in homes, f"{path} imports {lib}"


def module_name(path: Path) -> str:
    """balancecli.numerics.roots for .../numerics/roots.py; a package for its __init__."""
    parts = ["balancecli", *path.relative_to(PACKAGE).with_suffix("").parts]
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph() -> dict[str, set[str]]:
    """Each module of the package and the package's modules it imports, anywhere in its
    body (an import inside a function is an edge too: it only hides a circle)."""
    modules = {module_name(p): p for p in FILES}
    graph = {}
    for name, path in modules.items():
        out = set()
        for n in imports(path):
            while n.startswith("balancecli") and n not in modules:  # a name in a module
                n = n.rpartition(".")[0]
            if n.startswith("balancecli") and n != name:
                out.add(n)
        graph[name] = out
    return graph


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            part = []
            while True:
                w = stack.pop()
                part.append(w)
                if w == v:
                    break
            if len(part) > 1:
                out.append(sorted(part))
    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_the_circle_finder_finds_a_circle():
    assert circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert circles({"a": {"b"}, "b": set()}) == []


def test_no_import_circle():
    """The package's modules import each other without a circle, lazy imports included."""
    assert circles(import_graph()) == []
