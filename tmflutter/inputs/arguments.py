"""The command line's argument types: text → a checked value, or one line saying what is wrong
(``argparse.ArgumentTypeError``).  The commands (``tmflutter.cli``) and the study kinds' own options
(``tmflutter.study.kinds``) take them from here."""

from __future__ import annotations

import argparse
import math
import os

import numpy as np


def quoted(text: str) -> str:
    """An argument for an error line, cut to 40 characters."""
    return repr(text) if len(text) <= 40 else repr(text[:37] + "...")


def number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{quoted(text)} is not a number") from None


def positive_float(text: str) -> float:
    value = number(text)
    if not (value > 0.0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"{quoted(text)} must be positive and finite")
    return value


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:  # not an integer, or more digits than Python converts
        raise argparse.ArgumentTypeError(f"{quoted(text)} is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{quoted(text)} must be at least 1")
    return value


def collective_deg(text: str) -> float:
    value = number(text)
    if not -90.0 <= value <= 90.0:
        raise argparse.ArgumentTypeError(f"{quoted(text)} must be an angle between -90 and 90 degrees")
    return value


def support_frequency(text: str) -> float:
    value = positive_float(text)
    if value < 1e-3:
        raise argparse.ArgumentTypeError(f"{quoted(text)} Hz is not a nacelle support frequency (at least 0.001 Hz)")
    if value > 1000.0:
        raise argparse.ArgumentTypeError(f"{quoted(text)} Hz is not a nacelle support frequency (at most 1000 Hz)")
    return value


def cpu_count() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def jobs(text: str) -> int:
    """Worker processes: at least 1, at most one per CPU of this machine (more only share the
    cores and multiply the memory)."""
    value = positive_int(text)
    if value > cpu_count():
        raise argparse.ArgumentTypeError(f"{value} worker processes exceed the {cpu_count()} CPUs of this machine")
    return value


def mode_count(text: str) -> int:
    value = positive_int(text)
    if value > 100:
        raise argparse.ArgumentTypeError(f"{value} modes: at most 100 (the blade's hinge chain has fewer)")
    return value


def grid_id(text: str) -> int:
    value = positive_int(text)
    if value > 99_999_999:
        raise argparse.ArgumentTypeError(f"Nastran identification numbers have at most 8 digits, got {value}")
    return value


def nacelle_scale(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (math.isfinite(value) and 0.0 < value <= 100.0):
        raise argparse.ArgumentTypeError(f"the nacelle stiffness scale must lie in (0, 100], got {text}")
    return value


def items(text: str, what: str) -> list[str]:
    """The comma-separated items of ``text``, each once: an empty item (``a,,b``, a trailing comma,
    nothing at all) or a repeated one is refused (one line)."""
    parts = [x.strip() for x in text.split(",")]
    if not text.strip() or any(not x for x in parts):
        raise argparse.ArgumentTypeError(f"{quoted(text)} is not a comma-separated list of {what}: an item is empty")
    seen = set()
    for x in parts:
        if x in seen:
            raise argparse.ArgumentTypeError(f"{quoted(text)} lists {quoted(x)} twice: each {what[:-1]} once")
        seen.add(x)
    return parts


def number_list(check, what: str):
    """A type: comma-separated numbers, each once and each passed through ``check`` (one line if not)."""
    def parse(text: str) -> tuple:
        values = []
        for x in items(text, "numbers"):
            try:
                values.append(float(x))
            except ValueError:
                raise argparse.ArgumentTypeError(f"{quoted(x)} in {quoted(text)} is not a number") from None
        if len(set(values)) != len(values):
            raise argparse.ArgumentTypeError(f"{quoted(text)} lists a number twice: each once")
        for v in values:
            if not check(v):
                raise argparse.ArgumentTypeError(f"{what}, got {v:g}")
        return tuple(values)
    return parse


def pairs(text: str) -> tuple:
    """``A:B,C:D`` → ((A, B), (C, D)); the names are checked against Table 1 by the study."""
    out = []
    for item in items(text, "pairs"):
        parts = item.split(":")
        if len(parts) != 2 or not all(p.strip() for p in parts):
            raise argparse.ArgumentTypeError(f"{quoted(item)} is not a pair NAME:NAME (e.g. sweep:GJ)")
        out.append((parts[0].strip(), parts[1].strip()))
    return tuple(out)


def parameter_range(text: str) -> tuple:
    """``NAME=LOW,HIGH`` → (NAME, (LOW, HIGH)); width and name are checked by the study."""
    name, sep, values = text.partition("=")
    try:
        lo, hi = (float(x) for x in values.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{quoted(text)} is not NAME=LOW,HIGH (e.g. sweep=0,0.1)") from None
    if not sep or not name.strip():
        raise argparse.ArgumentTypeError(f"{quoted(text)} is not NAME=LOW,HIGH (e.g. sweep=0,0.1)")
    return name.strip(), (lo, hi)


def name_list(text: str) -> tuple:
    return tuple(items(text, "names"))


def count(low: int, high: int, what: str):
    """A type: an integer in ``low`` … ``high``."""
    def parse(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{what} must be an integer, got {quoted(text)}") from None
        if not low <= n <= high:
            raise argparse.ArgumentTypeError(f"{what} must lie in {low} … {high}, got {n}")
        return n
    return parse


def speeds(text: str) -> np.ndarray:
    """``START:STOP:STEP`` [m/s] → the airspeeds of a p-k sweep."""
    try:
        start, stop, step = (float(x) for x in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{quoted(text)} is not START:STOP:STEP") from None
    if not (0 <= start < stop <= 1000.0 and step > 0 and (stop - start) / step <= 5000):
        raise argparse.ArgumentTypeError(f"{quoted(text)}: need 0 ≤ START < STOP ≤ 1000 m/s, STEP > 0 and at most "
                                         "5000 speeds")
    return np.arange(start, stop + 0.5 * step, step)
