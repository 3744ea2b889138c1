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
class HubSetting:
    """A flapping hub of the flap study (SPEC §9), by its dynamic parameters.

    Parameters
    ----------
    type : {"articulated", "gimbal"}
    hinge_radius_m : float
        e (0 for a gimbal) [m].
    frequency_ratio : float or None
        ν_β at the reference rotor speed [-]; None: the lowest, without a spring.
    damping_ratio : float
        ζ_β [-].
    precone_deg, delta3_deg : float
    """

    type: str
    hinge_radius_m: float
    frequency_ratio: float | None
    damping_ratio: float
    precone_deg: float = 0.0
    delta3_deg: float = 0.0

    @property
    def name(self) -> str:
        nu = "min" if self.frequency_ratio is None else f"{self.frequency_ratio:.4g}"
        e = f"-e{self.hinge_radius_m:g}" if self.type == "articulated" else ""
        return f"{self.type}{e}-nu{nu}-z{self.damping_ratio:g}-pc{self.precone_deg:g}-d{self.delta3_deg:g}"


@dataclass(frozen=True)
class Configuration:
    """One propeller configuration of the study: a variant on a blade model, on the propeller's
    own hub or on a flapping hub of the flap study; its own aerodynamic model and trim (kind,
    SI target) where it is not the study's (the thrust study)."""

    variant: str
    blades: str
    hub: HubSetting | None = None
    aero_model: str | None = None
    trim: tuple | None = None
    nacelle_stiffness_scale: float | None = None
    rpm_fraction: float | None = None
    collective_offset_deg: float | None = None
    airspeed_factors: tuple | None = None

    @property
    def name(self) -> str:
        base = f"{self.variant}-{self.blades}" if self.hub is None else f"{self.hub.name}-{self.blades}"
        if self.nacelle_stiffness_scale is not None:
            pitch = "" if self.collective_offset_deg is None else f"pitch{self.collective_offset_deg:+.10g}-"
            base = f"nacelle{self.nacelle_stiffness_scale:.10g}-rpm{self.rpm_fraction:.10g}-{pitch}{base}"
        if self.trim is not None:
            kind, target = self.trim
            base = f"{kind}{'' if target is None else f'{target:.10g}'}-{base}"
        return base if self.aero_model is None else f"{base}-{self.aero_model}"


# The thrust study (issue 14): G5 rigid and elastic from windmilling to 1 MW of shaft power, with
# and without induced inflow; the power is held along the aircraft's airspeed sweep.  The sweep
# starts at half the reference airspeed: at a quarter of it 1 MW would stall G5's blades without
# inflow (the most it makes within the linear polar there is 0.35 MW).
THRUST_POWERS_W = (0.0, 200e3, 400e3, 600e3, 800e3, 1000e3)
THRUST_AERO_MODELS = ("unsteady", "unsteady-inflow")
THRUST_AIRSPEED_FACTORS = (0.5, 0.75, 1.0, 1.2)


def thrust_configurations() -> tuple:
    """Every blade model × aerodynamic model × shaft power (0: the windmilling trim)."""
    return tuple(Configuration("nominal", blades, aero_model=aero,
                               trim=("windmilling", None) if p == 0.0 else ("power", p))
                 for aero in THRUST_AERO_MODELS for blades in BLADE_MODELS for p in THRUST_POWERS_W)


# The flap study (issue 13): ν_β from the lowest without a spring to 1.5, finely near the lower end;
# the flap damping ratios; precone and δ3 one at a time about SPEC §9's default articulated rotor.
FLAP_FREQUENCY_RATIOS = (1.0, 1.025, 1.05, 1.075, 1.1, 1.15, 1.2, 1.3, 1.4, 1.5)
FLAP_DAMPING_RATIOS = (0.0, 0.02, 0.05, 0.1, 0.2)
FLAP_PRECONES_DEG = (-5.0, 0.0, 5.0, 10.0)
FLAP_DELTA3_DEG = (0.0, 15.0, 30.0, 45.0)
FLAP_HUBS = (("articulated", 0.0), ("articulated", 0.12), ("gimbal", 0.0))
FLAP_DEFAULT = HubSetting("articulated", 0.12, 1.1, 0.0)


def flap_configurations() -> tuple:
    """The flap study's hubs (rigid blades): the ν_β × ζ_β grid of each hub (ν_β = None is the
    lowest; the ratios below it are dropped when the study runs), then precone and δ3 one at a
    time about the default articulated rotor."""
    hubs = [HubSetting(t, e, nu, z) for t, e in FLAP_HUBS for nu in (None,) + FLAP_FREQUENCY_RATIOS
            for z in FLAP_DAMPING_RATIOS]
    hubs += [replace(FLAP_DEFAULT, precone_deg=p) for p in FLAP_PRECONES_DEG if p != 0.0]
    hubs += [replace(FLAP_DEFAULT, delta3_deg=d) for d in FLAP_DELTA3_DEG if d != 0.0]
    return tuple(Configuration("nominal", "rigid", h) for h in hubs)


