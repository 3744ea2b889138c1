"""Blade-parameter variants (SPEC §5): one change of one parameter of the nominal blade."""

from __future__ import annotations

import difflib
from dataclasses import dataclass, replace
from pathlib import Path

from ..errors import InputError
from ..io.files import read_toml
from ..io.shipped import locate
from .propeller import Propeller
from ..conventions import BLADE_MODELS, NAME_PATTERN
from .toml import TomlTable, check_finite, name_errors_by_file

VARIANT_PARAMETERS = ("none", "CLa", "CL0", "CMa", "CD0", "sweep", "EI_oop", "EI_ip", "GJ")
VARIANT_KINDS = ("none", "constant", "gradient", "sweep", "geometric_sweep", "scale")
_AIRFOIL_FIELD = {"CLa": "CLa_per_rad", "CL0": "CL0", "CMa": "CMa_per_rad", "CD0": "CD0"}


@dataclass(frozen=True)
class Variant:
    """One blade-parameter variant: a change of one parameter of the nominal blade.

    ``kind`` is ``constant`` (the coefficient is set to ``value``), ``gradient`` (the radial
    gradient is set to ``value``), ``sweep`` (chordwise offset coefficient ``value`` [m] of the
    aerodynamic points), ``geometric_sweep`` (the same offset of the whole section: mass, elastic
    axis and aerodynamic points) or ``scale`` (a stiffness distribution multiplied by ``value``).
    """

    name: str
    parameter: str
    kind: str
    value: float
    blades: tuple[str, ...]

    def __post_init__(self):
        if self.parameter not in VARIANT_PARAMETERS:
            raise InputError(f"variant {self.name}: unknown parameter {self.parameter!r}")
        if self.kind not in VARIANT_KINDS:
            raise InputError(f"variant {self.name}: unknown kind {self.kind!r}")
        check_finite(self.value, f"variant {self.name} value")
        if not self.blades or any(b not in BLADE_MODELS for b in self.blades):
            raise InputError(f"variant {self.name}: blades must be a list of 'rigid' and/or 'elastic'")
        valid = {
            "none": ("none",), "CLa": ("constant", "gradient"), "CL0": ("constant", "gradient"),
            "CMa": ("constant", "gradient"), "CD0": ("constant", "gradient"), "sweep": ("sweep", "geometric_sweep"),
            "EI_oop": ("scale",), "EI_ip": ("scale",), "GJ": ("scale",),
        }[self.parameter]
        if self.kind not in valid:
            raise InputError(f"variant {self.name}: parameter {self.parameter} takes kind {' or '.join(valid)}")
        if self.kind == "scale" and self.value <= 0.0:
            raise InputError(f"variant {self.name}: a stiffness scale must be positive")

    def apply(self, prop: Propeller, blades: str) -> Propeller:
        """The propeller with this variant applied, for the blade model ``blades``; a propeller that
        the variant makes invalid is refused with the variant's name."""
        try:
            return self._applied(prop, blades)
        except InputError as exc:
            if str(exc).startswith(f"variant {self.name}"):
                raise
            raise InputError(f"variant {self.name}: {exc}") from None

    def _applied(self, prop: Propeller, blades: str) -> Propeller:
        if blades not in self.blades:
            raise InputError(f"variant {self.name} is defined for {' and '.join(self.blades)} blades only, "
                             f"not {blades}")
        if self.kind == "none":
            return replace(prop, variant=self.name)
        if self.kind == "constant":
            airfoil = replace(prop.airfoil, **{_AIRFOIL_FIELD[self.parameter]: self.value})
            return replace(prop, airfoil=airfoil, variant=self.name)
        if self.kind == "gradient":
            airfoil = replace(prop.airfoil, **{f"{self.parameter}_gradient": self.value})
            return replace(prop, airfoil=airfoil, variant=self.name)
        if self.kind in ("sweep", "geometric_sweep"):
            kind = "geometric" if self.kind == "geometric_sweep" else "aerodynamic"
            return replace(prop, blade=replace(prop.blade, sweep_m=self.value, sweep_kind=kind), variant=self.name)
        if prop.blade.elastic is None:
            raise InputError(f"variant {self.name} scales a blade stiffness, but the propeller has no "
                             "[blade.elastic] data")
        blade = replace(prop.blade, elastic=prop.blade.elastic.scaled(self.parameter, self.value))
        return replace(prop, blade=blade, variant=self.name)


def variants_path(propeller_path: str | Path, given: str | Path | None = None) -> Path:
    """The variants file of a propeller: ``given``, else ``variants.toml`` beside the propeller file
    (a shipped propeller's shipped variants)."""
    return Path(given) if given else locate(propeller_path, "propeller").with_name("variants.toml")


def load_variants(path: str | Path) -> dict[str, Variant]:
    """Read ``variants.toml``: one table per variant name."""
    data = read_toml(path)
    source = Path(path).name
    with name_errors_by_file(source):
        return variants_from_dict(data, source)


def variants_from_dict(data: dict, source: str) -> dict[str, Variant]:
    out = {}
    for name, body in data.items():
        if not (isinstance(name, str) and NAME_PATTERN.fullmatch(name)):
            raise InputError(f"variant name {name!r} in {source} must be letters, digits, '_', '-' or '.'")
        t = TomlTable(body, source, (name,))
        blades = t.raw("blades", ["rigid", "elastic"])
        if not isinstance(blades, list):
            raise InputError(f"field 'blades' in [{name}] of {source} must be a list")
        kind = t.string("kind", "none")
        # a change needs its size: no default value but for the nominal ("none")
        v = Variant(name=name, parameter=t.string("parameter"), kind=kind,
                    value=t.number("value", 0.0) if kind == "none" else t.number("value"), blades=tuple(blades))
        t.finish()
        if name == "nominal" and v.parameter != "none":
            raise InputError(f"[nominal] of {source} must leave the blade unchanged (parameter = \"none\")")
        out[name] = v
    if "nominal" not in out:
        out["nominal"] = Variant("nominal", "none", "none", 0.0, BLADE_MODELS)
    return out


def find_variant(variants: dict[str, Variant], name: str) -> Variant:
    """The variant called ``name``, or an error that suggests the closest name."""
    if name in variants:
        return variants[name]
    close = difflib.get_close_matches(name, sorted(variants), n=1)
    hint = f" (did you mean '{close[0]}'?)" if close else ""
    raise InputError(f"unknown variant '{name}'{hint}")
