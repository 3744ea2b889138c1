"""The study cache's entries: identifications (transfer-matrix files) and evaluations (JSON), each
valid only for the inputs key it was written under."""

from __future__ import annotations

import json
from pathlib import Path

from ..errors import FileFormatError
from ..transfer_matrix import TransferMatrix
from .hdf5 import read_transfer_matrix


def read_cached_transfer_matrix(path: str | Path, key: str) -> TransferMatrix | None:
    """A cached identification if ``path`` holds a readable one made from the inputs ``key``;
    None otherwise (missing, damaged or stale entries are recomputed and overwritten)."""
    if not Path(path).exists():
        return None
    try:
        tm = read_transfer_matrix(path)
    except FileFormatError:
        return None
    return tm if tm.inputs_sha256 == key else None


def read_cached_result(path: str | Path, key: str) -> dict | None:
    """A cached evaluation (the JSON written by the study) for the inputs ``key``, or None."""
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or data.get("key") != key or not isinstance(data.get("result"), dict):
        return None
    return data["result"]

