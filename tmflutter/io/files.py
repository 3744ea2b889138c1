"""Plain files of the project: atomic writes, text, JSON and TOML, directories, locks.

Every output is written to a temporary name in the target directory and renamed into place, so a
reader never sees a half-written file and an interrupted write leaves nothing behind.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
import tomllib
from contextlib import contextmanager
from pathlib import Path

from ..errors import InputError, one_line, quoted


@contextmanager
def atomic_path(path: str | Path, inputs=()):
    """Yield a temporary path next to ``path``; on success rename it to ``path``, else remove it
    (``check_writable`` first)."""
    path = Path(path)
    check_writable(path, inputs)
    folder = path.parent if str(path.parent) else Path(".")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=folder)
    except OSError as exc:
        raise InputError(f"cannot write {one_line(path)}: {exc.strerror or exc}") from None
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~umask)
        try:
            os.replace(tmp, path)
        except OSError as exc:
            raise InputError(f"cannot write {one_line(path)}: {exc.strerror or exc}") from None
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


# The temporary name of an atomic write adds a dot, a dot and ".part" and eight random characters.
MAX_NAME_BYTES = 255 - 16


def check_writable(path: str | Path, inputs=()) -> None:
    """Refuse, before any work, an output path that cannot or must not be written: no file name, a
    missing or read-only directory, a name too long for the file system, an existing path that is
    not a regular file (a directory, FIFO, device or socket — writing would replace it) or is a
    symbolic link, and any of the command's ``inputs``."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not str(path) or not path.name or path.name in (".", ".."):
        raise InputError(f"cannot write {str(path)!r}: not a file name")
    if len(os.fsencode(path.name)) > MAX_NAME_BYTES:
        raise InputError(f"cannot write {one_line(path.name[:40])}…: the file name is longer than {MAX_NAME_BYTES} "
                         "bytes")
    try:
        path.is_symlink()
    except OSError as exc:
        raise InputError(f"cannot write {one_line(str(path)[:60])}: {exc.strerror or exc}") from None
    if path.is_symlink():
        raise InputError(f"will not write {one_line(path)}: it is a symbolic link (give the path of a regular file or "
                         "a new one)")
    if path.exists() and not path.is_file():
        kind = "a directory" if path.is_dir() else "not a regular file (a FIFO, device or socket)"
        raise InputError(f"will not write {one_line(path)}: it is {kind}")
    for given in inputs:
        try:
            same = given is not None and path.exists() and Path(given).exists() and os.path.samefile(path, given)
        except OSError:  # an input path the file system refuses is no file this could be
            same = False
        if same:
            raise InputError(f"will not write {one_line(path)}: it is an input of this command")
    if not folder.is_dir():
        raise InputError(f"cannot write {one_line(path)}: directory {one_line(folder)} does not exist")
    if not os.access(folder, os.W_OK):
        raise InputError(f"cannot write {one_line(path)}: directory {one_line(folder)} is not writable")
    if path.exists() and (not os.access(path, os.W_OK) or not path.stat().st_mode & 0o222):
        raise InputError(f"will not write {one_line(path)}: it is read-only")  # (even for root, who may)


def same_file(a: str | Path, b: str | Path) -> bool:
    """Whether two paths name one file: the same path once links and ``..`` are resolved, or (both
    existing) the same inode — a hard link too."""
    try:
        if os.path.realpath(a) == os.path.realpath(b):
            return True
        return os.path.exists(a) and os.path.exists(b) and os.path.samefile(a, b)
    except (OSError, ValueError):  # a path the file system refuses is checked, and refused, on its own
        return False


def check_plain_name(name: str, what: str) -> None:
    """Refuse an output name that would not stay a visible file in the output directory: empty, not
    one line of printable text, holding a path separator or ``..``, or starting with a dot (hidden)."""
    separators = {"/", "\\", os.sep} | ({os.altsep} if os.altsep else set())
    reason = ("is empty" if not name
              else "holds a character that is not printable (a newline, a tab …)" if not name.isprintable()
              else "holds a path separator ('/' or '\\')" if any(s in name for s in separators)
              else "holds '..'" if ".." in name
              else "starts with a dot (a hidden file)" if name.startswith(".")
              else f"is longer than {MAX_NAME_BYTES - 8} bytes" if len(os.fsencode(name)) > MAX_NAME_BYTES - 8
              else None)
    if reason:
        raise InputError(f"{what} {quoted(name)} {reason}: give a plain file name (its files are written into the "
                         "output directory)")


def check_directory(path: str | Path) -> None:
    """Refuse, before any work, an output directory that cannot be used: an existing path that is
    not a directory or not writable, or a new one whose nearest existing parent is not a writable
    directory (``created_directory`` makes it)."""
    path = Path(path)
    if not str(path):
        raise InputError("no output directory given")
    try:
        if path.exists():
            if not path.is_dir():
                raise InputError(f"cannot use {one_line(path)} as a directory: a file is in the way")
            if not os.access(path, os.W_OK):
                raise InputError(f"directory {one_line(path)} is not writable")
            return
        parent = path.absolute().parent
        while not parent.exists() and parent != parent.parent:
            parent = parent.parent
    except OSError as exc:
        raise InputError(f"cannot use {one_line(str(path)[:60])} as a directory: {exc.strerror or exc}") from None
    if not parent.is_dir():
        raise InputError(f"cannot create directory {one_line(path)}: {one_line(parent)} is not a directory")
    if not os.access(parent, os.W_OK):
        raise InputError(f"cannot create directory {one_line(path)}: {one_line(parent)} is not writable")


