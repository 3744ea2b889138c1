"""What a sensitivity study computes: its configurations (variant × blade model), airspeeds and
settings (``Study``), and the models it runs on (``StudyInputs``)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

from ..aircraft_model import AircraftModel
from ..errors import InputError
from ..inputs.propeller import OperatingPoint, Propeller, load_propeller
from ..inputs.pylon import PylonModel
from ..conventions import BLADE_MODELS
from ..inputs.settings import IdentificationSettings
from ..inputs.variants import Variant, load_variants, variants_path
from ..io.files import file_sha256
from ..io.hdf5 import read_aircraft_model
from ..io.shipped import locate

AIRSPEED_FACTORS = (0.25, 0.5, 0.75, 1.0, 1.2)
# The quick study: one aerodynamic pair (rigid and elastic) and the sweep, at coarse settings.
QUICK_CONFIGURATIONS = (("nominal", "rigid"), ("CMa_const_plus", "rigid"), ("CMa_const_minus", "rigid"),
                        ("sweep_plus", "rigid"), ("nominal", "elastic"), ("CMa_const_plus", "elastic"),
                        ("CMa_const_minus", "elastic"))
# Rigid blades: everything has decayed after 0.5 s (H identical to rounding against 1 s). Elastic
# blades keep the file's 1 s: the in-plane mode (ζ ≈ 2 %, τ ≈ 0.065 s) leaves 4 % of H below 5 Hz
# at 0.5 s, 0.08 % at 0.75 s, 2e-5 at 1 s.
QUICK_SETTINGS = {"rigid": {"record_s": 0.5, "df_hz": 0.5}}


@dataclass(frozen=True)
class Configuration:
    """One propeller configuration of the study: a variant on a blade model."""

    variant: str
    blades: str

    @property
    def name(self) -> str:
        return f"{self.variant}-{self.blades}"


@dataclass(frozen=True)
class Study:
    """What a sensitivity study computes.

    Parameters
    ----------
    name : str
        ``paper``, ``quick`` or a user's name.
    configurations : tuple of Configuration
        Each must include ``nominal`` of its blade model (the reference of the Δs).
    aero_model : {"quasi-steady", "unsteady"}
    airspeed_factors : tuple of float
        Operating points as multiples of the reference airspeed [-]; the pylon model and the
        derivatives use the factor ``reference_factor``, the aircraft the whole range.
    reference_factor : float
    settings_overrides : dict of str to dict
        Identification settings replaced per blade model (``quick``: coarse for rigid blades).
    speed_step_m_s : float
        Airspeed step of the aircraft p-k sweep [m/s].
    """

    name: str
    configurations: tuple
    aero_model: str = "unsteady"
    airspeed_factors: tuple = AIRSPEED_FACTORS
    reference_factor: float = 1.0
    settings_overrides: dict = field(default_factory=dict)
    speed_step_m_s: float = 1.0

    def __post_init__(self):
        if not self.configurations:
            raise InputError(f"study {self.name} has no configuration")
        if any(b not in BLADE_MODELS for b in self.settings_overrides):
            raise InputError(f"study {self.name}: settings overrides are keyed by blade model (rigid, elastic)")
        if self.reference_factor not in self.airspeed_factors:
            raise InputError(f"study {self.name}: the reference airspeed factor {self.reference_factor:g} is not "
                             "one of the airspeed factors")
        if any(not (f > 0.0 and math.isfinite(f)) for f in self.airspeed_factors) or \
                len(set(self.airspeed_factors)) != len(self.airspeed_factors):
            raise InputError(f"study {self.name}: airspeed factors must be distinct positive numbers")
        for blades in {c.blades for c in self.configurations}:
            if Configuration("nominal", blades) not in self.configurations:
                raise InputError(f"study {self.name}: {blades} configurations need the nominal {blades} blade "
                                 "as their reference")

    @classmethod
    def named(cls, name: str, variants: dict[str, Variant], aero_model: str = "unsteady") -> "Study":
        """``paper``: every variant of the file on every blade model it is defined for (SPEC §5);
        ``quick``: a few variants at coarse settings, for CI and a first look."""
        if name == "paper":
            configs = tuple(Configuration(v.name, b) for b in BLADE_MODELS for v in variants.values() if b in v.blades)
            return cls("paper", configs, aero_model)
        if name == "quick":
            missing = [v for v, _ in QUICK_CONFIGURATIONS if v not in variants]
            if missing:
                raise InputError(f"the quick study needs the variants {', '.join(sorted(set(missing)))}, "
                                 "which the variants file does not define")
            return cls("quick", tuple(Configuration(v, b) for v, b in QUICK_CONFIGURATIONS), aero_model,
                       settings_overrides={b: dict(v) for b, v in QUICK_SETTINGS.items()})
        raise InputError(f"unknown study {name!r}; use 'paper' or 'quick'")

    def settings(self, base: IdentificationSettings, blades: str) -> IdentificationSettings:
        """The identification settings of the ``blades`` configurations."""
        overrides = self.settings_overrides.get(blades)
        return replace(base, **overrides) if overrides else base

    def operating_points(self, prop: Propeller) -> list[OperatingPoint]:
        ref = prop.reference
        return [replace(ref, airspeed_m_s=f * ref.airspeed_m_s) for f in self.airspeed_factors]

    @property
    def reference_index(self) -> int:
        return self.airspeed_factors.index(self.reference_factor)


@dataclass(frozen=True)
class StudyInputs:
    """The models a study runs on.

    Parameters
    ----------
    propeller : Propeller
        The nominal propeller (variants are applied to it).
    settings : IdentificationSettings
        Identification settings of the propeller file (a study may coarsen them).
    variants : dict of str to Variant
    pylon : PylonModel
    aircraft : AircraftModel
    aircraft_sha256 : str
        Identity of the aircraft model file (part of the evaluation cache key).
    """

    propeller: Propeller
    settings: IdentificationSettings
    variants: dict
    pylon: PylonModel
    aircraft: AircraftModel
    aircraft_sha256: str

    @classmethod
    def from_files(cls, propeller: str | Path | None = None, variants: str | Path | None = None,
                   pylon: str | Path | None = None, aircraft: str | Path | None = None) -> "StudyInputs":
        """Read the propeller, its variants (default: ``variants.toml`` beside it), the pylon model
        and the aircraft model file; each may be a shipped model's name, and None is the shipped
        default (G5, SPEC §6.1's pylon, the generic twin turboprop)."""
        propeller_path = locate(propeller, "propeller")
        aircraft_path = locate(aircraft, "aircraft model")
        for what, path in (("propeller", propeller_path), ("aircraft model", aircraft_path)):
            if not path.exists():
                raise InputError(f"{what} file {path} not found")
        prop, settings = load_propeller(propeller_path)
        variants_file = variants_path(propeller_path, variants)
        if not variants_file.exists():
            raise InputError(f"variants file {variants_file} does not exist")
        return cls(prop, settings, load_variants(variants_file), PylonModel.from_toml(pylon),
                   read_aircraft_model(aircraft_path), file_sha256(aircraft_path))
