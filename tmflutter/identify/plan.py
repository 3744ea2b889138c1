"""What the runs of an identification are: the checks of its inputs, the model each run is built
from, the pulses (amplitudes, a mirrored pair, the fast method's cut records, a flapping hub's
halved step), the list of runs per operating point, and the digest of everything the result
depends on."""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass, fields, replace
from functools import lru_cache
from typing import Sequence

import numpy as np

from .. import __version__
from ..errors import InputError
from ..limits import MACH_LIMIT, MACH_WARNING
from ..inputs.case import Case
from ..inputs.propeller import Airfoil, Blade, Hub, OperatingPoint, Propeller
from ..inputs.settings import IdentificationSettings
from ..model.inflow import SteadyInflow
from ..model.mjmodel import CompiledModel, build_model
from ..model.simulate import Trajectory, pulse_trajectory
from ..model.trim import TrimResult, initial_collective
from ..units import rad_s_to_rpm

ROTATIONAL_DOFS = (3, 4, 5)
HUB_BASE_FIELDS = ("mass_kg", "polar_inertia_kg_m2", "diametral_inertia_kg_m2")
# Largest rotor rotation per time step [rad]: beyond it the blade-frame sampling of the unsteady
# aerodynamics (and of the pulse response) degrades (4 % in H at 0.17 rad).
MAX_SPIN_PER_STEP_RAD = 0.06
# The carrier armature prescribes the hub motion against the rotor's inertia: the motion yields by
# ~mass/armature, so the rotor may weigh at most this share of the armature (1e-5 error in H).
ARMATURE_SHARE = 1e-5

# Products of two once-per-revolution blade perturbations load a blade at 0 and 2/rev; gathered
# into the fixed frame through once-per-revolution they give hub loads at harmonics 1 and 3 of the
# rotation, which cancel over the blades unless the blade count divides 3.  On a three-bladed rotor
# the second-order response of a pulse therefore depends on the azimuth it starts at and leaks
# into H in proportion to the amplitude (X3 at a quarter of cruise: 0.7 % of Cz_θ at 1e-4 rad,
# 2.7 % at 4e-4, a 27 % disagreement of the small pair Cy_θ / Cz_ψ).  There the second pulse
# mirrors the first and H is the odd part of the two responses: every even order cancels exactly,
# and the even part is what the linearity check reports (the lowest nonlinearity; a cubic one is not
# checked there, and ``linearity_factor`` does not apply).
MIRRORED = "H = (H(+a) + H(-a)) / 2, the odd part of mirrored pulses (a rotor of 3 blades)"

# The fast method (docs/theory.md#fast-identification).  An isotropic rotor's z and ψ columns are its y and θ ones turned by
# 90° about the spin axis (G5 rigid and elastic: 1e-9 of the measured ones); the second amplitude
# only for y and θ (one per amplitude setting), on cut records; and a record cut at FAST_RECORD_S with the rest of each
# response carried to infinity by the decaying modes a matrix pencil fits to its last part — the
# DTFT of a sum of decaying exponentials is a geometric series.  Measured against 1 s records
# (the θ column on 0–20 Hz): G5 elastic 7.5e-6 at 0.3 s (truncated: 8e-3), 6.6e-7 at 0.4 s; the
# articulated G5 2.7e-8 and X3 elastic 3.4e-11 at 0.4 s.  Over the paper study's 38 configurations
# rigid blades give the full method's ω_stab and V_F at 0.3 s to the digits shown; elastic ones at
# 0.3 s reach 0.09 % of ω_stab (EI_oop +), at 0.4 s 0.024 %: elastic records are 0.4 s.
FAST_RECORD_S = {"rigid": 0.3, "elastic": 0.4}
FAST_DOFS = (0, 1, 3, 4)
# Without air the rotor is rigid and locked on its prescribed hub: its loads are exactly the
# reference run's once the pulse has ended (G5, articulated, X3, rigid and elastic: 0.0), so the
# fast method's runs without air end NO_AIR_AFTER_PULSE_S after the pulse (checked in every run).
NO_AIR_AFTER_PULSE_S = 0.004
# The linearity check compares the two amplitudes' transforms over the same record; the DTFT of a
# cut record is linear in the response, so a cut record checks linearity as well as a whole one.
# The fast method's second-amplitude runs — y and θ, one per amplitude setting (translation and
# rotation) — end LINEARITY_RECORD_S after the lead.
LINEARITY_RECORD_S = 0.15
LINEARITY_DOFS = (1, 4)
FAST = ("z and psi columns from the rotor's isotropy, linearity on y and theta only (cut records), records of at most "
        + ", ".join(f"{t:g} s ({b} blades)" for b, t in FAST_RECORD_S.items()) + " with a fitted modal tail")

