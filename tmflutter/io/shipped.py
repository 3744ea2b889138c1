"""The models that ship with tmflutter (package data): propellers and their variants, the pylon
model, the aircraft parameter files and the aircraft models built from them.

They live in the repository's ``propeller_models/`` and ``aircraft/`` directories, which are installed
as the packages ``tmflutter.propeller_models`` and ``tmflutter.aircraft_models``, so every command finds
them from any working directory, editable install or not.  A shipped model is named by its file name
without the suffix (``g5``, ``pylon``, ``generic_turboprop``), wherever a file path is accepted.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from ..errors import InputError

# kind → (package, suffix, what it is called in messages)
KINDS = {
    "propeller": ("tmflutter.propeller_models", ".toml", "propeller"),
    "variants": ("tmflutter.propeller_models", ".toml", "variants file"),
    "pylon": ("tmflutter.aircraft_models", ".toml", "pylon model"),
    "aircraft parameters": ("tmflutter.aircraft_models", ".toml", "aircraft parameter file"),
    "aircraft model": ("tmflutter.aircraft_models", ".h5", "aircraft model"),
}
DEFAULTS = {"propeller": "g5", "pylon": "pylon", "aircraft parameters": "generic_turboprop",
            "aircraft model": "generic_turboprop"}


def shipped_directory(kind: str) -> Path:
    """The installed directory of the shipped models of ``kind``."""
    package = KINDS[kind][0]
    return Path(str(resources.files(package)))


def shipped_names(kind: str) -> list[str]:
    """Names of the shipped models of ``kind``."""
    suffix = KINDS[kind][1]
    return sorted(p.stem for p in shipped_directory(kind).iterdir() if p.suffix == suffix)


def is_name(given: str | Path) -> bool:
    """A bare model name (no directory part, no suffix) rather than a file path."""
    text = str(given)
    return bool(text) and "/" not in text and "\\" not in text and Path(text).suffix == ""


def locate(given: str | Path | None, kind: str) -> Path:
    """The file meant by ``given``: a path as given; a bare name (``g5``) that is no file here, the
    shipped model of that name; None, the shipped default of ``kind``.  A path that does not exist
    is returned as given, for the reader to report as missing."""
    if given is None:
        given = DEFAULTS[kind]
    path = Path(given)
    if path.is_file() or not is_name(given):
        return path
    package, suffix, what = KINDS[kind]
    shipped = shipped_directory(kind) / f"{given}{suffix}"
    if shipped.is_file():
        return shipped
    names = ", ".join(shipped_names(kind)) or "none"
    raise InputError(f"no {what} file {str(given)!r} here and no shipped {what} of that name (shipped: {names})")
