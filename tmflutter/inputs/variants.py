"""Blade-parameter variants (docs/models.md#blade-parameter-variants): one change of one parameter of the nominal blade."""

from __future__ import annotations

import difflib
from dataclasses import dataclass, replace
from pathlib import Path

from ..errors import InputError, quoted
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


@dataclass(frozen=True)
class CombinedVariant:
    """Several one-parameter changes of the nominal blade together (the interaction and screening
    studies): each part applied in turn, the result named ``name``.  Two parts may not set the same
    field (a constant and a gradient of one coefficient are two fields; the two sweep kinds one)."""

    name: str
    parts: tuple

    def __post_init__(self):
        if not (isinstance(self.name, str) and NAME_PATTERN.fullmatch(self.name)):
            raise InputError(f"variant name {self.name!r} must be 1–64 letters, digits, '_', '-' or '.'")
        if not self.parts:
            raise InputError(f"variant {self.name}: a combination needs at least one change")
        fields = [(v.parameter, "sweep" if v.parameter == "sweep" else v.kind) for v in self.parts]
        if len(set(fields)) != len(fields):
            raise InputError(f"variant {self.name}: two changes of the same blade field")

    @property
    def blades(self) -> tuple[str, ...]:
        return tuple(b for b in BLADE_MODELS if all(b in v.blades for v in self.parts))

    def apply(self, prop: Propeller, blades: str) -> Propeller:
        """The propeller with every part applied, for the blade model ``blades``."""
        for v in self.parts:
            prop = v.apply(prop, blades)
        return replace(prop, variant=self.name)


# Table 1 of docs/models.md#blade-parameter-variants: the blade parameters the interaction and screening studies vary, by name →
# (variant parameter, kind).  Sweep is Table 1's (the aerodynamic points); the stiffnesses are scale
# factors of elastic blades only.
TABLE1_PARAMETERS = {
    "CLa": ("CLa", "constant"), "CLa_grad": ("CLa", "gradient"), "CL0": ("CL0", "constant"),
    "CL0_grad": ("CL0", "gradient"), "CMa": ("CMa", "constant"), "CMa_grad": ("CMa", "gradient"),
    "CD0": ("CD0", "constant"), "CD0_grad": ("CD0", "gradient"), "sweep": ("sweep", "sweep"),
    "EI_oop": ("EI_oop", "scale"), "EI_ip": ("EI_ip", "scale"), "GJ": ("GJ", "scale"),
}
ELASTIC_ONLY_PARAMETERS = ("EI_oop", "EI_ip", "GJ")
# what a parameter's value is, for tables and charts
TABLE1_UNITS = {"CLa": "1/rad", "CLa_grad": "1/rad", "CMa": "1/rad", "CMa_grad": "1/rad", "sweep": "m",
                "EI_oop": "× nominal", "EI_ip": "× nominal", "GJ": "× nominal"}


def check_table1_name(name: str, blades: str | None = None) -> None:
    """Refuse a name that is not a Table-1 parameter (with the closest one), or a stiffness on rigid
    blades."""
    if name not in TABLE1_PARAMETERS:
        lower = {n.lower(): n for n in TABLE1_PARAMETERS}  # a wrong case is the likeliest slip
        close = difflib.get_close_matches(name.lower(), list(lower), n=1)
        hint = f" (did you mean '{lower[close[0]]}'?)" if close else ""
        raise InputError(f"{quoted(name)} is not a blade parameter of Table 1{hint}; use "
                         f"{', '.join(TABLE1_PARAMETERS)}")
    if blades == "rigid" and name in ELASTIC_ONLY_PARAMETERS:
        raise InputError(f"{name} is a stiffness of elastic blades: drop it or use --blades elastic")


def nominal_value(prop: Propeller, name: str) -> float:
    """The nominal blade's value of the Table-1 parameter ``name`` (a stiffness: its scale, 1)."""
    check_table1_name(name)
    parameter, kind = TABLE1_PARAMETERS[name]
    if kind == "constant":
        return float(getattr(prop.airfoil, _AIRFOIL_FIELD[parameter]))
    if kind == "gradient":
        return float(getattr(prop.airfoil, f"{parameter}_gradient"))
    if kind == "sweep":
        if prop.blade.sweep_kind != "aerodynamic" and prop.blade.sweep_m != 0.0:
            raise InputError(f"propeller {prop.name}'s blade is swept as geometry; Table 1's sweep moves the "
                             "aerodynamic points only: leave sweep out of the parameters")
        return float(prop.blade.sweep_m)
    return 1.0


def parameter_range(prop: Propeller, variants: dict, name: str) -> tuple[float, float]:
    """The range of ``name``: from the nominal value to the variants' values of the same parameter
    and kind (the ± changes of docs/models.md#blade-parameter-variants: CLα 5.9305 … 7.2483, CD0 0 … 0.015, sweep 0 … 0.1 m, ...)."""
    parameter, kind = TABLE1_PARAMETERS[name]
    values = [nominal_value(prop, name)] + [v.value for v in variants.values()
                                            if isinstance(v, Variant) and (v.parameter, v.kind) == (parameter, kind)]
    lo, hi = min(values), max(values)
    if not hi > lo:
        raise InputError(f"the variants file has no change of {name}: give its range (--range {name}=LOW,HIGH)")
    return lo, hi


def parameter_variant(name: str, value: float) -> Variant:
    """The one-parameter change that sets the Table-1 parameter ``name`` to ``value``."""
    parameter, kind = TABLE1_PARAMETERS[name]
    blades = ("elastic",) if name in ELASTIC_ONLY_PARAMETERS else BLADE_MODELS
    return Variant(f"{name}", parameter, kind, float(value), blades)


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
    raise InputError(f"unknown variant {quoted(name)}{hint}")