# A flapping hub's free flap hinges carry the blades' aerodynamic flap damping, applied explicitly
# in the step: the whirl modes coupled with the flap move to first order in the time step (the
# articulated G5's ω_stab by +1.0 % from 2e-4 s to zero, the critical damping by −0.02), so its H
# is extrapolated from the step and half of it, H = 2 H(Δt/2) − H(Δt), which leaves 1e-5 of ω_stab.
# The runs without air (hinges locked, nothing free) are made at Δt only: their part of H changes
# with the step as (ωΔt)²/12, 5e-5 at 20 Hz; so is the second pulse amplitude, which only serves
# the linearity check.
RICHARDSON = "H = 2 H(dt/2) - H(dt), runs with air at the first amplitude"


@lru_cache(maxsize=8)
def compiled_model(prop: Propeller, collective_rad: float, blades: str, settings: IdentificationSettings,
                   locked_hub: tuple[float, ...] | None = None) -> CompiledModel:
    """The compiled MuJoCo model of the propeller, built once per process for the checks, the runs
    and the rotor's mass properties (``model.mjmodel.build_model``)."""
    return build_model(prop, collective_rad, blades, settings, locked_hub)


def model_settings(settings: IdentificationSettings, blades: str, timestep_s: float) -> IdentificationSettings:
    """The settings a run's model is built with: at the run's time step (the no-air runs of an
    elastic propeller simulate rigid blades at the elastic step)."""
    return replace(settings, timestep_s=timestep_s) if blades == "rigid" else settings


@dataclass(frozen=True)
class RunJob:
    """One simulation of an identification: a pulse in one DOF (or none) at one air density.

    ``blades`` is the model simulated: for the no-air runs of an elastic propeller it is ``rigid``
    (the blades locked: an elastic run without air rings on in its lightly damped modes;
    docs/theory.md#elastic-blades), at the elastic time step of the case.  The no-air
    runs of a flapping hub lock its flap hinges or gimbal as well (``locked_hub``, at their trimmed
    angles): free and undamped without air, they would ring through the record; the flapping
    rotor's own inertial response stays in H with the aerodynamics.
    """

    case: Case
    collective_rad: float
    blades: str
    dof: int | None
    amplitude: float
    density_kg_m3: float
    blade_qpos: tuple[float, ...] = ()
    locked_hub: tuple[float, ...] | None = None
    inflow: SteadyInflow | None = None
    record_s: float | None = None  # a shorter record than the case's (the fast method)

    @property
    def n_steps(self) -> int:
        s = self.case.settings
        record = s.record_s if self.record_s is None else min(s.record_s, self.record_s)
        return int(round((s.lead_s + record) / self.case.timestep_s))

    def trajectory(self) -> Trajectory:
        s = self.case.settings
        if self.dof is None:
            return Trajectory.still(self.n_steps, self.case.timestep_s)
        return pulse_trajectory(self.n_steps, self.case.timestep_s, self.dof, self.amplitude, s.lead_s, s.pulse_width_s)


def pulse_amplitude(settings: IdentificationSettings, dof: int) -> float:
    """The first pulse amplitude in hub DOF ``dof`` [m or rad]."""
    return settings.rotation_amplitude_rad if dof in ROTATIONAL_DOFS else settings.translation_amplitude_m


def mirrored_pulses(prop: Propeller) -> bool:
    """Whether the pulses come as a mirrored pair (+a, −a) instead of a and linearity_factor × a."""
    return 3 % prop.n_blades == 0


def pulse_factors(case: Case) -> tuple[float, float]:
    """The two pulse amplitudes as multiples of the first."""
    return (1.0, -1.0) if mirrored_pulses(case.propeller) else (1.0, case.settings.linearity_factor)


def check_fast(prop: Propeller) -> None:
    """The fast method's isotropy shortcut holds only for a rotor of three or more blades."""
    if prop.n_blades < 3:
        raise InputError(f"--method fast takes the z and ψ columns from the rotor's isotropy, which a "
                         f"{prop.n_blades}-bladed rotor does not have: use --method full")


def fast_case(case: Case) -> Case:
    """The case at the fast method's record length for its blade model."""
    s = case.settings
    return replace(case, settings=replace(s, record_s=min(s.record_s, FAST_RECORD_S[case.blades])))


def halved_step(case: Case) -> Case:
    """The case at half its blade model's time step."""
    s = case.settings
    half = (replace(s, timestep_s=0.5 * s.timestep_s) if case.blades == "rigid"
            else replace(s, elastic_timestep_s=0.5 * s.elastic_timestep_s))
    return replace(case, settings=half)


