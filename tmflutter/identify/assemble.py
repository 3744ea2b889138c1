"""From the runs' hub loads to the result: H per density and pulse amplitude (the odd part of a
mirrored pair, the fast method's isotropic columns), the inertial part subtracted, the linearity
error, and the ``TransferMatrix`` with the settings it was made with and its isotropy error."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from datetime import datetime, timezone

import numpy as np

from ..conventions import DOF_NAMES
from ..derivatives import fit_derivatives, isotropy_error
from ..inputs.case import Case
from ..inputs.propeller import Propeller
from ..inputs.settings import IdentificationSettings
from ..model.trim import TrimResult
from ..transfer_matrix import TransferMatrix, comparable_units
from .plan import (FAST, LINEARITY_DOFS, MIRRORED, RICHARDSON, RunJob, compiled_model, inputs_digest,
                   mirrored_pulses, pulse_amplitude, pulse_factors, settings_payload, trim_kind)
from .run import TailFitError, frequency_kernel, modal_tail

# z from y and ψ from θ: the loads turn with the motion by +90° about x (F_y → F_z, F_z → −F_y)
ISOTROPY_TURN = np.array([[1, 0, 0, 0, 0, 0], [0, 0, -1, 0, 0, 0], [0, 1, 0, 0, 0, 0],
                          [0, 0, 0, 1, 0, 0], [0, 0, 0, 0, 0, -1], [0, 0, 0, 0, 1, 0]], float)


@dataclass(frozen=True)
class IdentifiedPoint:
    """One operating point identified: its trim, H and H_inertial (n_freq, 6, 6) complex [SI], the
    linearity error [-], and why the fast method's tail did not fit there (None: it did, or the
    method is full)."""

    trim: TrimResult
    H: np.ndarray
    H_inertial: np.ndarray
    linearity_error: float
    fallback: str | None = None


def with_isotropic_columns(H: np.ndarray) -> np.ndarray:
    """H with its z and ψ columns made from the y and θ ones by the rotor's isotropy."""
    H = H.copy()
    H[:, :, 2] = H[:, :, 1] @ ISOTROPY_TURN.T
    H[:, :, 5] = H[:, :, 4] @ ISOTROPY_TURN.T
    return H


def measured_H(case: Case, jobs: list[RunJob], loads: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray, float]:
    """H (the aerodynamic part), H_inertial and the linearity error of one operating point's runs
    ``jobs`` (``plan.jobs_for``) with their hub loads, at the case's time step."""
    settings = case.settings
    first, second = pulse_factors(case)
    density = case.operating_point.density_kg_m3
    H_in = _density_part(case, jobs, loads, 0.0)
    # the fast method checks linearity on y and θ alone, both amplitudes cut to the second's record
    cut = next((j.n_steps for j in jobs if j.density_kg_m3 > 0.0 and j.record_s is not None), None)
    H_a, H_b = ((_transfer(loads, jobs, settings, density, f, cut) - _transfer(loads, jobs, settings, 0.0, f, cut))
                for f in (first, second))
    if settings.method == "fast" and second > 0.0:
        keep = np.zeros(6, bool)
        keep[list(LINEARITY_DOFS)] = True
        H_a = np.where(keep, H_a, 0.0)
    H = _density_part(case, jobs, loads, density) - H_in
    # the linearity check compares the two pulse amplitudes at the case's step
    rows, cols = comparable_units(case.propeller.radius_m)
    return H, H_in, linearity_error(H_a * rows[:, None] * cols, H_b * rows[:, None] * cols)


def aerodynamic_H(case: Case, jobs: list[RunJob], loads: list[np.ndarray], inertial: np.ndarray) -> np.ndarray:
    """H of the runs with air ``jobs`` (``plan.jobs_with_air``) less a given inertial part (of
    another time step)."""
    return _density_part(case, jobs, loads, case.operating_point.density_kg_m3) - inertial


