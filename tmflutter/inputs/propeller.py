"""Validated, frozen input data of a propeller: blade, airfoil, hub, operating point.

Everything is built from TOML through one ``from_dict`` per class. Every field is checked in
``__post_init__`` and a bad field is named in the error, together with the file it came from.
SI units and radians inside; a TOML field in other units carries the unit in its name
(``rotor_speed_rpm``, ``offset_deg``) and is converted here, once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from pathlib import Path

import numpy as np

from ..conventions import HUB_TYPES, NAME_PATTERN, ROTATIONS, TRIM_KINDS, TRIM_TARGET_FIELDS, spin_sign
from ..errors import InputError
from ..io.files import read_toml
from ..limits import (AIRSPEED_M_S, CHORD_M, DELTA3_DEG, DENSITY_KG_M3, FLAP_DAMPING_N_M_S_PER_RAD,
                      FLAP_SPRING_N_M_PER_RAD, HUB_INERTIA_KG_M2, HUB_MASS_KG, PRECONE_DEG, MASS_PER_LENGTH_KG_M, RADIUS_M,
                      ROTOR_SPEED_RAD_S, SHAFT_POWER_W, SPEED_OF_SOUND_M_S, ALPHA_LIMIT_DEG, STIFFNESS_N_M2, THRUST_N, COLLECTIVE_RAD,
                      check_range, is_number)
from ..io.shipped import locate
from ..units import DEG_TO_RAD, SEA_LEVEL_DENSITY_KG_M3, SEA_LEVEL_SPEED_OF_SOUND_M_S, rad_s_to_rpm, rpm_to_rad_s
from .settings import IdentificationSettings, TrimSettings
from .toml import TomlTable, check_finite, check_positive, name_errors_by_file


def _check_rpm(rotor_speed_rad_s: float, name: str) -> None:
    """A rotor speed [rad/s] within ``ROTOR_SPEED_RAD_S``, reported in rpm (its unit in the files)."""
    lo, hi = ROTOR_SPEED_RAD_S
    if not (is_number(rotor_speed_rad_s) and math.isfinite(rotor_speed_rad_s) and lo <= rotor_speed_rad_s <= hi):
        shown = f"{rad_s_to_rpm(rotor_speed_rad_s):.6g}" if is_number(rotor_speed_rad_s) else repr(rotor_speed_rad_s)
        raise InputError(f"{name} must lie in [{rad_s_to_rpm(lo):g}, {rad_s_to_rpm(hi):g}] rpm, got {shown}")


# how far a radial table's end station may lie inside the blade's end (rounding of a written radius) [m]
RADIAL_TOLERANCE_M = 1e-6


@dataclass(frozen=True)
class Distribution:
    """A radial distribution X(r), piecewise linear between stations.

    Parameters
    ----------
    r_m : tuple of float
        Radial stations [m], strictly increasing.
    values : tuple of float
        Values at the stations, in the unit of the quantity.
    """

    r_m: tuple[float, ...]
    values: tuple[float, ...]

    def __post_init__(self):
        if len(self.r_m) < 2 or len(self.r_m) != len(self.values):
            raise InputError("a radial distribution needs at least two stations and one value per station")
        if not all(is_number(v) and math.isfinite(v) for v in self.r_m + self.values):
            raise InputError("a radial distribution must hold finite numbers")
        if any(b <= a for a, b in zip(self.r_m, self.r_m[1:])):
            raise InputError("radial stations must be strictly increasing")
        if self.r_m[0] < 0.0 or self.r_m[-1] > RADIUS_M[1]:
            raise InputError(f"radial stations must lie in [0, {RADIUS_M[1]:g}] m")

    def __call__(self, r: np.ndarray | float) -> np.ndarray:
        """Value at radius ``r`` [m]; outside the stations the end segments are extended."""
        r = np.asarray(r, dtype=float)
        x, y = np.asarray(self.r_m), np.asarray(self.values)
        inner = np.interp(r, x, y)
        lo = y[0] + (r - x[0]) * (y[1] - y[0]) / (x[1] - x[0])
        hi = y[-1] + (r - x[-1]) * (y[-1] - y[-2]) / (x[-1] - x[-2])
        return np.where(r < x[0], lo, np.where(r > x[-1], hi, inner))

    def scaled(self, factor: float) -> "Distribution":
        return Distribution(self.r_m, tuple(v * factor for v in self.values))

    @classmethod
    def from_value(cls, parent: "TomlTable", key: str, r_root: float, r_tip: float) -> "Distribution":
        """Field ``key`` of table ``parent``: either ``{root = a, tip = b}`` (linear from the blade
        root to the tip) or ``{r_m = [...], values = [...]}``."""
        t = parent.table(key)
        where = t.where
        if "root" in t.data or "tip" in t.data:
            root, tip = t.number("root"), t.number("tip")
            t.finish()
            try:
                return cls((r_root, r_tip), (root, tip))
            except InputError as exc:
                raise InputError(f"{where}: {exc}") from None
        if "r_m" not in t.data and "values" not in t.data:
            t.finish()
            raise InputError(f"{where} needs 'root' and 'tip', or lists 'r_m' and 'values'")
        r, v = t.numbers("r_m"), t.numbers("values")
        t.finish()
        try:
            return cls(r, v)
        except InputError as exc:
            raise InputError(f"{where}: {exc}") from None


@dataclass(frozen=True)
class Airfoil:
    """Linear section polar: CL = CL0 + CLa α, CM(c/4) = CMa α, CD = CD0.

    Each coefficient may carry a radial gradient g so that X(r) = X + 2 (r/R − 0.5) g.
    ``alpha_limit_rad`` is the angle of attack up to which the linear polar holds (stall); a
    powered trim needing more anywhere is refused.
    """

    CLa_per_rad: float
    CL0: float = 0.0
    CMa_per_rad: float = 0.0
    CD0: float = 0.0
    CLa_gradient: float = 0.0
    CL0_gradient: float = 0.0
    CMa_gradient: float = 0.0
    CD0_gradient: float = 0.0
    alpha_limit_rad: float = 15.0 * DEG_TO_RAD

    def __post_init__(self):
        for f in fields(self):
            check_finite(getattr(self, f.name), f"airfoil {f.name}")
        check_range(self.alpha_limit_rad / DEG_TO_RAD, "airfoil alpha_limit_deg", ALPHA_LIMIT_DEG, "deg")

    def coefficients(self, r: np.ndarray, radius: float) -> dict[str, np.ndarray]:
        """The four polar coefficients at radii ``r`` [m] of a propeller of radius ``radius`` [m]."""
        shape = 2.0 * (np.asarray(r) / radius - 0.5)
        return {
            "CL0": self.CL0 + shape * self.CL0_gradient,
            "CLa": self.CLa_per_rad + shape * self.CLa_gradient,
            "CMa": self.CMa_per_rad + shape * self.CMa_gradient,
            "CD0": self.CD0 + shape * self.CD0_gradient,
        }

    @classmethod
    def from_dict(cls, t: TomlTable) -> "Airfoil":
        out = cls(
            CLa_per_rad=t.number("CLa_per_rad"),
            CL0=t.number("CL0", 0.0),
            CMa_per_rad=t.number("CMa_per_rad", 0.0),
            CD0=t.number("CD0", 0.0),
            CLa_gradient=t.number("CLa_gradient", 0.0),
            CL0_gradient=t.number("CL0_gradient", 0.0),
            CMa_gradient=t.number("CMa_gradient", 0.0),
            CD0_gradient=t.number("CD0_gradient", 0.0),
            alpha_limit_rad=t.number("alpha_limit_deg", 15.0) * DEG_TO_RAD,
        )
        t.finish()
        return out


@dataclass(frozen=True)
class Twist:
    """Unpitched blade twist θ_tw(r) = atan(V_design / (Ω_design r)) + offset [rad]."""

    design_airspeed_m_s: float
    design_rotor_speed_rad_s: float
    offset_rad: float

    def __post_init__(self):
        # a geometric parameter, not a flight condition: towards 0 the blade is untwisted
        check_range(self.design_airspeed_m_s, "twist design_airspeed_m_s", (0.0, AIRSPEED_M_S[1]), "m/s", low_open=True)
        _check_rpm(self.design_rotor_speed_rad_s, "twist design_rotor_speed_rpm")
        check_finite(self.offset_rad, "twist offset_deg")
        if abs(self.offset_rad) > 0.5 * math.pi:
            raise InputError(f"twist offset_deg must lie in [-90, 90] deg, got {self.offset_rad / DEG_TO_RAD:g}")

    def __call__(self, r: np.ndarray) -> np.ndarray:
        return np.arctan(self.design_airspeed_m_s / (self.design_rotor_speed_rad_s * np.asarray(r))) + self.offset_rad

    @classmethod
    def from_dict(cls, t: TomlTable) -> "Twist":
        out = cls(
            design_airspeed_m_s=t.number("design_airspeed_m_s"),
            design_rotor_speed_rad_s=rpm_to_rad_s(t.number("design_rotor_speed_rpm")),
            offset_rad=t.number("offset_deg") * DEG_TO_RAD,
        )
        t.finish()
        return out


SWEEP_KINDS = ("aerodynamic", "geometric")


@dataclass(frozen=True)
class BladeElastic:
    """Stiffness of the elastic blade and how it is discretized.

    Parameters
    ----------
    EI_oop_N_m2, EI_ip_N_m2, GJ_N_m2 : Distribution
        Out-of-plane and in-plane bending stiffness and torsional stiffness [N m²].  The bending
        directions are the blade's before the collective (docs/models.md#g5-the-reference-propeller): they turn with the collective,
        not with the twist.
    n_segments : int
        Rigid segments per blade, each on an out-of-plane, an in-plane and a torsion hinge.
    damping_time_s : float
        Stiffness-proportional damping β: every blade hinge gets damping β·k [s].  It keeps the
        explicit spring integration stable for time steps up to about 2β.
    """

    EI_oop_N_m2: Distribution
    EI_ip_N_m2: Distribution
    GJ_N_m2: Distribution
    n_segments: int = 10
    damping_time_s: float = 5e-5

    def __post_init__(self):
        if not (isinstance(self.n_segments, int) and 2 <= self.n_segments <= 60):
            raise InputError(f"blade.elastic n_segments must be an integer from 2 to 60, got {self.n_segments}")
        check_positive(self.damping_time_s, "blade.elastic damping_time_s")
        if self.damping_time_s > 1e-2:
            raise InputError("blade.elastic damping_time_s above 0.01 s would damp the blade modes away")

    def scaled(self, parameter: str, factor: float) -> "BladeElastic":
        name = {"EI_oop": "EI_oop_N_m2", "EI_ip": "EI_ip_N_m2", "GJ": "GJ_N_m2"}[parameter]
        return replace(self, **{name: getattr(self, name).scaled(factor)})

    @classmethod
    def from_dict(cls, t: "TomlTable", r_root: float, r_tip: float) -> "BladeElastic":
        d = cls.__dataclass_fields__
        out = cls(
            EI_oop_N_m2=Distribution.from_value(t, "EI_oop_N_m2", r_root, r_tip),
            EI_ip_N_m2=Distribution.from_value(t, "EI_ip_N_m2", r_root, r_tip),
            GJ_N_m2=Distribution.from_value(t, "GJ_N_m2", r_root, r_tip),
            n_segments=t.integer("n_segments", d["n_segments"].default),
            damping_time_s=t.number("damping_time_s", d["damping_time_s"].default),
        )
        t.finish()
        return out


@dataclass(frozen=True)
class Blade:
    """Geometry and mass of one blade (rigid data; the elastic data arrive with elastic blades).

    Parameters
    ----------
    root_radius_m : float
        Start of the aerodynamic and elastic blade [m]; inside it the hub is rigid.
    chord_m : Distribution
        Chord [m].
    mass_per_length_kg_m : Distribution
        Mass per unit span [kg/m], on the quarter-chord (elastic and mass) axis.
    twist : Twist
        Unpitched twist.
    n_sections : int
        Aerodynamic strips per blade, of equal width.
    torsion_radius_of_gyration_over_chord : float
        Section mass radius of gyration about the quarter-chord axis, over the chord [-].
    sweep_m : float
        Chordwise offset coefficient s: each section moves s (r/R)² toward the trailing edge [m].
    sweep_kind : {"aerodynamic", "geometric"}
        What moves: the aerodynamic points only (docs/models.md#blade-parameter-variants), or the whole section — its mass, the
        elastic and torsion axis (the chain's hinges) and the aerodynamic points — a curved blade.
    elastic : BladeElastic or None
        Stiffness data for the elastic blade model.
    """

    root_radius_m: float
    chord_m: Distribution
    mass_per_length_kg_m: Distribution
    twist: Twist
    n_sections: int = 20
    torsion_radius_of_gyration_over_chord: float = 0.25
    sweep_m: float = 0.0
    elastic: BladeElastic | None = None
    sweep_kind: str = "aerodynamic"

    def __post_init__(self):
        check_positive(self.root_radius_m, "blade root_radius_m")
        if not (isinstance(self.n_sections, int) and 4 <= self.n_sections <= 400):
            raise InputError(f"blade n_sections must be an integer between 4 and 400, got {self.n_sections}")
        # a section's mass spread over less than 1 % of its chord has no rotational inertia to speak of
        # (MuJoCo refuses bodies without one)
        check_range(self.torsion_radius_of_gyration_over_chord, "blade torsion_radius_of_gyration_over_chord",
                    (0.01, 1.0))
        check_finite(self.sweep_m, "blade sweep_m")
        if self.sweep_kind not in SWEEP_KINDS:
            raise InputError(f"blade sweep_kind must be one of {', '.join(SWEEP_KINDS)}, got {self.sweep_kind!r}")

    @classmethod
    def from_dict(cls, t: TomlTable, radius: float) -> "Blade":
        root = t.number("root_radius_m")
        if not root < radius:
            raise InputError(f"propeller radius_m ({radius}) must exceed the blade root_radius_m ({root})")
        out = cls(
            root_radius_m=root,
            chord_m=Distribution.from_value(t, "chord_m", root, radius),
            mass_per_length_kg_m=Distribution.from_value(t, "mass_per_length_kg_m", root, radius),
            twist=Twist.from_dict(t.table("twist")),
            n_sections=t.integer("n_sections", 20),
            torsion_radius_of_gyration_over_chord=t.number("torsion_radius_of_gyration_over_chord", 0.25),
            sweep_m=t.number("sweep_m", 0.0),
            sweep_kind=t.string("sweep_kind", "aerodynamic"),
            elastic=BladeElastic.from_dict(t.table("elastic"), root, radius) if "elastic" in t.data else None,
        )
        t.used.add("elastic")
        t.finish()
        return out


@dataclass(frozen=True)
class Hub:
    """The hub inside the blade root, and how the blades are held (docs/hubs.md#hub-types).

    Parameters
    ----------
    mass_kg, polar_inertia_kg_m2, diametral_inertia_kg_m2 : float
        The hub's rigid-body mass [kg] and inertia [kg m²].  It turns with the shaft; on a gimbal
        it stays on the shaft and only the blades tilt (the yoke's inertia is neglected).
    type : {"rigid", "articulated", "gimbal"}
        Blades clamped to the hub, a flap hinge per blade, or the blades on a two-axis gimbal at
        the hub centre turning with the shaft.
    hinge_radius_m : float or None
        Articulated: radius e of the flap hinges [m], 0 ≤ e < blade root radius; the shank
        between hinge and root is rigid, massless and part of the flapping body.  None otherwise.
    flap_spring_N_m_per_rad, flap_damping_N_m_s_per_rad : float
        Per blade (articulated) or per gimbal axis (gimbal) [N m/rad, N m s/rad].
    delta3_rad : float
        Pitch-flap coupling: flapping β changes the blade pitch by −β tan δ3 (a flap hinge skewed
        by δ3 in the rotor plane, an exact kinematic coupling; a gimbal: per blade) [rad].
    precone_rad : float
        Built-in coning β_p [rad], positive tip forward (articulated: the spring's neutral
        position; rigid and gimbal: the blade axes).
    """

    mass_kg: float
    polar_inertia_kg_m2: float
    diametral_inertia_kg_m2: float
    type: str = "rigid"
    hinge_radius_m: float | None = None
    flap_spring_N_m_per_rad: float = 0.0
    flap_damping_N_m_s_per_rad: float = 0.0
    delta3_rad: float = 0.0
    precone_rad: float = 0.0

    def __post_init__(self):
        check_range(self.mass_kg, "hub mass_kg", HUB_MASS_KG, "kg")
        check_range(self.polar_inertia_kg_m2, "hub polar_inertia_kg_m2", HUB_INERTIA_KG_M2, "kg m^2")
        check_range(self.diametral_inertia_kg_m2, "hub diametral_inertia_kg_m2", HUB_INERTIA_KG_M2, "kg m^2")
        if self.polar_inertia_kg_m2 > 2.0 * self.diametral_inertia_kg_m2:
            raise InputError("hub polar_inertia_kg_m2 must not exceed twice diametral_inertia_kg_m2 "
                             "(triangle inequality of a rigid body)")
        if self.type not in HUB_TYPES:
            raise InputError(f"hub type must be one of {', '.join(repr(t) for t in HUB_TYPES)}, got {self.type!r}")
        check_range(self.flap_spring_N_m_per_rad, "hub flap_spring_N_m_per_rad", FLAP_SPRING_N_M_PER_RAD, "N m/rad")
        check_range(self.flap_damping_N_m_s_per_rad, "hub flap_damping_N_m_s_per_rad", FLAP_DAMPING_N_M_S_PER_RAD,
                    "N m s/rad")
        check_finite(self.delta3_rad, "hub delta3_deg")
        if not DELTA3_DEG[0] < self.delta3_rad / DEG_TO_RAD < DELTA3_DEG[1]:
            raise InputError(f"hub delta3_deg must lie in ({DELTA3_DEG[0]:g}, {DELTA3_DEG[1]:g}) deg, got "
                             f"{self.delta3_rad / DEG_TO_RAD:g}")
        check_range(self.precone_rad / DEG_TO_RAD, "hub precone_deg", PRECONE_DEG, "deg")
        if self.type == "articulated":
            if self.hinge_radius_m is None:
                raise InputError("an articulated hub needs hinge_radius_m, the radius of its flap hinges")
            check_range(self.hinge_radius_m, "hub hinge_radius_m", (0.0, RADIUS_M[1]), "m")
        elif self.hinge_radius_m is not None:
            raise InputError(f"hub hinge_radius_m belongs to an articulated hub; a {self.type} hub has no flap hinges"
                             + (" (its gimbal turns about the hub centre)" if self.type == "gimbal" else ""))
        if self.type == "rigid":
            for name in ("flap_spring_N_m_per_rad", "flap_damping_N_m_s_per_rad", "delta3_rad"):
                if getattr(self, name) != 0.0:
                    shown = name.replace("_rad", "_deg") if name == "delta3_rad" else name
                    raise InputError(f"hub {shown} belongs to an articulated or gimballed hub; a rigid hub has no "
                                     "flap freedom")

    @property
    def flapping(self) -> bool:
        """Whether the blades have a flap freedom (articulated or gimballed hub)."""
        return self.type != "rigid"

    @classmethod
    def from_dict(cls, t: TomlTable) -> "Hub":
        out = cls(t.number("mass_kg"), t.number("polar_inertia_kg_m2"), t.number("diametral_inertia_kg_m2"),
                  type=t.string("type", "rigid"),
                  hinge_radius_m=t.number("hinge_radius_m") if "hinge_radius_m" in t.data else None,
                  flap_spring_N_m_per_rad=t.number("flap_spring_N_m_per_rad", 0.0),
                  flap_damping_N_m_s_per_rad=t.number("flap_damping_N_m_s_per_rad", 0.0),
                  delta3_rad=t.number("delta3_deg", 0.0) * DEG_TO_RAD,
                  precone_rad=t.number("precone_deg", 0.0) * DEG_TO_RAD)
        t.finish()
        return out


@dataclass(frozen=True)
class OperatingPoint:
    """Flight condition of the isolated propeller and how it is trimmed (docs/operating-points.md).

    Parameters
    ----------
    airspeed_m_s : float
        True airspeed [m/s].
    rotor_speed_rad_s : float
        Rotor speed [rad/s] (magnitude; the sense is the propeller's).
    density_kg_m3 : float
        Air density [kg/m³].
    speed_of_sound_m_s : float
        Speed of sound [m/s] (stored for reference; strip theory here is incompressible).
    trim : {"windmilling", "collective", "thrust", "power"}
        Zero shaft torque; a given collective; the collective for a given thrust; for a given
        shaft power (positive: the engine drives the rotor).
    trim_target : float or None
        The target in SI units: collective [rad], thrust [N] or shaft power [W]; None for windmilling.
    """

    airspeed_m_s: float
    rotor_speed_rad_s: float
    density_kg_m3: float = SEA_LEVEL_DENSITY_KG_M3
    speed_of_sound_m_s: float = SEA_LEVEL_SPEED_OF_SOUND_M_S
    trim: str = "windmilling"
    trim_target: float | None = None

    def __post_init__(self):
        check_range(self.airspeed_m_s, "operating point airspeed_m_s", AIRSPEED_M_S, "m/s")
        _check_rpm(self.rotor_speed_rad_s, "operating point rotor_speed_rpm")
        check_range(self.density_kg_m3, "operating point density_kg_m3", DENSITY_KG_M3, "kg/m^3")
        check_range(self.speed_of_sound_m_s, "operating point speed_of_sound_m_s", SPEED_OF_SOUND_M_S, "m/s")
        if self.airspeed_m_s >= self.speed_of_sound_m_s:
            raise InputError(f"operating point airspeed_m_s ({self.airspeed_m_s:g} m/s) must stay below the speed of "
                             f"sound ({self.speed_of_sound_m_s:g} m/s): the strip theory is incompressible")
        if self.trim not in TRIM_KINDS:
            raise InputError(f"operating point trim must be one of {', '.join(repr(k) for k in TRIM_KINDS)}, "
                             f"got {self.trim!r}")
        if self.trim == "windmilling":
            if self.trim_target is not None:
                raise InputError("a windmilling trim takes no target (it trims to zero shaft torque)")
            return
        name = TRIM_TARGET_FIELDS[self.trim]
        if self.trim_target is None:
            raise InputError(f"a {self.trim} trim needs its target {name}")
        if self.trim == "collective":
            check_range(self.trim_target / DEG_TO_RAD if is_number(self.trim_target) else self.trim_target,
                        f"operating point {name}", tuple(c / DEG_TO_RAD for c in COLLECTIVE_RAD), "deg")
        else:
            check_range(self.trim_target, f"operating point {name}", THRUST_N if self.trim == "thrust" else SHAFT_POWER_W,
                        "N" if self.trim == "thrust" else "W")

    @property
    def trim_label(self) -> str:
        """``windmilling``, or the kind and target as on the command line (``thrust:2500``)."""
        if self.trim == "windmilling":
            return "windmilling"
        value = self.trim_target / DEG_TO_RAD if self.trim == "collective" else self.trim_target
        return f"{self.trim}:{value:.10g}"

    @classmethod
    def from_dict(cls, t: TomlTable) -> "OperatingPoint":
        kind = t.string("trim", "windmilling")
        target = None
        if kind in TRIM_TARGET_FIELDS:
            target = t.number(TRIM_TARGET_FIELDS[kind])
            if kind == "collective":
                target *= DEG_TO_RAD
        for other_kind, field_name in TRIM_TARGET_FIELDS.items():
            if other_kind != kind and field_name in t.data:
                raise InputError(f"{t.where}: {field_name} is the target of a {other_kind} trim, but trim = {kind!r}")
        out = cls(
            airspeed_m_s=t.number("airspeed_m_s"),
            rotor_speed_rad_s=rpm_to_rad_s(t.number("rotor_speed_rpm")),
            density_kg_m3=t.number("density_kg_m3", SEA_LEVEL_DENSITY_KG_M3),
            speed_of_sound_m_s=t.number("speed_of_sound_m_s", SEA_LEVEL_SPEED_OF_SOUND_M_S),
            trim=kind, trim_target=target,
        )
        t.finish()
        return out


def parse_trim(text: str) -> tuple[str, float | None]:
    """``windmilling``, ``collective:DEG``, ``thrust:N`` or ``power:W`` (command line) as the trim kind
    and its SI target (collective in rad)."""
    kind, sep, value = text.partition(":")
    if kind not in TRIM_KINDS:
        raise InputError(f"unknown trim {text!r}: use windmilling, collective:DEG, thrust:N or power:W")
    if kind == "windmilling":
        if sep:
            raise InputError("--trim windmilling takes no target")
        return kind, None
    try:
        number = float(value)
    except ValueError:
        raise InputError(f"--trim {kind} needs a number after the colon ({kind}:VALUE), got {value!r}") from None
    return kind, number * DEG_TO_RAD if kind == "collective" else number


@dataclass(frozen=True)
class Propeller:
    """An isolated propeller: the input of identification.

    Parameters
    ----------
    name : str
        Short name, e.g. ``"g5"``.
    n_blades : int
        Number of blades.
    rotation : str
        ``"clockwise"`` or ``"counterclockwise"`` seen from the front.
    radius_m : float
        Tip radius R [m].
    blade, airfoil, hub : Blade, Airfoil, Hub
    reference : OperatingPoint
        The reference operating point.
    variant : str
        Name of the blade-parameter variant applied (``"nominal"`` if none).
    """

    name: str
    n_blades: int
    rotation: str
    radius_m: float
    blade: Blade
    airfoil: Airfoil
    hub: Hub
    reference: OperatingPoint
    variant: str = "nominal"

    def __post_init__(self):
        if not NAME_PATTERN.fullmatch(self.name):
            raise InputError(f"propeller name {self.name!r} must be letters, digits, '_', '-' or '.'")
        if not NAME_PATTERN.fullmatch(self.variant):
            raise InputError(f"variant name {self.variant!r} must be letters, digits, '_', '-' or '.'")
        if not (isinstance(self.n_blades, int) and 2 <= self.n_blades <= 12):
            raise InputError(f"propeller n_blades must be an integer from 3 to 12, got {self.n_blades}")
        if self.n_blades == 2:
            raise InputError("propeller n_blades = 2 is not supported: a two-bladed rotor has periodic coefficients in "
                             "the fixed frame, so no time-invariant 6x6 transfer matrix exists for it (docs/hubs.md#hub-types)")
        if self.rotation not in ROTATIONS:
            raise InputError(f"propeller rotation must be 'clockwise' or 'counterclockwise', got {self.rotation!r}")
        check_range(self.radius_m, "propeller radius_m", RADIUS_M, "m")
        if self.radius_m <= self.blade.root_radius_m:
            raise InputError(f"propeller radius_m ({self.radius_m}) must exceed the blade root_radius_m "
                             f"({self.blade.root_radius_m})")
        self._check_tables_cover_the_blade()
        # piecewise linear between stations: the extremes lie at the stations or the blade's ends
        root, tip = self.blade.root_radius_m, self.radius_m
        stations = [x for d in self._radial_tables().values() for x in d.r_m if root <= x <= tip]
        r = np.union1d(np.linspace(root, tip, 101), stations)
        if np.any(self.blade.chord_m(r) < CHORD_M[0]):
            raise InputError(f"blade chord_m must be at least {CHORD_M[0]:g} m from the root to the tip")
        if np.any(self.blade.chord_m(r) > 0.5 * self.radius_m):
            raise InputError("blade chord_m exceeds half the radius: not a propeller blade")
        mass = self.blade.mass_per_length_kg_m(r)
        if np.any(mass < MASS_PER_LENGTH_KG_M[0]) or np.any(mass > MASS_PER_LENGTH_KG_M[1]):
            raise InputError(f"blade mass_per_length_kg_m must lie in [{MASS_PER_LENGTH_KG_M[0]:g}, "
                             f"{MASS_PER_LENGTH_KG_M[1]:g}] kg/m from the root to the tip")
        coeff = self.airfoil.coefficients(r, self.radius_m)
        if np.any(coeff["CLa"] <= 0.0):
            raise InputError("airfoil lift slope CLa must be positive along the whole blade")
        if np.any(coeff["CLa"] > 4.0 * math.pi):
            raise InputError("airfoil lift slope CLa exceeds 4π /rad: unphysical")
        # The CD0 gradient variant of docs/models.md#blade-parameter-variants makes CD0 slightly negative at the root (−0.009); allow
        # that, refuse what no airfoil does.
        if np.any(coeff["CD0"] < -0.05) or np.any(coeff["CD0"] > 0.5):
            raise InputError("airfoil drag CD0 must stay within [-0.05, 0.5] along the blade")
        if np.any(np.abs(coeff["CL0"]) > 2.0):
            raise InputError("airfoil |CL0| exceeds 2: unphysical for a linear polar")
        if np.any(np.abs(coeff["CMa"]) > 2.0 * math.pi):
            raise InputError("airfoil |CMa| exceeds 2π /rad: unphysical")
        el = self.blade.elastic
        if el is not None:
            for name in ("EI_oop_N_m2", "EI_ip_N_m2", "GJ_N_m2"):
                values = getattr(el, name)(r)
                if np.any(values < STIFFNESS_N_M2[0]) or np.any(values > STIFFNESS_N_M2[1]):
                    raise InputError(f"blade.elastic {name} must lie in [{STIFFNESS_N_M2[0]:g}, {STIFFNESS_N_M2[1]:g}] "
                                     "N m^2 from the root to the tip")
            if el.n_segments > self.blade.n_sections or self.blade.n_sections % el.n_segments:
                raise InputError(f"blade n_sections ({self.blade.n_sections}) must be a multiple of "
                                 f"blade.elastic n_segments ({el.n_segments})")
        if abs(self.blade.sweep_m) > 0.5 * self.radius_m:
            raise InputError("blade sweep_m exceeds half the radius: unphysical")
        if self.hub.hinge_radius_m is not None and not self.hub.hinge_radius_m < self.blade.root_radius_m:
            raise InputError(f"hub hinge_radius_m ({self.hub.hinge_radius_m:g} m) must lie inside the blade root "
                             f"radius ({self.blade.root_radius_m:g} m): the flap hinge sits in the hub")

    def _radial_tables(self) -> dict:
        """The blade's radial tables by their field names."""
        out = {"blade chord_m": self.blade.chord_m, "blade mass_per_length_kg_m": self.blade.mass_per_length_kg_m}
        if self.blade.elastic is not None:
            out.update({f"blade.elastic {n}": getattr(self.blade.elastic, n) for n in ("EI_oop_N_m2", "EI_ip_N_m2",
                                                                                      "GJ_N_m2")})
        return out

    def _check_tables_cover_the_blade(self) -> None:
        """Refuse a radial table that does not reach from the blade root to the tip: what lies beyond
        its stations would be extrapolated from its end segments, a value nobody gave."""
        root, tip = self.blade.root_radius_m, self.radius_m
        for name, d in self._radial_tables().items():
            first, last = d.r_m[0], d.r_m[-1]
            if first > root + RADIAL_TOLERANCE_M or last < tip - RADIAL_TOLERANCE_M:
                raise InputError(f"{name}: its stations cover {first:g}–{last:g} m, not the blade from the root "
                                 f"({root:g} m) to the tip ({tip:g} m); tables are not extrapolated: give values at "
                                 "both ends")

    @property
    def spin_sign(self) -> float:
        """Sign of the spin vector along the hub x axis: −1 for clockwise seen from the front."""
        return spin_sign(self.rotation)

    @classmethod
    def from_dict(cls, data: dict, source: str = "input") -> "Propeller":
        top = TomlTable(data, source)
        p = top.table("propeller")
        name, n_blades = p.string("name"), p.integer("n_blades")
        rotation, radius = p.string("rotation"), p.number("radius_m")
        p.finish()
        blade = Blade.from_dict(top.table("blade"), radius)
        a, h, o = top.table("airfoil"), top.table("hub"), top.table("operating_point")
        top.used.update({"identification", "trim"})
        top.finish()
        return cls(name=name, n_blades=n_blades, rotation=rotation, radius_m=radius, blade=blade,
                   airfoil=Airfoil.from_dict(a), hub=Hub.from_dict(h), reference=OperatingPoint.from_dict(o))



def load_propeller(path: str | Path) -> tuple[Propeller, IdentificationSettings]:
    """Read a propeller TOML file (or a shipped propeller by name, e.g. ``"g5"``): the propeller and
    its (optional) identification settings."""
    path = locate(path, "propeller")
    data = read_toml(path)
    source = path.name
    with name_errors_by_file(source):
        prop = Propeller.from_dict(data, source)
        top = TomlTable(data, source)
        trim_t = top.optional_table("trim")
        ident_t = top.optional_table("identification")
        settings = IdentificationSettings.from_dict(ident_t, TrimSettings.from_dict(trim_t))
    return prop, settings

