"""A case: one propeller configuration at one operating point — what a trim, an identification
and a time-domain run take, in one frozen object."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from ..conventions import configuration_label
from ..errors import InputError
from .propeller import OperatingPoint, Propeller
from ..conventions import AERO_MODELS, BLADE_MODELS
from .settings import IdentificationSettings


def check_blade_model(prop: Propeller, blades: str) -> None:
    """Refuse a blade model that is unknown or that the propeller has no data for."""
    if blades not in BLADE_MODELS:
        raise InputError(f"unknown blade model {blades!r}; use 'rigid' or 'elastic'")
    if blades == "elastic" and prop.blade.elastic is None:
        raise InputError(f"elastic blades need the stiffness data of a [blade.elastic] table in the "
                         f"{prop.name} propeller file")


@dataclass(frozen=True)
class Case:
    """A propeller (variant applied) with its blade model, aerodynamic model and identification
    settings, at one operating point.

    Parameters
    ----------
    propeller : Propeller
    operating_point : OperatingPoint
    blades : {"rigid", "elastic"}
    aero_model : {"quasi-steady", "unsteady", "unsteady-inflow"}
    settings : IdentificationSettings
    """

    propeller: Propeller
    operating_point: OperatingPoint
    blades: str = "rigid"
    aero_model: str = "unsteady"
    settings: IdentificationSettings = field(default_factory=IdentificationSettings)

    def __post_init__(self):
        check_blade_model(self.propeller, self.blades)
        if self.aero_model not in AERO_MODELS:
            raise InputError(f"unknown aerodynamic model {self.aero_model!r}; use "
                             f"{', '.join(repr(m) for m in AERO_MODELS)}")
        elastic = self.propeller.blade.elastic
        if self.blades == "elastic" and self.timestep_s > 2.0 * elastic.damping_time_s * (1 + 1e-9):
            raise InputError(f"elastic time step {self.timestep_s:g} s exceeds twice the blade damping time "
                             f"{elastic.damping_time_s:g} s: the blade hinge springs would go unstable")

    @property
    def timestep_s(self) -> float:
        """Simulation time step of the blade model [s]."""
        return self.settings.timestep_for(self.blades)

    @property
    def label(self) -> str:
        """``propeller/variant/blades/aero_model``."""
        return configuration_label(self.propeller.name, self.propeller.variant, self.blades, self.aero_model)

    def at(self, operating_point: OperatingPoint) -> "Case":
        """The same configuration at another operating point."""
        return replace(self, operating_point=operating_point)


def load_cases(propeller, variant: str = "nominal", variants=None, blades: str = "rigid",
               aero_model: str = "quasi-steady", airspeeds_m_s=None, rotor_speed_rpm: float | None = None,
               density_kg_m3: float | None = None, trim: str | None = None,
               timestep_s: float | None = None) -> list[Case]:
    """The cases of a propeller file (or shipped name) at the operating points asked for — what
    ``tmflutter identify`` and the other commands build from their options.

    Parameters
    ----------
    propeller : str or Path
        Propeller TOML file, or a shipped propeller's name.
    variant : str
        Blade-parameter variant, from ``variants`` (default: ``variants.toml`` beside the file).
    blades, aero_model : str
    airspeeds_m_s : sequence of float, optional
        Airspeeds [m/s], one operating point each (default: the reference airspeed).
    rotor_speed_rpm : float, optional
        Rotor speed [rpm] (default: the reference).
    density_kg_m3 : float, optional
        Air density [kg/m³] (default: the reference).
    trim : str, optional
        ``windmilling``, ``collective:DEG``, ``thrust:N`` or ``power:W`` (default: the file's).
    timestep_s : float, optional
        Simulation time step [s] of the blade model (default: the file's).
    """
    from ..units import rpm_to_rad_s
    from .propeller import load_propeller, parse_trim
    from .variants import find_variant, load_variants, variants_path
    prop, settings = load_propeller(propeller)
    variants_file = variants_path(propeller, variants)
    if variants or variant != "nominal" or variants_file.exists():
        if not variants_file.exists():
            raise InputError(f"variants file {variants_file} does not exist")
        prop = find_variant(load_variants(variants_file), variant).apply(prop, blades)
    ref = prop.reference
    rotor_speed = rpm_to_rad_s(rotor_speed_rpm) if rotor_speed_rpm is not None else ref.rotor_speed_rad_s
    density = density_kg_m3 if density_kg_m3 is not None else ref.density_kg_m3
    speeds = list(airspeeds_m_s or [ref.airspeed_m_s])
    if len(set(speeds)) != len(speeds):
        raise InputError("--airspeed lists an airspeed twice: each operating point once")
    kind, target = parse_trim(trim) if trim is not None else (ref.trim, ref.trim_target)
    ops = [OperatingPoint(airspeed_m_s=v, rotor_speed_rad_s=rotor_speed, density_kg_m3=density,
                          speed_of_sound_m_s=ref.speed_of_sound_m_s, trim=kind, trim_target=target) for v in speeds]
    if timestep_s is not None:
        settings = replace(settings, **{"elastic_timestep_s" if blades == "elastic" else "timestep_s": timestep_s})
    return [Case(prop, op, blades, aero_model, settings) for op in ops]
