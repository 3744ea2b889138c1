"""The models that ship with tmflutter (package data): propellers with their variants, the pylon
model, the aircraft parameter files and the aircraft models built from them.

They live in the repository's ``propeller_models/`` and ``aircraft/`` directories, which are installed
as the packages ``tmflutter.propeller_models`` and ``tmflutter.aircraft_models``, so every command finds
them from any working directory, editable install or not.  A shipped model is named by its file name
without the suffix (``g5``, ``pylon``, ``generic_turboprop``), wherever a file path is accepted; a file
of that exact name in the working directory wins.  Which kind a shipped TOML file is, is read from
its top-level table (``[propeller]``, ``[pylon]``, ``[aircraft]``), so a name never resolves to a file
of another kind.
"""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path

from ..errors import InputError

# kind → (package, repository directory, suffix, top-level table that marks a TOML file of the kind,
# what it is called in messages)
KINDS = {
    "propeller": ("tmflutter.propeller_models", "propeller_models", ".toml", "propeller", "propeller"),
    "pylon": ("tmflutter.aircraft_models", "aircraft", ".toml", "pylon", "pylon model"),
    "aircraft parameters": ("tmflutter.aircraft_models", "aircraft", ".toml", "aircraft", "aircraft parameter file"),
    "aircraft model": ("tmflutter.aircraft_models", "aircraft", ".h5", None, "aircraft model"),
}
DEFAULTS = {"propeller": "g5", "pylon": "pylon", "aircraft parameters": "generic_turboprop",
            "aircraft model": "generic_turboprop"}


def shipped_directory(kind: str) -> Path:
    """The installed directory of the shipped models of ``kind`` (in a checkout that is on the path
    but not installed, the repository's directory)."""
    package, folder = KINDS[kind][:2]
    try:
        return Path(str(resources.files(package)))
    except ModuleNotFoundError:
        checkout = Path(__file__).resolve().parents[2] / folder
        if checkout.is_dir():
            return checkout
        raise InputError(f"the shipped models ({package}) are not installed: install tmflutter again "
                         "(pip install -e . in the checkout)") from None


def _is_file(path: Path) -> bool:
    try:
        return path.is_file()
    except OSError:  # e.g. a name too long for the file system: no file of that name
        return False


def _is_kind(path: Path, kind: str) -> bool:
    suffix, marker = KINDS[kind][2], KINDS[kind][3]
    if path.suffix != suffix or not _is_file(path):
        return False
    if marker is None:
        return True
    try:
        with open(path, "rb") as fh:
            return marker in tomllib.load(fh)
    except (OSError, ValueError):
        return False


def shipped_files() -> list[Path]:
    """Every file of the shipped models (an output may never be one of them)."""
    folders = {shipped_directory(kind) for kind in KINDS}
    return sorted(p for folder in folders for p in folder.iterdir() if p.is_file())


def shipped_names(kind: str) -> list[str]:
    """Names of the shipped models of ``kind``."""
    return sorted(p.stem for p in shipped_directory(kind).iterdir() if _is_kind(p, kind))


def is_name(given: str | Path) -> bool:
    """A bare model name (no directory part, no suffix) rather than a file path."""
    text = str(given)
    return bool(text) and "/" not in text and "\\" not in text and Path(text).suffix == ""


def locate(given: str | Path | None, kind: str) -> Path:
    """The file meant by ``given``: a path as given; a bare name (``g5``) that is no file here, the
    shipped model of that name; None, the shipped default of ``kind`` (whatever the working
    directory holds).  A path that does not exist is returned as given, for the reader to report."""
    if given is not None:
        path = Path(given)
        if not is_name(given) or _is_file(path):
            return path
    name = DEFAULTS[kind] if given is None else str(given)
    shipped = shipped_directory(kind) / f"{name}{KINDS[kind][2]}"
    if _is_kind(shipped, kind):
        return shipped
    what = KINDS[kind][4]
    names = ", ".join(shipped_names(kind)) or "none"
    raise InputError(f"no {what} file {name!r} here and no shipped {what} of that name (shipped: {names})")
