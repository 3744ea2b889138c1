"""Direct time simulation of the propeller on the simplified pylon (docs/theory.md#the-simplified-pylon-model), the independent
check of the transfer-matrix chain.

The propeller model of the identification (same blades, sections and aerodynamics) is mounted on a
nacelle that pitches and yaws about the pivot a behind the rotor plane on springs of the given
support frequencies; the nacelle's own inertia makes up the pylon model's I_θ = I_ψ together with
the rotor's rigid-body inertia about the pivot.  Trimmed to windmilling, the rotor speed held, the
nacelle is released from a small pitch angle; the transient of pitch and yaw gives the whirl modes
by the matrix pencil method (``modal_fit``): frequency, damping ratio and whirl direction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from ..analysis.pylon import find_f_stab, pylon_modes, whirl_direction
from ..errors import InputError
from ..inputs.case import Case
from ..inputs.propeller import Propeller
from ..inputs.pylon import PylonModel
from ..inputs.settings import IdentificationSettings
from ..model import aero
from ..model.kernels import run_free_loop
from ..model.mjmodel import CARRIER_JOINTS, build_model, describe_model, mujoco_warnings, rotor_joints
from ..conventions import finite_or_none, is_unsteady
from ..model.inflow import set_inflow
from ..model.simulate import check_run, disc_bodies, mujoco_step_addresses
from ..model.trim import TrimResult, trim_rotor
from ..present.progress import Progress
from ..units import HZ_TO_RAD_S
from ..modal_fit import ModalFit, matrix_pencil, oscillatory_modes

MOUNT_JOINTS = ("pivot_theta", "pivot_psi")


@dataclass(frozen=True)
class TransientSettings:
    """Settings of the free-decay run and its modal fit.

    Parameters
    ----------
    duration_s : float
        Simulated time [s].
    initial_pitch_rad : float
        Pitch angle of the release [rad] (it excites both whirl modes).
    settle_s : float
        Start of the fitted window [s]: the first instants after the release carry the blades' and
        the flow states' own transients.
    sample_hz : float
        Sampling rate of the fitted signal after low-pass filtering [Hz].
    cutoff_hz : float
        Low-pass cut-off [Hz], above the whirl modes and below the blade-passage ripple.
    model_order : int
        Number of poles of the matrix pencil fit.
    timestep_s : float
        Simulation time step [s].  MuJoCo's integrators treat the gyroscopic coupling to first
        order in the step: without air they damp one whirl mode and excite the other by
        ζ ≈ ±2.6 Δt/1e-4 s × 1e-4 (±5e-4 at the identification's 2e-4 s), hence the finer default.
    """

    duration_s: float = 4.0
    initial_pitch_rad: float = 1e-3
    settle_s: float = 0.2
    sample_hz: float = 200.0
    cutoff_hz: float = 40.0
    model_order: int = 12
    timestep_s: float = 5e-5

    def __post_init__(self):
        for name in ("duration_s", "initial_pitch_rad", "sample_hz", "cutoff_hz", "timestep_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise InputError(f"time-domain {name} must be positive and finite, got {value}")
        if not 0.0 <= self.settle_s < 0.5 * self.duration_s:
            raise InputError(f"the time-domain run must last more than twice the settling time {self.settle_s:g} s "
                             f"(duration {self.duration_s:g} s)")
        if self.cutoff_hz >= 0.5 * self.sample_hz:
            raise InputError("time-domain cutoff_hz must stay below half the sample rate")
        if self.initial_pitch_rad > 0.02:
            raise InputError("time-domain initial_pitch_rad must be small (at most 0.02 rad): the comparison is "
                             "with a linear model")
        if not 4 <= self.model_order <= 60:
            raise InputError("time-domain model_order must lie in [4, 60]")
        if self.timestep_s > 1e-4:
            raise InputError("time-domain timestep_s must be at most 1e-4 s (the elastic blades' limit)")
        if self.duration_s / self.timestep_s > 2e6:
            raise InputError(f"a time-domain run of {self.duration_s:g} s at {self.timestep_s:g} s would take more than "
                             "2 million steps: shorten --duration")


@dataclass
class MountedModel:
    """The propeller on the pylon's pitch and yaw springs, compiled, with its indices."""

    model: mujoco.MjModel
    sections: aero.SectionTable
    mount_qpos: np.ndarray
    mount_dof: np.ndarray
    spin_qpos: int
    spin_dof: int
    hub_body: int
    blade_qpos: np.ndarray
    nacelle_inertia_kg_m2: float
    rotor_pivot_inertia_kg_m2: float


def build_mounted_model(prop: Propeller, collective_rad: float, blades: str, settings: IdentificationSettings,
                        pylon: PylonModel, f_pitch_hz: float, f_yaw_hz: float, timestep_s: float) -> MountedModel:
    """The identification's propeller model with its six prescribed carrier joints replaced by the
    pylon's pitch and yaw hinges about the pivot, springs K = I (2πf)² and the pylon's damping, at
    the time step ``timestep_s`` [s]."""
    desc = describe_model(prop, collective_rad, blades, settings)
    rigid = build_model(prop, collective_rad, "rigid", settings)
    mass, diametral = rigid.rotor_mass_properties()
    a = pylon.pivot_distance_m
    rotor = diametral + mass * a * a
    inertia = {"theta": pylon.pitch_inertia_kg_m2, "psi": pylon.yaw_inertia_kg_m2}
    if min(inertia.values()) <= rotor * (1 + 1e-6):
        raise InputError(f"the pylon's pitch/yaw inertia ({min(inertia.values()):g} kg m²) must exceed the rotor's "
                         f"own inertia about the pivot ({rotor:.4g} kg m²)")
    spec = mujoco.MjSpec.from_string(desc.mjcf)
    for name in CARRIER_JOINTS:
        spec.delete(spec.joint(name))
    carrier = spec.body("carrier")
    carrier.ipos = [-a, 0.0, 0.0]
    carrier.mass = 1e-3
    carrier.inertia = [1.0, inertia["theta"] - rotor, inertia["psi"] - rotor]
    K = {"theta": inertia["theta"] * (HZ_TO_RAD_S * f_pitch_hz) ** 2, "psi": inertia["psi"] * (HZ_TO_RAD_S * f_yaw_hz) ** 2}
    for name, axis in (("theta", [0.0, 1.0, 0.0]), ("psi", [0.0, 0.0, 1.0])):
        damping = 2.0 * pylon.damping_ratio * math.sqrt(K[name] * inertia[name])
        carrier.add_joint(name=f"pivot_{name}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=axis, pos=[-a, 0.0, 0.0],
                          stiffness=[K[name], 0.0, 0.0], damping=[damping, 0.0, 0.0])
    spec.option.timestep = timestep_s
    with mujoco_warnings():
        try:
            model = spec.compile()
        except ValueError as exc:
            raise InputError(f"MuJoCo refuses the mounted propeller model: {' '.join(str(exc).split())}") from None

    def jid(name):
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)

    body_ids = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n) for n in desc.section_bodies],
                        dtype=np.int64)
    sections = aero.SectionTable(body=body_ids, table=np.ascontiguousarray(desc.section_table),
                                 radius_m=desc.section_radius_m, blade=desc.section_blade)
    hinges = [model.joint(j).name for j in rotor_joints(model)]
    spin = jid("spin")
    return MountedModel(
        model=model, sections=sections,
        mount_qpos=np.array([model.jnt_qposadr[jid(n)] for n in MOUNT_JOINTS], dtype=np.int64),
        mount_dof=np.array([model.jnt_dofadr[jid(n)] for n in MOUNT_JOINTS], dtype=np.int64),
        spin_qpos=int(model.jnt_qposadr[spin]), spin_dof=int(model.jnt_dofadr[spin]),
        hub_body=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "hub"),
        blade_qpos=np.array([model.jnt_qposadr[jid(n)] for n in hinges], dtype=np.int64),
        nacelle_inertia_kg_m2=inertia["theta"] - rotor, rotor_pivot_inertia_kg_m2=rotor)


