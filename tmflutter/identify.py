"""Pulse identification of the propeller's hub transfer matrix H(iω).

Per operating point: trim to windmilling; one reference run and one run per hub DOF with a
smooth pulse of prescribed hub motion (at two amplitudes, for the linearity check; mirrored for a
three-bladed rotor, see ``mirrored_pulses``); the same runs without air.  Each column of H is the DTFT of (loads − reference loads) over the DTFT of the pulse,
evaluated directly on the base frequencies.  The inertial and gyroscopic part — the no-air
identification — is subtracted and stored as ``H_inertial`` (exact for rigid blades: the prescribed
motion and the rotor kinematics are identical with and without air).
"""

from __future__ import annotations

import hashlib
import json
import math
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, fields, replace
from datetime import datetime, timezone
from functools import lru_cache
from typing import Sequence

import numpy as np

from . import __version__
from .conventions import DOF_NAMES
from .derivatives import fit_derivatives, isotropy_error
from .errors import InputError, SimulationError
from .inputs.case import Case
from .inputs.propeller import Airfoil, Blade, Hub, OperatingPoint, Propeller
from .inputs.settings import IdentificationSettings
from .modal_fit import ModalFit, matrix_pencil
from .model.inflow import SteadyInflow
from .model.mjmodel import CompiledModel, build_model
from .model.simulate import Trajectory, pulse_trajectory, simulate
from .model.trim import TrimResult, initial_collective, trim_rotor
from .present.progress import Progress
from .transfer_matrix import TransferMatrix, comparable_units
from .units import rad_s_to_rpm
from .workers import one_blas_thread, pool_context, worker_init

ROTATIONAL_DOFS = (3, 4, 5)
HUB_BASE_FIELDS = ("mass_kg", "polar_inertia_kg_m2", "diametral_inertia_kg_m2")
# Largest rotor rotation per time step [rad]: beyond it the blade-frame sampling of the unsteady
# aerodynamics (and of the pulse response) degrades (4 % in H at 0.17 rad).
MAX_SPIN_PER_STEP_RAD = 0.06
# The carrier armature prescribes the hub motion against the rotor's inertia: the motion yields by
# ~mass/armature, so the rotor may weigh at most this share of the armature (1e-5 error in H).
ARMATURE_SHARE = 1e-5


def _frequency_kernel(n_steps: int, dt: float, omega: np.ndarray) -> np.ndarray:
    """exp(−iωt) on (n_freq, n_steps) at t = k dt: the DTFT evaluated at the base frequencies
    (one per record length, step and frequency list: every run of an operating point shares it)."""
    return _kernel_cached(n_steps, dt, tuple(float(w) for w in omega))


@lru_cache(maxsize=4)
def _kernel_cached(n_steps: int, dt: float, omega: tuple[float, ...]) -> np.ndarray:
    kern = np.exp(-1j * np.outer(np.array(omega), np.arange(n_steps) * dt))
    kern.setflags(write=False)
    return kern


