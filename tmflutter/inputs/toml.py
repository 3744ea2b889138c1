"""Reading TOML input tables: typed getters that name the field and the file on error, and a
final check that no unknown (e.g. misspelled) field is left over."""

from __future__ import annotations

import difflib
import math
from contextlib import contextmanager
from typing import Any

from ..errors import InputError, one_line, quoted

MISSING = object()


class TomlTable:
    """One TOML table being read: typed getters that name the field and file on error,
    and a final check that no unknown (e.g. misspelled) field is left over."""

    def __init__(self, data: Any, source: str, path: tuple[str, ...] = ()):
        self.source = source
        self.path = path
        if not isinstance(data, dict):
            raise InputError(f"{self.where} must be a table")
        self.data = dict(data)
        self.used: set[str] = set()

    @property
    def where(self) -> str:
        return one_line(f"[{'.'.join(self.path)}] of {self.source}" if self.path else self.source)

    def _raw(self, key: str, default: Any) -> Any:
        self.used.add(key)
        if key in self.data:
            return self.data[key]
        if default is MISSING:
            close = difflib.get_close_matches(key, [k for k in self.data if isinstance(k, str)], n=1)
            hint = f" (found {quoted(close[0], 60)}: misspelled?)" if close else ""
            raise InputError(f"missing field '{key}' in {self.where}{hint}")
        return default

    def number(self, key: str, default: Any = MISSING) -> float:
        value = self._raw(key, default)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(f"field '{key}' in {self.where} must be a number, got {_short(value)}")
        try:
            value = float(value)
        except OverflowError:  # an integer beyond any float
            value = math.inf
        if not math.isfinite(value):
            raise InputError(f"field '{key}' in {self.where} must be finite, got {_short(value)}")
        return value

    def numbers(self, key: str, default: Any = MISSING) -> tuple[float, ...]:
        """A list of finite numbers (no bools, strings or nested lists)."""
        value = self._raw(key, default)
        if not isinstance(value, list):
            raise InputError(f"field '{key}' in {self.where} must be a list of numbers, got {_short(value)}")
        out = []
        for x in value:
            if isinstance(x, bool) or not isinstance(x, (int, float)):
                raise InputError(f"field '{key}' in {self.where} must be a list of numbers, got an element {_short(x)}")
            try:
                x = float(x)
            except OverflowError:
                x = math.inf
            if not math.isfinite(x):
                raise InputError(f"field '{key}' in {self.where} must hold finite numbers, got {x}")
            out.append(x)
        return tuple(out)

    def integer(self, key: str, default: Any = MISSING) -> int:
        value = self._raw(key, default)
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(f"field '{key}' in {self.where} must be an integer, got {_short(value)}")
        if abs(value) > 10**9:
            raise InputError(f"field '{key}' in {self.where} is out of range: {_short(value)}")
        return value

    def string(self, key: str, default: Any = MISSING) -> str:
        value = self._raw(key, default)
        if not isinstance(value, str):
            raise InputError(f"field '{key}' in {self.where} must be a string, got {_short(value)}")
        return value

    def table(self, key: str) -> "TomlTable":
        return TomlTable(self._raw(key, MISSING), self.source, self.path + (key,))

    def optional_table(self, key: str) -> "TomlTable | None":
        self.used.add(key)
        return self.table(key) if key in self.data else None

    def raw(self, key: str, default: Any = MISSING) -> Any:
        return self._raw(key, default)

    def finish(self) -> None:
        unknown = [k for k in self.data if k not in self.used]
        if unknown:
            key = unknown[0]
            close = difflib.get_close_matches(key, sorted(self.used), n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise InputError(f"unknown field {quoted(key, 60)} in {self.where}{hint}")



def _short(value: Any) -> str:
    """A value for an error line: its repr, cut to 60 characters (a 5000-digit number, a long
    nested list)."""
    try:
        text = repr(value)
    except ValueError:  # an integer too long to print
        text = f"an integer of more than {4300} digits"
    return text if len(text) <= 60 else text[:57] + "..."


def check_positive(value: float, name: str) -> None:
    """Refuse a value that is not positive and finite, naming the field ``name``."""
    if not (math.isfinite(value) and value > 0.0):
        raise InputError(f"{name} must be positive and finite, got {value}")


def check_finite(value: float, name: str) -> None:
    """Refuse a non-finite value, naming the field ``name``."""
    if not math.isfinite(value):
        raise InputError(f"{name} must be finite, got {value}")


@contextmanager
def name_errors_by_file(source: str):
    """Prefix an input error with the file it came from, unless the message names it already."""
    try:
        yield
    except InputError as exc:
        if source in str(exc):
            raise
        raise InputError(f"{source}: {exc}") from None