def _density_part(case: Case, jobs: list[RunJob], loads: list[np.ndarray], density: float) -> np.ndarray:
    """H of the runs at one density: the first amplitude's, or the odd part of a mirrored pair."""
    settings = case.settings
    first, second = pulse_factors(case)
    H_a = _transfer(loads, jobs, settings, density, first)
    H = 0.5 * (H_a + _transfer(loads, jobs, settings, density, second)) if second < 0.0 else H_a
    # the isotropy check keeps the measured z and ψ columns until the isotropy error is measured
    return with_isotropic_columns(H) if settings.method == "fast" and not settings.isotropy_check else H


def _transfer(loads: list[np.ndarray], jobs: list[RunJob], settings: IdentificationSettings, density: float,
              factor: float, cut: int | None = None):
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
        kern = frequency_kernel(n, dt, settings.omega_rad_s)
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


def transfer_matrix(cases: list[Case], points: list[IdentifiedPoint]) -> TransferMatrix:
    """The identification's result: the operating points ``points`` of ``cases`` (one
    configuration), the rotor's mass properties, the settings and the isotropy error."""
    first = cases[0]
    prop, settings = first.propeller, first.settings
    trims = [p.trim for p in points]
    fell_back = {k: p.fallback for k, p in enumerate(points) if p.fallback is not None}
    cm = compiled_model(prop, trims[0].collective_rad, first.blades, settings)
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
        omega_rad_s=settings.omega_rad_s, H=np.array([p.H for p in points]),
        H_inertial=np.array([p.H_inertial for p in points]),
        linearity_error=np.array([p.linearity_error for p in points]), isotropy_error=np.zeros(len(cases)),
        settings=_file_settings(settings, prop, ops, fell_back),
        created_utc=datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        inputs_sha256=inputs_digest(cases), trim=trim_kind(ops),
        trim_target=np.array([math.nan if o.trim_target is None else o.trim_target for o in ops]))
    return _with_isotropy(tm, settings, fell_back)


def _file_settings(settings: IdentificationSettings, prop: Propeller, ops, fell_back: dict[int, str]) -> dict:
    """The settings the file records: the digest's, the trim's, and how H was made where that is
    not the plain full method (the fast method, a flapping hub's extrapolation, a mirrored pulse
    pair, the operating points fallen back to the full method and why)."""
    d = settings_payload(settings)
    d["trim"] = asdict(settings.trim)
    if settings.method == "fast":
        d["fast_identification"] = FAST
    if prop.hub.flapping:
        d["time_step_extrapolation"] = RICHARDSON
    if mirrored_pulses(prop):
        d["pulse_pair"] = MIRRORED
    if fell_back:
        d["fast_fallback"] = "; ".join(f"full method at V = {ops[k].airspeed_m_s:.6g} m/s ({why})"
                                       for k, why in sorted(fell_back.items()))
    return d


def _with_isotropy(tm: TransferMatrix, settings: IdentificationSettings, fell_back: dict[int, str]) -> TransferMatrix:
    """``tm`` with the isotropy error of its measured z and ψ columns (NaN where they were made from
    y and θ); the fast method's isotropy check then makes them from y and θ like the method without
    the check (an operating point fallen back keeps its measured ones)."""
    n_op = len(tm.airspeed_m_s)
    # measured z and ψ columns: the full method's, the isotropy check's, an operating point fallen back
    measured = np.array([settings.method == "full" or settings.isotropy_check or k in fell_back for k in range(n_op)])
    iso = isotropy_error(fit_derivatives(tm, settings.fit_band_hz)) if measured.any() else np.zeros(n_op)
    tm = replace(tm, isotropy_error=np.where(measured, iso, math.nan))  # NaN: z and ψ made from y and θ
    if settings.method == "fast" and settings.isotropy_check:  # measured, compared; H as without the check
        made = [k not in fell_back for k in range(n_op)]
        tm = replace(tm, H=np.array([with_isotropic_columns(h) if m else h for h, m in zip(tm.H, made)]),
                     H_inertial=np.array([with_isotropic_columns(h) if m else h for h, m in zip(tm.H_inertial, made)]))
    return tm