@dataclass(frozen=True)
class RunJob:
    """One simulation of an identification: a pulse in one DOF (or none) at one air density.

    ``blades`` is the model simulated: for the no-air runs of an elastic propeller it is ``rigid``
    (the blades locked, FIELD-NOTES pitfall 2), at the elastic time step of the case.  The no-air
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


@lru_cache(maxsize=8)
def _compiled(prop: Propeller, collective_rad: float, blades: str, settings: IdentificationSettings,
              locked_hub: tuple[float, ...] | None = None) -> CompiledModel:
    return build_model(prop, collective_rad, blades, settings, locked_hub)


def _model_settings(settings: IdentificationSettings, blades: str, timestep_s: float) -> IdentificationSettings:
    # the model of a run is built at the run's time step
    return replace(settings, timestep_s=timestep_s) if blades == "rigid" else settings


def run_job(job: RunJob) -> np.ndarray:
    """Hub loads (n_steps, 6) of one identification run."""
    case, op = job.case, job.case.operating_point
    cm = _compiled(case.propeller, job.collective_rad, job.blades,
                   _model_settings(case.settings, job.blades, case.timestep_s), job.locked_hub)
    what = "reference run" if job.dof is None else f"{DOF_NAMES[job.dof]} pulse run"
    if job.density_kg_m3 == 0.0:
        what += " without air"
    run = simulate(cm, job.trajectory(), op.rotor_speed_rad_s, case.propeller.spin_sign, op.airspeed_m_s,
                   job.density_kg_m3, case.aero_model, what=f"{what} at V = {op.airspeed_m_s:.4g} m/s",
                   blade_qpos=np.array(job.blade_qpos) if job.blade_qpos else None,
                   inflow=job.inflow if job.density_kg_m3 > 0.0 else None)
    return run.loads


def pulse_amplitude(settings: IdentificationSettings, dof: int) -> float:
    return settings.rotation_amplitude_rad if dof in ROTATIONAL_DOFS else settings.translation_amplitude_m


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


def mirrored_pulses(prop: Propeller) -> bool:
    """Whether the pulses come as a mirrored pair (+a, −a) instead of a and linearity_factor × a."""
    return 3 % prop.n_blades == 0


def pulse_factors(case: Case) -> tuple[float, float]:
    """The two pulse amplitudes as multiples of the first."""
    return (1.0, -1.0) if mirrored_pulses(case.propeller) else (1.0, case.settings.linearity_factor)


# The fast method (issue 17).  An isotropic rotor's z and ψ columns are its y and θ ones turned by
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
TAIL_ORDER = 32
TAIL_SAMPLES = 300
TAIL_RESIDUAL = 2e-2
TAIL_FLOOR = 1e-7  # a channel below this share of the run's peak load after the pulse has died out
# z from y and ψ from θ: the loads turn with the motion by +90° about x (F_y → F_z, F_z → −F_y)
ISOTROPY_TURN = np.array([[1, 0, 0, 0, 0, 0], [0, 0, -1, 0, 0, 0], [0, 1, 0, 0, 0, 0],
                          [0, 0, 0, 1, 0, 0], [0, 0, 0, 0, 0, -1], [0, 0, 0, 0, 1, 0]], float)


def check_fast(prop: Propeller) -> None:
    """The fast method's isotropy shortcut holds only for a rotor of three or more blades."""
    if prop.n_blades < 3:
        raise InputError(f"--method fast takes the z and ψ columns from the rotor's isotropy, which a "
                         f"{prop.n_blades}-bladed rotor does not have: use --method full")


def fast_case(case: Case) -> Case:
    """The case at the fast method's record length for its blade model."""
    s = case.settings
    return replace(case, settings=replace(s, record_s=min(s.record_s, FAST_RECORD_S[case.blades])))


def _jobs_for(case: Case, trim: TrimResult) -> list[RunJob]:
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


# A flapping hub's free flap hinges carry the blades' aerodynamic flap damping, applied explicitly
# in the step: the whirl modes coupled with the flap move to first order in the time step (the
# articulated G5's ω_stab by +1.0 % from 2e-4 s to zero, the critical damping by −0.02), so its H
# is extrapolated from the step and half of it, H = 2 H(Δt/2) − H(Δt), which leaves 1e-5 of ω_stab.
# The runs without air (hinges locked, nothing free) are made at Δt only: their part of H changes
# with the step as (ωΔt)²/12, 5e-5 at 20 Hz; so is the second pulse amplitude, which only serves
# the linearity check.
RICHARDSON = "H = 2 H(dt/2) - H(dt), runs with air at the first amplitude"


def halved_step(case: Case) -> Case:
    """The case at half its blade model's time step."""
    s = case.settings
    half = (replace(s, timestep_s=0.5 * s.timestep_s) if case.blades == "rigid"
            else replace(s, elastic_timestep_s=0.5 * s.elastic_timestep_s))
    return replace(case, settings=half)