# The wingtip study (issue 15, SPEC §11): X3 rigid on the semi-span wing — the nacelle mounts weakened
# step by step (windmilling at the full rpm), then at one weakened mount the rpm reduced (windmilling)
# and the blade pitch held at offsets from the windmilling collective at 110 m/s (``collective``
# trim).  Airspeeds 0.25–1.5 × cruise and 110 m/s itself; a fixed pitch that stalls the linear polar
# at the lower airspeeds is identified only where it does not (at least two airspeeds).
WINGTIP_NACELLE_SCALES = (1.0, 0.18, 0.15, 0.12, 0.05)
WINGTIP_RPM_FRACTIONS = (1.0, 0.9, 0.81, 0.75, 0.66, 0.5)
WINGTIP_COLLECTIVE_OFFSETS_DEG = (-4.0, 0.0, 4.0, 8.0, 12.0)
WINGTIP_WEAKENED_SCALE = 0.05
WINGTIP_COLLECTIVE_AIRSPEED_M_S = 110.0
WINGTIP_CRUISE_M_S = 77.2
WINGTIP_AIRSPEED_FACTORS = (0.25, 0.5, 0.75, 1.0, 1.25, WINGTIP_COLLECTIVE_AIRSPEED_M_S / WINGTIP_CRUISE_M_S, 1.5)
RPM_FRACTION_LIMITS = (0.0, 1.5)


def check_wingtip_grid(scales, rpm_fractions, offsets_deg, weakened: float) -> None:
    """Refuse a wingtip grid outside what the study can run: nacelle scales in (0, 100], rpm
    fractions in (0, 1.5], finite pitch offsets."""
    for s in tuple(scales) + (weakened,):
        if not (math.isfinite(s) and 0.0 < s <= 100.0):
            raise InputError(f"nacelle stiffness scale must lie in (0, 100], got {s:g}")
    lo, hi = RPM_FRACTION_LIMITS
    for f in rpm_fractions:
        if not (math.isfinite(f) and lo < f <= hi):
            raise InputError(f"rpm fraction must lie in (0, 1.5], got {f:g}")
    if any(not math.isfinite(d) or abs(d) > 45.0 for d in offsets_deg):
        raise InputError("collective offsets must be finite and within ±45°")
    if not (scales or rpm_fractions or offsets_deg):
        raise InputError("the wingtip study needs at least one nacelle scale, rpm fraction or collective offset")


def wingtip_configurations(scales=WINGTIP_NACELLE_SCALES, rpm_fractions=WINGTIP_RPM_FRACTIONS,
                           offsets_deg=WINGTIP_COLLECTIVE_OFFSETS_DEG, weakened: float = WINGTIP_WEAKENED_SCALE,
                           blades: str = "rigid") -> tuple:
    """The nacelle scales at full rpm, then at ``weakened`` the rpm fractions (windmilling) and the
    pitch offsets (full rpm), all on one blade model; each configuration once."""
    check_wingtip_grid(scales, rpm_fractions, offsets_deg, weakened)
    if blades not in BLADE_MODELS:
        raise InputError(f"unknown blade model {blades!r}; use {' or '.join(BLADE_MODELS)}")
    wind = ("windmilling", None)
    configs = [Configuration("nominal", blades, trim=wind, nacelle_stiffness_scale=float(s), rpm_fraction=1.0)
               for s in scales]
    configs += [Configuration("nominal", blades, trim=wind, nacelle_stiffness_scale=float(weakened),
                              rpm_fraction=float(f)) for f in rpm_fractions]
    configs += [Configuration("nominal", blades, nacelle_stiffness_scale=float(weakened), rpm_fraction=1.0,
                              collective_offset_deg=float(d)) for d in offsets_deg]
    return tuple(dict.fromkeys(configs))