@dataclass(frozen=True)
class Transient:
    """Free decay of the nacelle on the pylon.

    Parameters
    ----------
    time_s : (n,) float
    angles_rad : (n, 2) float
        Pitch θ and yaw ψ about the pivot [rad].
    f_pitch_hz, f_yaw_hz : float
        Support frequencies [Hz].
    airspeed_m_s : float
    rotation : str
        Sense of the rotor (for the whirl direction).
    label : str
    """

    time_s: np.ndarray
    angles_rad: np.ndarray
    f_pitch_hz: float
    f_yaw_hz: float
    airspeed_m_s: float
    rotation: str
    label: str = ""


def simulate_transient(case: Case, pylon: PylonModel, f_pitch_hz: float, f_yaw_hz: float,
                       transient: TransientSettings | None = None, trim: TrimResult | None = None,
                       air: bool = True) -> Transient:
    """Trim (unless ``trim`` is given), release the nacelle from a small pitch angle and record pitch
    and yaw; ``air=False`` runs the same model without air (rotor spinning, at the trimmed collective)."""
    transient = transient or TransientSettings()
    prop, op = case.propeller, case.operating_point
    if trim is None:
        trim = trim_rotor(case)
    mm = build_mounted_model(prop, trim.collective_rad, case.blades, case.settings, pylon, f_pitch_hz, f_yaw_hz,
                             transient.timestep_s)
    model = mm.model
    data = mujoco.MjData(model)
    if len(mm.blade_qpos):
        data.qpos[mm.blade_qpos] = trim.blade_qpos  # hinges in the same order as the propeller model
    data.qpos[mm.mount_qpos[0]] = transient.initial_pitch_rad
    dt = float(model.opt.timestep)
    n = int(round(transient.duration_s / dt))
    omega = prop.spin_sign * op.rotor_speed_rad_s
    bodies, starts = mm.sections.body_ranges()
    density = op.density_kg_m3 if air else 0.0
    params = aero.kernel_params(density, np.array([-op.airspeed_m_s, 0.0, 0.0]), dt, is_unsteady(case.aero_model))
    state = mm.sections.new_state()
    if trim.inflow is not None and density > 0.0:  # the induced inflow about its trimmed state
        set_inflow(params, state, trim.inflow.velocity_m_s, prop.radius_m, density, op.airspeed_m_s,
                   *disc_bodies(model, mm.hub_body), trim.inflow.thrust_N, trim.inflow.mean_m_s, frozen=False)
    q = np.empty((n, 2))
    v = np.empty((n, 2))
    step1, step2 = mujoco_step_addresses()
    what = f"time-domain run at f_pitch = {f_pitch_hz:g} Hz, f_yaw = {f_yaw_hz:g} Hz"
    with mujoco_warnings() as messages:
        run_free_loop(step1, step2, model._address, data._address, n, data.qpos, data.qvel, mm.spin_qpos, mm.spin_dof,
                      0.0, omega, dt, data.xpos, data.xmat, data.xipos, data.cvel, data.subtree_com,
                      int(model.body_rootid[mm.hub_body]), bodies, starts, mm.sections.columns, state,
                      mm.sections.new_work(), params, data.xfrc_applied, density > 0.0, mm.mount_qpos,
                      mm.mount_dof, q, v)
    check_run(data, q, omega, mm.spin_dof, what, messages)
    if np.max(np.abs(q)) > 0.2:
        raise InputError(f"{what}: the nacelle swung to {np.max(np.abs(q)):.3g} rad — far outside the linear range "
                         "(strongly unstable): shorten the run or lower the initial angle")
    label = f"{case.label} at {op.airspeed_m_s:.4g} m/s"
    return Transient(np.arange(n) * dt, q, f_pitch_hz, f_yaw_hz, op.airspeed_m_s, prop.rotation, label)