def _identify_runs(case: Case, trim: TrimResult, executor, bar,
                   inertial=None) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray | None]:
    """The runs of one operating point at the case's time step: H, H_inertial and the aerodynamic H
    at each of the two pulse amplitudes (for the linearity check).  Given the inertial part
    (``inertial``, of another step), only the runs with air are made, at the first amplitude (both
    of a mirrored pair), and no H per amplitude is returned."""
    settings = case.settings
    first, second = pulse_factors(case)
    job_list = _jobs_for(case, trim)
    if inertial is not None:
        job_list = [j for j in job_list if j.density_kg_m3 > 0.0 and
                    (j.dof is None or second < 0.0 or math.isclose(j.amplitude, pulse_amplitude(settings, j.dof)))]
    results = {}
    if executor is None:
        for i, job in enumerate(job_list):
            results[i] = run_job(job)
            bar.update()
    else:
        futures = {i: executor.submit(run_job, job) for i, job in enumerate(job_list)}
        for i, fut in futures.items():
            results[i] = fut.result()
            bar.update()
    density = case.operating_point.density_kg_m3
    fast = settings.method == "fast"

    def part(rho):  # H of the runs at one density: the odd part of a mirrored pair
        H_a = _transfer(results, job_list, settings, rho, first)
        H = 0.5 * (H_a + _transfer(results, job_list, settings, rho, second)) if second < 0.0 else H_a
        # the isotropy check keeps the measured z and ψ columns until identify() has compared them
        return with_isotropic_columns(H) if fast and not settings.isotropy_check else H

    if inertial is not None:
        return part(density) - inertial, inertial, None, None
    H_in = part(0.0)
    # the fast method checks linearity on y and θ alone, both amplitudes cut to the second's record
    cut = next((j.n_steps for j in job_list if j.density_kg_m3 > 0.0 and j.record_s is not None), None)
    H_a, H_b = ((_transfer(results, job_list, settings, density, f, cut) - _transfer(results, job_list, settings, 0.0, f, cut))
                for f in (first, second))
    if fast and second > 0.0:
        keep = np.zeros(6, bool)
        keep[list(LINEARITY_DOFS)] = True
        H_a = np.where(keep, H_a, 0.0)
    return part(density) - H_in, H_in, H_a, H_b


def with_isotropic_columns(H: np.ndarray) -> np.ndarray:
    """H with its z and ψ columns made from the y and θ ones by the rotor's isotropy."""
    H = H.copy()
    H[:, :, 2] = H[:, :, 1] @ ISOTROPY_TURN.T
    H[:, :, 5] = H[:, :, 4] @ ISOTROPY_TURN.T
    return H


def hub_angles(case: Case, trim: TrimResult) -> tuple[float, ...]:
    """The trimmed angles of a flapping hub's joints (the flap hinges in blade order, or the gimbal's
    two axes) from the trim's equilibrium of all rotor joints [rad]."""
    cm = _compiled(case.propeller, trim.collective_rad, case.blades, case.settings)
    return tuple(float(q) for q, kind in zip(trim.blade_qpos, cm.blade_kind) if kind in ("flap", "gimbal"))


def _transfer(loads: dict, jobs: list[RunJob], settings: IdentificationSettings, density: float, factor: float,
              cut: int | None = None):
    """H from the runs at one density and pulse amplitude.  Each run is transformed over its own
    record (the fast method's are cut and carry a fitted tail), or over its first ``cut`` steps
    alone, without a tail (the linearity check)."""
    ref_index = next(i for i, j in enumerate(jobs) if j.dof is None and j.density_kg_m3 == density)
    ref = loads[ref_index]
    dt = jobs[ref_index].case.timestep_s
    H = np.zeros((len(settings.omega_rad_s), 6, 6), complex)
    for i, job in enumerate(jobs):
        if job.dof is None or job.density_kg_m3 != density:
            continue
        if not math.isclose(job.amplitude, factor * pulse_amplitude(settings, job.dof)):
            continue
        n = job.n_steps if cut is None else min(cut, job.n_steps)
        kern = _frequency_kernel(n, dt, settings.omega_rad_s)
        x_hat = kern @ job.trajectory().position[:n, job.dof]
        response = loads[i][:n] - ref[:n]
        f_hat = kern @ response
        if settings.method == "fast" and density == 0.0:
            _check_died_out(response, job)
        elif settings.method == "fast" and cut is None:
            f_hat = f_hat + modal_tail(response, dt, settings.omega_rad_s, settings.lead_s + settings.pulse_width_s)
        H[:, :, job.dof] = f_hat / x_hat[:, None]
    return H


def _check_died_out(response: np.ndarray, job: RunJob) -> None:
    """A fast run without air is cut just after its pulse: its loads must by then be the
    reference's (a rigid, locked rotor on a still hub), or the cut would lose part of H."""
    peak = np.max(np.abs(response))
    if np.max(np.abs(response[-2:])) > 1e-12 * peak:
        raise TailFitError(f"the {DOF_NAMES[job.dof]} pulse run without air still responds after its pulse "
                           f"({np.max(np.abs(response[-2:])) / peak:.1e} of its peak), which its cut record assumes "
                           "it does not")


class TailFitError(SimulationError):
    """A fast run's response tail does not fit decaying modes: its operating point is identified by
    the full method instead (the file records it)."""


