"""The code a cached result depends on: the package modules that its computation imports.

A cache key holds the SHA-256 of the source of every tmflutter module that the computing function's
module imports, directly or through others, at module level or inside functions — read from the
source (``ast``), so a module added, moved or imported lazily is covered without a hand-kept list.
A changed formula therefore never answers from a stale cache; a comment edit costs a recompute.
Presentation (``tmflutter.present``: plots and progress bars) is left out: it imports nothing of the
science (``tests/test_layout.py``), so it cannot change a number, and editing a plot does not
recompute a study.
"""

from __future__ import annotations

import ast
import hashlib
from functools import lru_cache
from pathlib import Path

from .. import __version__

PACKAGE = "tmflutter"
PACKAGE_DIR = Path(__file__).resolve().parents[1]

# What a result is computed by.  An identification: ``identify`` and the file format its result is
# cached in.  An evaluation: the evaluation function (with the result type whose JSON it caches),
# the cache's reader, and everything an identification depends on (the evaluation's key names the
# identification only by its inputs).
IDENTIFICATION_ENTRIES = ("tmflutter.identify", "tmflutter.io.hdf5")
EVALUATION_ENTRIES = IDENTIFICATION_ENTRIES + ("tmflutter.study.evaluate", "tmflutter.io.cache")
PRESENTATION = "tmflutter.present"


def module_path(name: str, package_dir: Path = PACKAGE_DIR) -> Path:
    """Source file of the package module ``name`` (``tmflutter.x.y``)."""
    parts = name.split(".")[1:]
    base = package_dir.joinpath(*parts)
    return base / "__init__.py" if base.is_dir() else base.with_suffix(".py")


def _resolve(module: str, is_package: bool, node: ast.ImportFrom) -> str:
    if node.level == 0:
        return node.module or ""
    parts = module.split(".")
    base = parts if is_package else parts[:-1]
    base = base[:len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def direct_imports(name: str, package_dir: Path = PACKAGE_DIR) -> set[str]:
    """The package modules that module ``name`` imports anywhere in its source (module level and
    inside functions); ``from . import x`` counts as importing the module ``x``."""
    path = module_path(name, package_dir)
    return set(_imports_in(name, path.read_text(), str(path), str(package_dir)))


@lru_cache(maxsize=4096)
def _imports_in(name: str, source: str, filename: str, package_dir: str) -> frozenset:
    """``direct_imports`` of one version of a module's source (parsed once per process)."""
    tree = ast.parse(source, filename)
    package_dir = Path(package_dir)
    is_package = Path(filename).name == "__init__.py"
    found = set()

    def add(candidate: str) -> None:
        if candidate == PACKAGE or candidate.startswith(PACKAGE + "."):
            found.add(candidate)

    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                add(alias.name)
        elif isinstance(node, ast.ImportFrom):
            target = _resolve(name, is_package, node)
            add(target)
            for alias in node.names:  # a submodule imported by name from its package
                sub = f"{target}.{alias.name}"
                if module_path(sub, package_dir).exists():
                    add(sub)
    found.discard(name)
    # importing a.b.c runs a/__init__ and a/b/__init__ first
    for mod in list(found):
        parts = mod.split(".")
        found.update(".".join(parts[:k]) for k in range(1, len(parts)))
    return frozenset(m for m in found if module_path(m, package_dir).exists())


def imported_closure(entries, package_dir: Path = PACKAGE_DIR) -> tuple[str, ...]:
    """``entries`` and every package module they import, transitively, presentation left out
    (sorted)."""
    seen, todo = set(), list(entries)
    while todo:
        name = todo.pop()
        if name in seen or name == PRESENTATION or name.startswith(PRESENTATION + "."):
            continue
        seen.add(name)
        parts = name.split(".")
        todo.extend(".".join(parts[:k]) for k in range(1, len(parts)))
        todo.extend(direct_imports(name, package_dir) - seen)
    return tuple(sorted(seen))


def fingerprint_of(entries, package_dir: Path = PACKAGE_DIR) -> str:
    """SHA-256 of the software version and the source of ``imported_closure(entries)``."""
    h = hashlib.sha256(__version__.encode())
    for name in imported_closure(entries, package_dir):
        h.update(name.encode())
        h.update(module_path(name, package_dir).read_bytes())
    return h.hexdigest()


@lru_cache(maxsize=4)
def code_fingerprint(entries: tuple[str, ...]) -> str:
    """``fingerprint_of`` this installation's code, once per process."""
    return fingerprint_of(entries)