@dataclass(frozen=True)
class TransientModes:
    """Whirl modes identified from a transient.

    Parameters
    ----------
    frequency_hz, damping_ratio : (m,) float
    whirl : (m,) object
        'backward', 'forward' or None.
    fit : ModalFit
        The poles and residues (θ, ψ channels) of the fitted window.
    window_s : (2,) float
        Start and end of the fitted window [s].
    transient : Transient
    """

    frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    whirl: np.ndarray
    fit: ModalFit
    window_s: tuple
    transient: Transient

    @property
    def least_damping_ratio(self) -> float:
        return float(np.min(self.damping_ratio))

    def to_dict(self) -> dict:
        modes = [{"frequency_hz": float(f), "damping_ratio": float(z), "whirl": w,
                  "label": f"{w} whirl" if w else "static"}
                 for f, z, w in zip(self.frequency_hz, self.damping_ratio, self.whirl)]
        return {"modes": modes, "f_pitch_hz": self.transient.f_pitch_hz, "f_yaw_hz": self.transient.f_yaw_hz,
                "airspeed_m_s": self.transient.airspeed_m_s, "fit_residual": self.fit.residual}

    def plot(self, axes=None):
        from ..present.plots import plot_transient
        return plot_transient(self, axes=axes)


def fit_window(transient: Transient, settings: TransientSettings) -> tuple[np.ndarray, np.ndarray, float]:
    """Low-pass filtered (zero phase), resampled θ and ψ of the fitted window: (t, y (2, n), dt)."""
    from scipy.signal import butter, sosfiltfilt
    t, y = transient.time_s, transient.angles_rad
    dt = t[1] - t[0]
    step = max(1, int(round(1.0 / (settings.sample_hz * dt))))
    sos = butter(8, settings.cutoff_hz, fs=1.0 / dt, output="sos")
    smooth = sosfiltfilt(sos, y, axis=0)
    keep = (t >= settings.settle_s) & (t <= t[-1] - 0.05)
    idx = np.flatnonzero(keep)[::step]
    return t[idx], smooth[idx].T, step * dt