def modal_tail(response: np.ndarray, dt: float, omega: np.ndarray, pulse_end_s: float) -> np.ndarray:
    """The DTFT (n_freq, 6) of a free response's continuation past its record: decaying modes fitted
    (matrix pencil) to the record after the pulse, each summed to infinity as a geometric series.
    A response that has died out has no tail; one that does not fit decaying modes raises
    ``TailFitError`` (its operating point then falls back to the full method)."""
    n = len(response)
    start = int(math.ceil((pulse_end_s + 0.01) / dt))
    window = response[start:]
    out = np.zeros((len(omega), response.shape[1]), complex)
    # channels whose response has died out (a locked rotor without air) carry no tail
    peak = np.max(np.abs(response), axis=0)
    active = np.max(np.abs(window), axis=0, initial=0.0) > TAIL_FLOOR * np.max(peak, initial=0.0)
    if window.shape[0] < 3 * TAIL_ORDER or not np.any(active):
        return out
    # decimated for speed, unless the decimated samples alias a mode the full-rate record shows (a
    # stiff flap hinge rings at ~700 Hz): the fit must reproduce every sample of the window
    dec = max(1, window.shape[0] // TAIL_SAMPLES)
    while True:
        with one_blas_thread():
            fit = matrix_pencil(window[::dec][:, active].T, dt * dec, TAIL_ORDER)
        # a pole that does not decay but carries no energy is the fit's rounding; one that carries
        # some would make the tail infinite: the record is too short or the response is not free
        lasting = fit.p.real >= 0.0
        kept = ModalFit(fit.p[~lasting], fit.residues[:, ~lasting], fit.energy[~lasting], fit.residual)
        seen = window[:, active].T
        miss = kept.reconstruct(np.arange(window.shape[0]) * dt) - seen
        residual = float(np.sqrt(np.mean(miss**2) / max(np.mean(seen**2), 1e-300)))
        if (residual <= TAIL_RESIDUAL and not np.any(fit.energy[lasting] > TAIL_FLOOR)) or dec == 1:
            break
        dec = max(1, dec // 4)
    if residual > TAIL_RESIDUAL or np.any(fit.energy[lasting] > TAIL_FLOOR):
        raise TailFitError(f"the response after the cut record is not a sum of decaying modes: fit residual "
                           f"{residual:.1e}, lasting energy {np.max(fit.energy[lasting], initial=0.0):.1e}")
    # the fit's sample k is step start + dec·k, so a pole's term at step m is R e^{p (m − start) dt}
    phase = np.exp(-1j * omega * dt)
    tail = np.zeros((len(omega), int(np.sum(active))), complex)
    for p, R in zip(kept.p, kept.residues.T):
        z = np.exp(p * dt)
        for Rc, zc in ((R, z), (np.conj(R), np.conj(z))) if p.imag > 0 else ((R, z),):
            # Σ_{m ≥ n} Rc zc^(m − start) e^{−iω m dt}
            geo = zc ** (n - start) * phase ** n / (1.0 - zc * phase)
            tail += geo[:, None] * Rc[None, :]
    out[:, active] = tail
    return out


def linearity_error(H_a: np.ndarray, H_b: np.ndarray) -> float:
    """Largest relative change of any column of H between two pulse amplitudes: per DOF column,
    max |ΔH| over loads and frequencies divided by max |H| of that column, rows scaled to
    comparable units by the caller."""
    errors = []
    for j in range(6):
        scale = np.max(np.abs(H_a[:, :, j]))
        if scale > 0.0:
            errors.append(np.max(np.abs(H_a[:, :, j] - H_b[:, :, j])) / scale)
    return float(max(errors)) if errors else 0.0


def _as_cases(cases: Case | Sequence[Case]) -> list[Case]:
    """The cases of one identification: one configuration at one or more operating points."""
    cases = [cases] if isinstance(cases, Case) else list(cases)
    if not cases:
        raise InputError("no operating point to identify")
    first = cases[0]
    for c in cases[1:]:
        if replace(c, operating_point=first.operating_point) != first:
            raise InputError(f"one identification holds one configuration: {c.label} differs from {first.label}")
    return cases


def inputs_digest(cases: Case | Sequence[Case]) -> str:
    """SHA-256 of everything an identification depends on (model, settings, software version)."""
    cases = _as_cases(cases)
    first = cases[0]
    propeller = asdict(first.propeller)
    # the hub's flap fields at their defaults (a rigid hub) leave the digest as it was before hub
    # types existed: the same input, the same files and caches
    defaults = {f.name: f.default for f in fields(Hub)}
    propeller["hub"] = {k: v for k, v in propeller["hub"].items() if k in HUB_BASE_FIELDS or v != defaults[k]}
    # likewise the fields added with powered trims (SPEC §10) at their defaults
    propeller["airfoil"] = _without_defaults(propeller["airfoil"], Airfoil, ("alpha_limit_rad",))
    propeller["blade"] = _without_defaults(propeller["blade"], Blade, ("sweep_kind",))  # (issue 18)
    propeller["reference"] = _without_defaults(propeller["reference"], OperatingPoint, ("trim", "trim_target"))
    points = [_without_defaults(asdict(c.operating_point), OperatingPoint, ("trim", "trim_target")) for c in cases]
    payload = {"propeller": propeller, "operating_points": points,
               "blades": first.blades, "aero_model": first.aero_model,
               "settings": _settings_payload(first.settings),
               "software_version": __version__}
    text = json.dumps(payload, sort_keys=True, default=float)
    return hashlib.sha256(text.encode()).hexdigest()


def _trim_kind(ops) -> str:
    """The one trim kind of an identification's operating points."""
    kinds = {o.trim for o in ops}
    if len(kinds) != 1:
        raise InputError(f"one identification holds one trim kind, got {', '.join(sorted(kinds))}")
    return kinds.pop()


def _settings_payload(settings: IdentificationSettings) -> dict:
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


def identify(cases: Case | Sequence[Case], jobs: int = 1, progress: bool = False,
             trims: Sequence[TrimResult] | None = None) -> TransferMatrix:
    """Trim and identify H at every operating point.

    Parameters
    ----------
    cases : Case or sequence of Case
        One configuration (propeller with its variant, blade and aerodynamic model, settings) at
        one or more operating points, in the order they are stored.
    jobs : int
        Worker processes for the pulse runs (1 runs them here).
    progress : bool
        Show a progress bar on stderr.
    trims : sequence of TrimResult, optional
        The trims of the cases (``model.trim.trim_rotor``), if the caller made them already.
    """
    cases = _as_cases(cases)
    _trim_kind([c.operating_point for c in cases])
    if jobs < 1:
        raise InputError("--jobs must be at least 1")
    first = cases[0]
    prop, settings = first.propeller, first.settings
    omega = settings.omega_rad_s
    n_op, n_f = len(cases), len(omega)
    H = np.zeros((n_op, n_f, 6, 6), complex)
    H_in = np.zeros_like(H)
    lin = np.zeros(n_op)
    given = list(trims) if trims is not None else None
    if given is not None and len(given) != n_op:
        raise InputError(f"{len(given)} trims given for {n_op} operating points")
    trims = []
    check_operating_points(cases)
    extrapolated = prop.hub.flapping
    mirrored = mirrored_pulses(prop)
    # per density a reference and six DOFs at two amplitudes; a flapping hub's half step: 7 with air
    # (13 with mirrored pulses); the fast method pulses four DOFs (six with the isotropy check), y and θ
    # again on cut records (or each twice if mirrored); an operating point fallen back adds the full's
    pulsed = 6 if settings.isotropy_check else len(FAST_DOFS)  # (the fast method's)
    per_density = (1 + (2 * pulsed if mirrored else pulsed + len(LINEARITY_DOFS))) if settings.method == "fast" else 13
    first_amplitude = (1 + (2 * pulsed if mirrored else pulsed)) if settings.method == "fast" else (13 if mirrored else 7)
    n_runs = 2 * per_density + (first_amplitude if extrapolated else 0)
    bar = Progress(n_op * (n_runs + 1), progress, f"identify {first.label}")
    executor = None
    fell_back = {}  # operating point → why the fast method's tail did not fit there
    try:
        if jobs > 1:
            executor = ProcessPoolExecutor(max_workers=jobs, mp_context=pool_context(), initializer=worker_init)
        for k, case in enumerate(cases):
            run_case = case
            if case.settings.method == "fast":
                check_fast(case.propeller)
                run_case = fast_case(case)
            trim = given[k] if given is not None else trim_rotor(run_case)
            trims.append(trim)
            bar.update()
            try:
                H[k], H_in[k], lin[k] = _operating_point(run_case, trim, executor, bar, prop.radius_m, extrapolated)
            except TailFitError as exc:  # this operating point by the full method, and the file says so
                fell_back[k] = str(exc)
                full = replace(case, settings=replace(case.settings, method="full"))
                H[k], H_in[k], lin[k] = _operating_point(full, trim, executor, bar, prop.radius_m, extrapolated)
    finally:
        bar.close()
        if executor is not None:
            executor.shutdown(cancel_futures=True)
    cm = _compiled(prop, trims[0].collective_rad, first.blades, settings)
    mass, diametral = cm.rotor_mass_properties()
    ops = [c.operating_point for c in cases]
    tm = TransferMatrix(
        propeller=prop.name, variant=prop.variant, blades=first.blades, aero_model=first.aero_model,
        radius_m=prop.radius_m, n_blades=prop.n_blades, polar_inertia_kg_m2=cm.polar_inertia_kg_m2,
        rotation=prop.rotation, rotor_mass_kg=mass, diametral_inertia_kg_m2=diametral,
        airspeed_m_s=np.array([o.airspeed_m_s for o in ops]),
        rotor_speed_rad_s=np.array([o.rotor_speed_rad_s for o in ops]),
        density_kg_m3=np.array([o.density_kg_m3 for o in ops]),
        collective_rad=np.array([t.collective_rad for t in trims]),
        thrust_N=np.array([t.thrust_N for t in trims]), torque_Nm=np.array([t.torque_Nm for t in trims]),
        omega_rad_s=omega, H=H, H_inertial=H_in, linearity_error=lin, isotropy_error=np.zeros(n_op),
        settings=dict(_settings_dict(settings), **({"time_step_extrapolation": RICHARDSON} if extrapolated else {}),
                      **({"pulse_pair": MIRRORED} if mirrored else {}),
                      **({"fast_fallback": "; ".join(f"full method at V = {ops[k].airspeed_m_s:.6g} m/s ({why})"
                                                     for k, why in sorted(fell_back.items()))} if fell_back else {})),
        created_utc=datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        inputs_sha256=inputs_digest(cases), trim=_trim_kind(ops),
        trim_target=np.array([math.nan if o.trim_target is None else o.trim_target for o in ops]))
    # measured z and ψ columns: the full method's, the isotropy check's, an operating point fallen back
    measured = np.array([settings.method == "full" or settings.isotropy_check or k in fell_back for k in range(n_op)])
    iso = isotropy_error(fit_derivatives(tm, settings.fit_band_hz)) if measured.any() else np.zeros(n_op)
    tm = replace(tm, isotropy_error=np.where(measured, iso, math.nan))  # NaN: z and ψ made from y and θ
    if settings.method == "fast" and settings.isotropy_check:  # measured, compared; H as without the check
        made = [k not in fell_back for k in range(n_op)]
        tm = replace(tm, H=np.array([with_isotropic_columns(h) if m else h for h, m in zip(tm.H, made)]),
                     H_inertial=np.array([with_isotropic_columns(h) if m else h for h, m in zip(tm.H_inertial, made)]))
    return tm


def _operating_point(case: Case, trim: TrimResult, executor, bar, radius_m: float,
                     extrapolated: bool) -> tuple[np.ndarray, np.ndarray, float]:
    """H, H_inertial and the linearity error of one trimmed operating point."""
    H, H_in, H_a, H_b = _identify_runs(case, trim, executor, bar)
    rows, cols = comparable_units(radius_m)
    # the linearity check compares the two pulse amplitudes at the case's step
    lin = linearity_error(H_a * rows[:, None] * cols, H_b * rows[:, None] * cols)
    if extrapolated:  # a flapping hub: the runs with air again at half the step (Richardson)
        H = 2.0 * _identify_runs(halved_step(case), trim, executor, bar, H_in)[0] - H
    return H, H_in, lin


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
            _compiled(prop, initial_collective(prop, op), case.blades, case.settings)
        tip_mach = math.hypot(op.airspeed_m_s, op.rotor_speed_rad_s * prop.radius_m) / op.speed_of_sound_m_s
        if tip_mach > 0.9:
            warnings.append(f"helical tip Mach number {tip_mach:.2f} at V = {op.airspeed_m_s:.4g} m/s, "
                            f"{rad_s_to_rpm(op.rotor_speed_rad_s):.5g} rpm: incompressible strip theory is far "
                            "outside its validity")
    return warnings


def _blade_mass(prop: Propeller) -> float:
    """Mass of one blade [kg] (midpoint rule on its strips)."""
    edges = np.linspace(prop.blade.root_radius_m, prop.radius_m, prop.blade.n_sections + 1)
    mid = 0.5 * (edges[1:] + edges[:-1])
    return float(np.sum(prop.blade.mass_per_length_kg_m(mid) * np.diff(edges)))


def _settings_dict(settings: IdentificationSettings) -> dict:
    d = _settings_payload(settings)
    d["trim"] = asdict(settings.trim)
    if settings.method == "fast":
        d["fast_identification"] = FAST
    return d
