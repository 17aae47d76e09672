"""The example configs and the docs with the errata, as shipped in the package.

A wheel carries the checkout's ``configs/`` and ``docs/`` here, as the subpackages
``balancecli.examples.configs`` and ``balancecli.examples.docs`` (setup.py maps them, no
copy is kept in git). :func:`write_examples` writes them into a folder of the user's
choice, laid out as the checkout is, so that the configs run there and ``balance
report`` finds its configs/ and the errata (docs/deviations.md).
"""

from __future__ import annotations

import os
from importlib.resources import files
from importlib.resources.abc import Traversable
from pathlib import Path

from ..config import ConfigError

FOLDERS = {"configs": ".yaml", "docs": ".md"}
"""The shipped folders and the kind of file each holds."""


def shipped(folder: str) -> Traversable:
    """The shipped folder ``folder`` (a key of FOLDERS): inside the installed package,
    or the checkout's own in an editable install (whose import hook cannot import a
    folder without ``__init__.py`` below a package, so the mapping does not reach it)."""
    inside = files(__name__) / folder
    return inside if inside.is_dir() else Path(__file__).resolve().parents[2] / folder


def example_files() -> dict[str, Traversable]:
    """Every shipped file by its path in the folder it is written to
    (``configs/zhang2018/fig3.yaml``, ``docs/deviations.md``, ...)."""
    out: dict[str, Traversable] = {}

    def walk(node: Traversable, rel: str, suffix: str) -> None:
        for child in sorted(node.iterdir(), key=lambda c: c.name):
            if child.is_dir():
                walk(child, f"{rel}/{child.name}", suffix)
            elif child.name.endswith(suffix):
                out[f"{rel}/{child.name}"] = child

    for folder, suffix in FOLDERS.items():
        walk(shipped(folder), folder, suffix)
    return out


def write_examples(folder: str | os.PathLike, force: bool = False) -> list[Path]:
    """Write every example config and doc into ``folder`` (made if missing) and return
    the paths written. Nothing is written if a file would be replaced and ``force`` is
    false (``ConfigError`` naming DIR), nor into an empty name (which a ``Path`` reads as
    the current folder: a variable left unset, not a choice); an unwritable folder raises
    ``OSError``."""
    name = os.fspath(folder)
    if not name.strip():
        raise ConfigError("DIR", f"is {'blank' if name else 'empty'}; give the folder to "
                                 f"write the examples into (e.g. balance-examples, or . for "
                                 f"the current one)")
    root = Path(folder)
    sources = example_files()
    targets = {rel: root / rel for rel in sources}
    if root.exists() and not root.is_dir():
        raise ConfigError("DIR", f"{root} is a file, not a folder")
    existing = [p for p in targets.values() if p.exists()]
    if existing and not force:
        raise ConfigError("DIR", f"{len(existing)} of the {len(targets)} example files exist "
                                 f"already in {root} (e.g. {existing[0]}); --force replaces "
                                 f"them")
    for rel, target in targets.items():
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes(sources[rel].read_bytes())
    return list(targets.values())