def identify_modes(transient: Transient, settings: TransientSettings | None = None, n_modes: int = 2) -> TransientModes:
    """The ``n_modes`` whirl modes of most energy below the cut-off, from the matrix pencil fit."""
    settings = settings or TransientSettings()
    t, y, dt = fit_window(transient, settings)
    fit = matrix_pencil(y, dt, settings.model_order)
    modes = oscillatory_modes(fit, 0.1, settings.cutoff_hz, n_modes)
    if len(modes.p) < n_modes:
        raise InputError(f"found {len(modes.p)} oscillatory modes in the transient at f_pitch = {transient.f_pitch_hz:g} "
                         f"Hz, f_yaw = {transient.f_yaw_hz:g} Hz, expected {n_modes}")
    whirl = whirl_direction(modes.p, modes.residues, transient.rotation)
    return TransientModes(modes.frequency_hz, modes.damping_ratio, whirl, modes, (float(t[0]), float(t[-1])), transient)


def time_domain_modes(case: Case, pylon: PylonModel, f_pitch_hz: float, f_yaw_hz: float,
                      transient: TransientSettings | None = None, trim: TrimResult | None = None,
                      air: bool = True) -> TransientModes:
    """Simulate and identify: the whirl modes of the coupled system at one support point."""
    transient = transient or TransientSettings()
    run = simulate_transient(case, pylon, f_pitch_hz, f_yaw_hz, transient, trim, air)
    return identify_modes(run, transient)


@dataclass(frozen=True)
class ValidationSweep:
    """Least damping ratio on the diagonal f_pitch = f_yaw from the time domain and from the TM
    method, with each method's modes.

    Parameters
    ----------
    f_hz : (n,) float
    time_domain : (n, 2) float, tm : (n, 2) float
        Damping ratios of the two whirl modes, sorted by frequency.
    time_domain_frequency_hz, tm_frequency_hz : (n, 2) float
    whirl_time_domain, whirl_tm : (n, 2) object
    """

    f_hz: np.ndarray
    time_domain: np.ndarray
    tm: np.ndarray
    time_domain_frequency_hz: np.ndarray
    tm_frequency_hz: np.ndarray
    whirl_time_domain: np.ndarray
    whirl_tm: np.ndarray
    label: str = ""
    omega_stab_tm_rad_s: float = math.nan
    omega_stab_time_domain_rad_s: float = math.nan

    def to_dict(self) -> dict:
        return {"f_hz": self.f_hz.tolist(), "time_domain_damping_ratio": self.time_domain.tolist(),
                "tm_damping_ratio": self.tm.tolist(), "time_domain_frequency_hz": self.time_domain_frequency_hz.tolist(),
                "tm_frequency_hz": self.tm_frequency_hz.tolist(),
                "omega_stab_tm_rad_s": finite_or_none(self.omega_stab_tm_rad_s),
                "omega_stab_time_domain_rad_s": finite_or_none(self.omega_stab_time_domain_rad_s)}

    def lines(self) -> list[str]:
        """The least damping ratio of each method along the diagonal, and the two ω_stab."""
        lines = [f"{self.label}: least damping ratio on the diagonal", f"{'f [Hz]':>8s} {'time domain':>12s} {'TM':>10s}"]
        lines += [f"{f:8.3f} {a:+12.5f} {b:+10.5f}"
                  for f, a, b in zip(self.f_hz, self.time_domain.min(axis=1), self.tm.min(axis=1))]
        lines.append(f"ω_stab: TM {self.omega_stab_tm_rad_s:.3f} rad/s, time domain "
                     f"{self.omega_stab_time_domain_rad_s:.3f} rad/s")
        return lines

    def plot(self, ax=None):
        from ..present.plots import plot_validation_sweep
        return plot_validation_sweep(self, ax=ax)