def hub_angles(case: Case, trim: TrimResult) -> tuple[float, ...]:
    """The trimmed angles of a flapping hub's joints (the flap hinges in blade order, or the gimbal's
    two axes) from the trim's equilibrium of all rotor joints [rad]."""
    cm = compiled_model(case.propeller, trim.collective_rad, case.blades, case.settings)
    return tuple(float(q) for q, kind in zip(trim.blade_qpos, cm.blade_kind) if kind in ("flap", "gimbal"))


def jobs_for(case: Case, trim: TrimResult) -> list[RunJob]:
    """Per density (with air, then without): a reference run and a pulse in each DOF at the two
    amplitudes (the fast method: x, y, φ, θ, and y and θ again at the second on cut records).  All runs of an operating
    point share the time step of the blade model."""
    jobs = []
    settings = case.settings
    fast = settings.method == "fast"
    locked = hub_angles(case, trim) if case.propeller.hub.flapping else None
    no_air_record = settings.pulse_width_s + NO_AIR_AFTER_PULSE_S if fast else None
    for density, model, qpos, lock in ((case.operating_point.density_kg_m3, case.blades, tuple(trim.blade_qpos), None),
                                       (0.0, "rigid", (), locked)):
        base = RunJob(case, trim.collective_rad, model, None, 0.0, density, qpos, lock,
                      trim.inflow if density > 0.0 else None, None if density > 0.0 else no_air_record)
        jobs.append(base)
        first, second = pulse_factors(case)
        for factor in (first, second):
            for dof in (FAST_DOFS if fast and not settings.isotropy_check else range(6)):
                job = replace(base, dof=dof, amplitude=factor * pulse_amplitude(settings, dof))
                if fast and factor == second and second > 0.0:
                    if dof not in LINEARITY_DOFS:
                        continue  # the linearity check of the fast method: y and θ, on cut records
                    job = replace(job, record_s=min(LINEARITY_RECORD_S, base.record_s or LINEARITY_RECORD_S))
                jobs.append(job)
    return jobs


def jobs_with_air(case: Case, trim: TrimResult) -> list[RunJob]:
    """The runs a flapping hub makes again at half the step (``RICHARDSON``): those with air, at the
    first amplitude (both of a mirrored pair)."""
    second = pulse_factors(case)[1]
    return [j for j in jobs_for(case, trim) if j.density_kg_m3 > 0.0 and
            (j.dof is None or second < 0.0 or math.isclose(j.amplitude, pulse_amplitude(case.settings, j.dof)))]


def runs_per_operating_point(case: Case) -> int:
    """The runs one operating point of the case makes (before any fallback), for the progress bar."""
    settings = case.settings
    # per density a reference and six DOFs at two amplitudes; a flapping hub's half step: 7 with air
    # (13 with mirrored pulses); the fast method pulses four DOFs (six with the isotropy check), y and θ
    # again on cut records (or each twice if mirrored); an operating point fallen back adds the full's
    mirrored = mirrored_pulses(case.propeller)
    pulsed = 6 if settings.isotropy_check else len(FAST_DOFS)  # (the fast method's)
    per_density = (1 + (2 * pulsed if mirrored else pulsed + len(LINEARITY_DOFS))) if settings.method == "fast" else 13
    first_amplitude = (1 + (2 * pulsed if mirrored else pulsed)) if settings.method == "fast" else (13 if mirrored else 7)
    return 2 * per_density + (first_amplitude if case.propeller.hub.flapping else 0)


def as_cases(cases: Case | Sequence[Case]) -> list[Case]:
    """The cases of one identification: one configuration at one or more operating points."""
    cases = [cases] if isinstance(cases, Case) else list(cases)
    if not cases:
        raise InputError("no operating point to identify")
    first = cases[0]
    for c in cases[1:]:
        if replace(c, operating_point=first.operating_point) != first:
            raise InputError(f"one identification holds one configuration: {c.label} differs from {first.label}")
    return cases


def trim_kind(ops) -> str:
    """The one trim kind of an identification's operating points."""
    kinds = {o.trim for o in ops}
    if len(kinds) != 1:
        raise InputError(f"one identification holds one trim kind, got {', '.join(sorted(kinds))}")
    return kinds.pop()


