"""The numerics are pure: no I/O, CLI, plotting, progress or process-pool imports."""

from __future__ import annotations

import ast
from pathlib import Path

import balancecli

PACKAGE = Path(balancecli.__file__).parent
NUMERICS = ("roots.py", "generator.py", "dcurves.py", "models.py", "api.py", "normal_form.py",
            "stabilisability.py", "dde.py", "orbits.py")
FORBIDDEN = {"click", "yaml", "h5py", "matplotlib", "tqdm", "multiprocessing", "concurrent",
             "distributed", "dask", "threadpoolctl"}
ONLY_IN = {"h5py": {"h5io.py", "cli.py"}, "matplotlib": {"plotting.py"},
           "tqdm": {"runner.py"}, "multiprocessing": {"runner.py"}, "click": {"cli.py"},
           "distributed": {"runner.py"}, "dask": {"runner.py"}, "threadpoolctl": {"runner.py"}}


def imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module.split(".")[0])
    return names


def test_numerics_import_no_io():
    for name in NUMERICS:
        assert not imports(PACKAGE / name) & FORBIDDEN, name


def test_each_dependency_has_one_home():
    for path in PACKAGE.glob("*.py"):
        for lib, homes in ONLY_IN.items():
            if lib in imports(path):
                assert path.name in homes, f"{path.name} imports {lib}"