# the kinds whose results are changes against the nominal of each blade model
RELATIVE_KINDS = ("sensitivity", "interactions", "morris")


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
    aircraft : bool
        Whether the aircraft's flutter point is evaluated (the flap study: the pylon only).
    kind : {"sensitivity", "interactions", "morris", "flap", "thrust", "wingtip"}
        What the results become: the blade-parameter table against the nominals (also the base of
        the two-parameter maps and of the Morris screening, whose ``plan`` says how), the flap
        table, the thrust table or the wingtip table (the aircraft built per nacelle scale and rpm
        from ``StudyInputs.aircraft_parameters``, no pylon).
    trim : tuple (kind, target) or None
        The trim of every configuration that has none of its own (None: the propeller file's).
    variants : tuple of CombinedVariant
        Variants the study makes itself (several parameters changed together), added to the
        inputs' variants when it runs.
    plan : InteractionPlan or MorrisPlan, optional
        The grid or the design of an ``interactions`` or ``morris`` study.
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
    kind: str = "sensitivity"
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
        for blades in {c.blades for c in self.configurations} if self.kind in RELATIVE_KINDS else ():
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
        if name == "flap":
            return cls("flap", flap_configurations(), aero_model, airspeed_factors=(1.0,), aircraft=False, kind="flap",
                       map_f_max_hz=40.0)
        if name == "thrust":
            return cls("thrust", thrust_configurations(), aero_model, airspeed_factors=THRUST_AIRSPEED_FACTORS,
                       kind="thrust")
        if name == "wingtip":
            return cls("wingtip", wingtip_configurations(), aero_model, airspeed_factors=WINGTIP_AIRSPEED_FACTORS,
                       kind="wingtip")
        raise InputError(f"unknown study {name!r}; use 'paper', 'quick', 'flap', 'thrust' or 'wingtip'")

    def settings(self, base: IdentificationSettings, blades: str) -> IdentificationSettings:
        """The identification settings of the ``blades`` configurations."""
        overrides = self.settings_overrides.get(blades)
        return replace(base, **overrides) if overrides else base

    def operating_points(self, prop: Propeller, config: Configuration | None = None) -> list[OperatingPoint]:
        """The operating points of a configuration: the airspeeds, trimmed as the configuration
        (or else the study, or else the propeller file) says."""
        ref = prop.reference
        if config is not None and config.collective_offset_deg is not None and config.trim is None:
            raise InputError(f"{config.name}: a pitch offset becomes a collective trim when the study is prepared "
                             "(study.run.prepare)")
        trim = (config.trim if config is not None and config.trim is not None else self.trim)
        if trim is not None:
            ref = replace(ref, trim=trim[0], trim_target=trim[1])
        if config is not None and config.rpm_fraction is not None:
            ref = replace(ref, rotor_speed_rad_s=config.rpm_fraction * ref.rotor_speed_rad_s)
        factors = config.airspeed_factors if config is not None and config.airspeed_factors else self.airspeed_factors
        return [replace(ref, airspeed_m_s=f * ref.airspeed_m_s) for f in factors]

    def aero_model_of(self, config: Configuration) -> str:
        return config.aero_model or self.aero_model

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
        The aircraft's parameter file, built per nacelle scale and rpm (the wingtip study; its
        ``aircraft`` is then None and ``aircraft_sha256`` the parameter file's).
    """

    propeller: Propeller
    settings: IdentificationSettings
    variants: dict
    pylon: PylonModel
    aircraft: AircraftModel | None
    aircraft_sha256: str
    aircraft_parameters: Path | None = None

    @classmethod
    def for_wingtip(cls, propeller: str | Path | None = None, parameters: str | Path | None = None) -> "StudyInputs":
        """The wingtip study's inputs: the aircraft's parameter file (default: the shipped
        wingtip_semispan.toml) and the propeller its hub carries unless another is given."""
        from ..analysis.aircraft.build import aircraft_propeller
        params = locate(parameters or "wingtip_semispan", "aircraft parameters")
        if not params.exists():
            raise InputError(f"aircraft parameter file {params} not found")
        if params.suffix.lower() != ".toml":
            raise InputError(f"the wingtip study builds its aircraft from a parameter file (.toml), not {params.name}")
        propeller_path = locate(propeller or aircraft_propeller(params), "propeller")
        if not propeller_path.exists():
            raise InputError(f"propeller file {propeller_path} not found")
        prop, settings = load_propeller(propeller_path)
        if not math.isclose(prop.reference.airspeed_m_s, WINGTIP_CRUISE_M_S, rel_tol=1e-9):
            raise InputError(f"the wingtip study flies the case's cruise ({WINGTIP_CRUISE_M_S:g} m/s, SPEC §11) and "
                             f"110 m/s; propeller {prop.name}'s reference point is at "
                             f"{prop.reference.airspeed_m_s:g} m/s")
        nominal = {"nominal": Variant("nominal", "none", "none", 0.0, BLADE_MODELS)}
        return cls(prop, settings, nominal, PylonModel.from_toml(None), None, file_sha256(params), params)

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