def check_operating_points(cases: Case | Sequence[Case]) -> list[str]:
    """Refuse operating points the identification cannot resolve; return warnings for those
    outside the strip theory's validity (helical tip Mach number)."""
    warnings = []
    for case in ([cases] if isinstance(cases, Case) else cases):
        op, prop = case.operating_point, case.propeller
        turns = op.rotor_speed_rad_s * case.settings.record_s / (2.0 * math.pi)
        if turns < 1.0:
            raise InputError(f"the rotor turns {turns:.3g} times during the {case.settings.record_s:g} s record at "
                             f"{rad_s_to_rpm(op.rotor_speed_rad_s):.5g} rpm: the identification needs at least one "
                             "revolution (raise the rotor speed or [identification] record_s)")
        mass = prop.hub.mass_kg + prop.n_blades * _blade_mass(prop)
        if mass > ARMATURE_SHARE * case.settings.carrier_armature:
            raise InputError(f"the rotor's mass ({mass:.4g} kg) exceeds {ARMATURE_SHARE:g} of the carrier armature "
                             f"({case.settings.carrier_armature:g}): the prescribed hub motion would yield to it "
                             "(raise [identification] carrier_armature)")
        spin = op.rotor_speed_rad_s * case.timestep_s
        if spin > MAX_SPIN_PER_STEP_RAD:
            raise InputError(f"the rotor turns {spin:.3g} rad per time step at {rad_s_to_rpm(op.rotor_speed_rad_s):.5g} "
                             f"rpm: lower the time step to at most {MAX_SPIN_PER_STEP_RAD / op.rotor_speed_rad_s:.3g} s "
                             "(--timestep, or [identification] timestep_s / elastic_timestep_s)")
        if prop.hub.flapping:  # the model's own checks (a flap spring the time step cannot hold) before any run
            compiled_model(prop, initial_collective(prop, op), case.blades, case.settings)
        tip_mach = math.hypot(op.airspeed_m_s, op.rotor_speed_rad_s * prop.radius_m) / op.speed_of_sound_m_s
        where = (f"at V = {op.airspeed_m_s:.4g} m/s, {rad_s_to_rpm(op.rotor_speed_rad_s):.5g} rpm, speed of sound "
                 f"{op.speed_of_sound_m_s:.4g} m/s")
        if tip_mach > MACH_LIMIT:
            raise InputError(f"the blade tip's helical Mach number is {tip_mach:.3g} {where}: beyond {MACH_LIMIT:g}, "
                             "where the strip theory has no transonic model")
        if tip_mach > MACH_WARNING:
            warnings.append(f"helical tip Mach number {tip_mach:.2f} {where}: incompressible strip theory is far "
                            "outside its validity")
    return warnings


def _blade_mass(prop: Propeller) -> float:
    """Mass of one blade [kg] (midpoint rule on its strips)."""
    edges = np.linspace(prop.blade.root_radius_m, prop.radius_m, prop.blade.n_sections + 1)
    mid = 0.5 * (edges[1:] + edges[:-1])
    return float(np.sum(prop.blade.mass_per_length_kg_m(mid) * np.diff(edges)))


def inputs_digest(cases: Case | Sequence[Case]) -> str:
    """SHA-256 of everything an identification depends on (model, settings, software version)."""
    cases = as_cases(cases)
    first = cases[0]
    propeller = asdict(first.propeller)
    # the hub's flap fields at their defaults (a rigid hub) leave the digest as it was before hub
    # types existed: the same input, the same files and caches
    defaults = {f.name: f.default for f in fields(Hub)}
    propeller["hub"] = {k: v for k, v in propeller["hub"].items() if k in HUB_BASE_FIELDS or v != defaults[k]}
    # likewise the fields added with powered trims (docs/operating-points.md) at their defaults
    propeller["airfoil"] = _without_defaults(propeller["airfoil"], Airfoil, ("alpha_limit_rad",))
    propeller["blade"] = _without_defaults(propeller["blade"], Blade, ("sweep_kind",))  # (the geometric sweep: docs/models.md#blade-parameter-variants)
    propeller["reference"] = _without_defaults(propeller["reference"], OperatingPoint, ("trim", "trim_target"))
    points = [_without_defaults(asdict(c.operating_point), OperatingPoint, ("trim", "trim_target")) for c in cases]
    payload = {"propeller": propeller, "operating_points": points,
               "blades": first.blades, "aero_model": first.aero_model,
               "settings": settings_payload(first.settings),
               "software_version": __version__}
    text = json.dumps(payload, sort_keys=True, default=float)
    return hashlib.sha256(text.encode()).hexdigest()


def settings_payload(settings: IdentificationSettings) -> dict:
    """The settings as the digest and the file hold them: without the method when it is ``full``
    (the files and caches made before there was a choice are full-method ones), with it otherwise —
    whichever method is the default, the two never share a digest."""
    d = asdict(settings)
    if d["method"] == "full":
        del d["method"]
    if not d["isotropy_check"] or settings.method == "full":  # the full method always measures it
        del d["isotropy_check"]
    return d


def _without_defaults(d: dict, cls, names: tuple[str, ...]) -> dict:
    """``d`` without the fields ``names`` of dataclass ``cls`` that hold their default."""
    defaults = {f.name: f.default for f in fields(cls)}
    return {k: v for k, v in d.items() if k not in names or v != defaults[k]}
