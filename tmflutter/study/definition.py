"""What a study computes: its configurations (a variant on a blade model, with the kind's own
parameters), airspeeds and settings (``Study``), and the models it runs on (``StudyInputs``).  The
kinds of study that build them are in ``study.kinds`` (docs/studies.md)."""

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
from ..io.shipped import locate

# Operating points of the blade-parameter studies, as multiples of the reference airspeed.
AIRSPEED_FACTORS = (0.25, 0.5, 0.75, 1.0, 1.2)


@dataclass(frozen=True)
class Configuration:
    """One propeller configuration of a study: a variant on a blade model, with the parameters its
    study kind adds (``point``: a flapping hub, a trim and aerodynamic model, a mount and rpm …;
    None for a blade-parameter variant alone).

    ``point`` provides ``configuration_name(variant, blades)``, the name of the configuration's
    transfer-matrix file and row.
    """

    variant: str
    blades: str
    point: object = None

    @property
    def name(self) -> str:
        if self.point is None:
            return f"{self.variant}-{self.blades}"
        return self.point.configuration_name(self.variant, self.blades)


@dataclass(frozen=True)
class Study:
    """What a study computes.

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
    aircraft : bool
        Whether the aircraft's flutter point is evaluated (the flap study: the pylon only).
    kind : str
        The registered study kind that makes, evaluates and tabulates it (``study.registry``).
    trim : tuple (kind, target) or None
        The trim of every configuration that has none of its own (None: the propeller file's).
    variants : tuple of CombinedVariant
        Variants the study makes itself (several parameters changed together), added to the
        inputs' variants when it runs.
    plan : object, optional
        What the kind keeps of the study as a whole (the grid of the maps, the Morris design, the
        wingtip case's airspeeds and rotor).
    map_f_max_hz : float, optional
        Top of the pylon map's diagonal scan [Hz], if the study needs more than the model's (the
        flap study: δ3 = 45° puts ω_stab at 29 Hz), at the model's resolution.
    """

    name: str
    configurations: tuple
    aero_model: str = "unsteady"
    airspeed_factors: tuple = AIRSPEED_FACTORS
    reference_factor: float = 1.0
    settings_overrides: dict = field(default_factory=dict)
    speed_step_m_s: float = 1.0
    aircraft: bool = True
    kind: str = "paper"
    map_f_max_hz: float | None = None
    trim: tuple | None = None
    variants: tuple = ()
    plan: object = None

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

    def settings(self, base: IdentificationSettings, blades: str) -> IdentificationSettings:
        """The identification settings of the ``blades`` configurations."""
        overrides = self.settings_overrides.get(blades)
        return replace(base, **overrides) if overrides else base

    def operating_points(self, prop: Propeller, trim: tuple | None = None, rpm_fraction: float | None = None,
                         airspeed_factors: tuple | None = None) -> list[OperatingPoint]:
        """The study's operating points of ``prop``: its airspeeds (or ``airspeed_factors``) times the
        reference airspeed, trimmed as ``trim`` (or else the study, or else the propeller file) says,
        at ``rpm_fraction`` of the reference rotor speed."""
        ref = prop.reference
        trim = trim if trim is not None else self.trim
        if trim is not None:
            ref = replace(ref, trim=trim[0], trim_target=trim[1])
        if rpm_fraction is not None:
            ref = replace(ref, rotor_speed_rad_s=rpm_fraction * ref.rotor_speed_rad_s)
        factors = airspeed_factors or self.airspeed_factors
        return [replace(ref, airspeed_m_s=f * ref.airspeed_m_s) for f in factors]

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
    aircraft_parameters : Path, optional
        The aircraft's parameter file, for a study that builds its aircraft per configuration (the
        wingtip study; its ``aircraft`` is then None and ``aircraft_sha256`` the parameter file's).
    """

    propeller: Propeller
    settings: IdentificationSettings
    variants: dict
    pylon: PylonModel
    aircraft: AircraftModel | None
    aircraft_sha256: str
    aircraft_parameters: Path | None = None

    def for_study(self, study: Study) -> "StudyInputs":
        """The inputs with the pylon map widened to the study's ``map_f_max_hz`` (same resolution)."""
        grid = self.pylon.grid
        if study.map_f_max_hz is None or study.map_f_max_hz <= grid.f_max_hz:
            return self
        step = (grid.f_max_hz - grid.f_min_hz) / max(grid.n_points - 1, 1)
        wide = replace(grid, f_max_hz=study.map_f_max_hz,
                       n_points=int(round((study.map_f_max_hz - grid.f_min_hz) / step)) + 1)
        return replace(self, pylon=replace(self.pylon, grid=wide))

    @classmethod
    def from_files(cls, propeller: str | Path | None = None, variants: str | Path | None = None,
                   pylon: str | Path | None = None, aircraft: str | Path | None = None) -> "StudyInputs":
        """Read the propeller, its variants (default: ``variants.toml`` beside it), the pylon model
        and the aircraft model file; each may be a shipped model's name, and None is the shipped
        default (G5, the pylon of docs/theory.md#the-simplified-pylon-model, the generic twin turboprop)."""
        from ..io.hdf5 import read_aircraft_model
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