@contextmanager
def created_directory(path: str | Path):
    """``ensure_directory(path)`` for the body; if the body fails, the directories this call created
    are removed again (they hold only what the body wrote, which its atomic writes have removed)."""
    path = Path(path)
    new, p = [], path.absolute()
    while not p.exists() and not p.is_symlink() and p != p.parent:
        new.append(p)
        p = p.parent
    out = ensure_directory(path)
    try:
        yield out
    except BaseException:
        for folder in new:  # the deepest first; one that is not empty stays, and so do its parents
            try:
                folder.rmdir()
            except OSError:
                break
        raise


def write_text(path: str | Path, text: str) -> None:
    """Write a text file atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)



def save_figure(fig_or_axes, path: str | Path) -> None:
    """Save the matplotlib figure that owns ``fig_or_axes`` (a figure, an axes or an array of
    axes) atomically, in the format of the file's suffix, and close it."""
    import matplotlib.pyplot as plt
    import numpy as np
    fig = fig_or_axes if hasattr(fig_or_axes, "savefig") else np.ravel(fig_or_axes)[0].figure
    suffix = Path(path).suffix.lstrip(".").lower() or "png"
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=150, format=suffix)
    plt.close(fig)


# Input text files (TOML) are small: a propeller file is 3 kB.
MAX_INPUT_BYTES = 10_000_000


def check_readable(path: str | Path) -> Path:
    """An input path that names a regular file of at most ``MAX_INPUT_BYTES`` (a device or FIFO would
    be read without end), or an ``InputError`` naming it."""
    if not str(path):
        raise InputError("no file name given")
    path = Path(path)
    try:
        if not path.exists():
            raise InputError(f"file not found: {one_line(path)}")
        if path.is_dir():
            raise InputError(f"{one_line(path)} is a directory, not a file")
        if not path.is_file():
            raise InputError(f"{one_line(path)} is not a regular file (a FIFO, device or socket)")
        size = path.stat().st_size
    except OSError as exc:
        raise InputError(f"cannot read {one_line(str(path)[:60])}: {exc.strerror or exc}") from None
    if size > MAX_INPUT_BYTES:
        raise InputError(f"{one_line(path)} holds {size} bytes: not an input file of tmflutter (at most "
                         f"{MAX_INPUT_BYTES})")
    return path


def read_text(path: str | Path) -> str:
    """The text of a file, or an ``InputError`` naming the file."""
    path = check_readable(path)
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"file not found: {one_line(path)}") from None
    except IsADirectoryError:
        raise InputError(f"{one_line(path)} is a directory, not a text file") from None
    except UnicodeDecodeError:
        raise InputError(f"{one_line(path)} is not a text file") from None
    except OSError as exc:
        raise InputError(f"cannot read {one_line(path)}: {exc.strerror or exc}") from None


def read_toml(path: str | Path) -> dict:
    """The parsed TOML file, or an ``InputError`` naming the file and what is wrong with it."""
    text = read_text(path)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{one_line(path)} is not valid TOML: {exc}") from None
    except RecursionError:
        raise InputError(f"{one_line(path)} nests its arrays or tables too deeply") from None
    except ValueError as exc:  # e.g. an integer of more digits than Python converts
        reason = "it holds an integer of more than 4300 digits" if "digits" in str(exc) else \
            " ".join(str(exc).split())[:200]
        raise InputError(f"{one_line(path)} is not valid TOML: {reason}") from None


def ensure_directory(path: str | Path) -> Path:
    """Create ``path`` (and parents) if needed; refuse a path that is a file or not writable."""
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise InputError(f"cannot use {one_line(path)} as a directory: a file is in the way") from None
    except OSError as exc:
        raise InputError(f"cannot create directory {one_line(path)}: {exc.strerror or exc}") from None
    if not os.access(path, os.W_OK):
        raise InputError(f"directory {one_line(path)} is not writable")
    return path


def remove_partial_files(folder: str | Path) -> int:
    """Remove the temporary files of writes that a killed process left in ``folder``; returns how
    many (a finished write has renamed its file, so these were never complete)."""
    n = 0
    for tmp in Path(folder).glob(".*.part"):
        try:
            tmp.unlink()
            n += 1
        except FileNotFoundError:
            pass
    return n


def write_json(path: str | Path, data) -> None:
    """Write a JSON file atomically (strict JSON: a non-finite number is refused, not written as NaN)."""
    try:
        text = json.dumps(data, indent=1, sort_keys=True, allow_nan=False)
    except ValueError:
        raise InputError(f"will not write {one_line(path)}: the data hold a non-finite number") from None
    write_text(path, text + "\n")


def file_sha256(path: str | Path) -> str:
    """SHA-256 of a file's bytes (the identity of a model file in cache keys)."""
    h = hashlib.sha256()
    try:
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
    except OSError as exc:
        raise InputError(f"cannot read {one_line(path)}: {exc.strerror or exc}") from None
    return h.hexdigest()


@contextmanager
def directory_lock(folder: str | Path):
    """Hold an exclusive lock on ``folder`` (a ``.tmflutter.lock`` file in it) for one study at a
    time; refuse at once if another process holds it."""
    try:
        import fcntl
    except ImportError:  # no advisory locks on this platform: go without
        yield
        return
    path = Path(folder) / ".tmflutter.lock"
    try:
        handle = open(path, "a")
    except OSError as exc:
        raise InputError(f"cannot lock {one_line(folder)}: {exc.strerror or exc}") from None
    try:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise InputError(f"another tmflutter study is running in {one_line(folder)}: wait for it or use another "
                             "directory") from None
        yield
    finally:
        handle.close()