def stability_boundary(case: Case, pylon: PylonModel, f_low_hz: float, f_high_hz: float,
                       rel_tol: float = 2e-3, transient: TransientSettings | None = None,
                       trim: TrimResult | None = None, bracket_damping: tuple[float, float] | None = None) -> float:
    """ω_stab/2π from the time domain: bisection on the diagonal between an unstable ``f_low_hz``
    and a stable ``f_high_hz`` on the sign of the least-damped mode's damping ratio [Hz].
    ``bracket_damping``: that damping ratio at the two ends if already simulated (a sweep)."""
    transient = transient or TransientSettings()
    trim = trim or trim_rotor(case)

    def least(f):
        return time_domain_modes(case, pylon, f, f, transient, trim).least_damping_ratio

    lo, hi = f_low_hz, f_high_hz
    z_lo, z_hi = bracket_damping if bracket_damping is not None else (least(lo), least(hi))
    if not (z_lo < 0.0 < z_hi):
        raise InputError(f"the time-domain runs do not bracket the stability boundary between {lo:g} and {hi:g} Hz")
    while hi - lo > rel_tol * lo:
        mid = 0.5 * (lo + hi)
        if least(mid) < 0.0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def validation_sweep(case: Case, pylon: PylonModel, tm, f_hz, transient: TransientSettings | None = None,
                     boundary: bool = True, progress: bool = False) -> ValidationSweep:
    """Both methods on the diagonal f_pitch = f_yaw at the frequencies ``f_hz`` [Hz]; with
    ``boundary``, ω_stab from the TM vertex and from a time-domain bisection between the sweep
    points that bracket it.  ``tm`` is the transfer matrix of the case (its first operating point)."""
    transient = transient or TransientSettings()
    f_hz = np.asarray(f_hz, dtype=float)
    trim = trim_rotor(case)
    td = np.empty((len(f_hz), 2))
    td_f = np.empty_like(td)
    td_w = np.empty(td.shape, dtype=object)
    bar = Progress(len(f_hz), progress, "time-domain sweep")
    try:
        for i, f in enumerate(f_hz):
            m = time_domain_modes(case, pylon, f, f, transient, trim)
            td[i], td_f[i], td_w[i] = m.damping_ratio, m.frequency_hz, m.whirl
            bar.update()
    finally:
        bar.close()
    modes = pylon_modes(tm, pylon, f_hz, f_hz, 0)
    order = np.argsort(modes.result.frequency_hz, axis=-1)
    tm_z = np.take_along_axis(modes.result.damping_ratio, order, axis=-1)
    tm_f = np.take_along_axis(modes.result.frequency_hz, order, axis=-1)
    tm_w = np.take_along_axis(modes.whirl, order, axis=-1)
    omega_tm = omega_td = math.nan
    if boundary:
        omega_tm = find_f_stab(tm, pylon, 0).omega_stab_rad_s
        least = td.min(axis=1)
        crossing = np.flatnonzero((least[:-1] < 0.0) & (least[1:] > 0.0))
        if len(crossing):
            i = int(crossing[-1])
            f_b = stability_boundary(case, pylon, f_hz[i], f_hz[i + 1],
                                     transient=transient, trim=trim, bracket_damping=(least[i], least[i + 1]))
            omega_td = HZ_TO_RAD_S * f_b
    label = f"{case.label} at {case.operating_point.airspeed_m_s:.4g} m/s on the pylon"
    return ValidationSweep(f_hz, td, tm_z, td_f, tm_f, td_w, tm_w, label, omega_tm, omega_td)


@dataclass(frozen=True)
class TimeDomainComparison:
    """The whirl modes of a transient on the pylon next to the transfer-matrix prediction at the same
    support point (``pylon --at``'s mode list)."""

    modes: TransientModes
    prediction: dict
    f_pitch_hz: float
    f_yaw_hz: float

    def to_dict(self) -> dict:
        return dict(self.modes.to_dict(), tm_prediction=self.prediction)

    def lines(self) -> list[str]:
        lines = [f"{self.modes.transient.label} on the pylon at f_pitch = {self.f_pitch_hz:g} Hz, f_yaw = "
                 f"{self.f_yaw_hz:g} Hz (fit residual {self.modes.fit.residual:.1e})",
                 f"  {'mode':16s} {'time domain':>22s} {'TM (pylon --at)':>24s}"]
        for m, p in zip(self.modes.to_dict()["modes"], self.prediction["modes"]):
            lines.append(f"  {m['label']:16s} {m['frequency_hz']:8.4f} Hz ζ {m['damping_ratio']:+.5f}   "
                         f"{p['frequency_hz']:8.4f} Hz ζ {p['damping_ratio']:+.5f} ({p['label']})")
        return lines


def time_domain_comparison(case: Case, pylon: PylonModel, tm, f_pitch_hz: float, f_yaw_hz: float,
                           transient: TransientSettings | None = None) -> TimeDomainComparison:
    """The transient's whirl modes at one support point and the TM prediction of ``tm`` there."""
    modes = time_domain_modes(case, pylon, f_pitch_hz, f_yaw_hz, transient)
    prediction = pylon_modes(tm, pylon, np.array([f_pitch_hz]), np.array([f_yaw_hz]), 0).to_dict((0,))
    return TimeDomainComparison(modes, prediction, f_pitch_hz, f_yaw_hz)
