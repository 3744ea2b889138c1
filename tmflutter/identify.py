"""Pulse identification of the propeller's hub transfer matrix H(iω).

Per operating point: trim to windmilling; one reference run and one run per hub DOF with a
smooth pulse of prescribed hub motion (at two amplitudes, for the linearity check); the same runs
without air.  Each column of H is the DTFT of (loads − reference loads) over the DTFT of the pulse,
evaluated directly on the base frequencies.  The inertial and gyroscopic part — the no-air
identification — is subtracted and stored as ``H_inertial`` (exact for rigid blades: the prescribed
motion and the rotor kinematics are identical with and without air).
"""

from __future__ import annotations

import hashlib
import json
import math
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field, replace
from datetime import datetime, timezone
from functools import lru_cache
from multiprocessing import get_context

import numpy as np

from . import __version__
from .errors import InputError
from .mjmodel import CompiledModel, build_model
from .propeller import IdentificationSettings, OperatingPoint, Propeller
from .simulate import DOF_NAMES, LOAD_NAMES, Trajectory, pulse_trajectory, simulate
from .trim import TrimResult, trim_windmilling
from .units import rad_s_to_rpm

ROTATIONAL_DOFS = (3, 4, 5)
# Self-check limits (issue 2): relative change of H with the second pulse amplitude, and the
# disagreement of the rotor symmetry pairs of the derivatives.
LINEARITY_LIMIT = 0.01
ISOTROPY_LIMIT = 0.02
# Largest rotor rotation per time step [rad]: beyond it the blade-frame sampling of the unsteady
# aerodynamics (and of the pulse response) degrades (4 % in H at 0.17 rad).
MAX_SPIN_PER_STEP_RAD = 0.06
LOAD_AXES = ("nacelle: loads in the axes of the moving nacelle (they turn with the hub rotation), "
             "so a steady thrust does not appear as a lateral load when the hub tilts")


@dataclass(frozen=True)
class TransferMatrix:
    """Identified hub transfer matrices of one propeller configuration.

    Parameters
    ----------
    propeller, variant, blades, aero_model : str
        Configuration, e.g. ``"g5"``, ``"nominal"``, ``"rigid"``, ``"unsteady"``.
    radius_m : float
        Propeller radius [m].
    n_blades : int
    polar_inertia_kg_m2 : float
        Polar inertia of the rotor [kg m²] (at the first operating point's collective).
    rotation : str
        ``"clockwise"`` or ``"counterclockwise"`` seen from the front.
    rotor_mass_kg, diametral_inertia_kg_m2 : float
        Mass [kg] and diametral inertia about the hub centre [kg m²] of the rotor.
    airspeed_m_s, rotor_speed_rad_s, density_kg_m3, collective_rad, thrust_N, torque_Nm : (n_op,) float
        Operating points after trim.
    omega_rad_s : (n_freq,) float
        Base frequencies [rad/s].
    H, H_inertial : (n_op, n_freq, 6, 6) complex
        Aerodynamic and removed inertial/gyroscopic transfer matrices, [load, dof] in the order
        [Fx, Fy, Fz, Mx, My, Mz] × [x, y, z, φ, θ, ψ], units N/m, N/rad, N m/m, N m/rad.
    linearity_error, isotropy_error : (n_op,) float
        Self-checks: relative change of H with a second pulse amplitude, and the largest
        disagreement of the rotor symmetry pairs of the derivatives.
    settings : dict
        The identification settings used.
    software_version, created_utc, inputs_sha256 : str
        Provenance.
    """

    propeller: str
    variant: str
    blades: str
    aero_model: str
    radius_m: float
    n_blades: int
    polar_inertia_kg_m2: float
    rotation: str
    rotor_mass_kg: float
    diametral_inertia_kg_m2: float
    airspeed_m_s: np.ndarray
    rotor_speed_rad_s: np.ndarray
    density_kg_m3: np.ndarray
    collective_rad: np.ndarray
    thrust_N: np.ndarray
    torque_Nm: np.ndarray
    omega_rad_s: np.ndarray
    H: np.ndarray
    H_inertial: np.ndarray
    linearity_error: np.ndarray
    isotropy_error: np.ndarray
    settings: dict = field(default_factory=dict)
    software_version: str = __version__
    created_utc: str = ""
    inputs_sha256: str = ""

    load_names = LOAD_NAMES
    dof_names = DOF_NAMES

    @property
    def n_operating_points(self) -> int:
        return len(self.airspeed_m_s)

    @property
    def frequency_hz(self) -> np.ndarray:
        return self.omega_rad_s / (2.0 * math.pi)

    def derivatives(self, band_hz: float | None = None):
        """Propeller derivatives fitted over 0..band_hz (default: the identification setting)."""
        from .derivatives import fit_derivatives
        return fit_derivatives(self, band_hz if band_hz is not None else self.settings.get("fit_band_hz", 20.0))

    def normalized(self, op: int = 0) -> np.ndarray:
        """H of operating point ``op`` made non-dimensional: forces by q∞S, moments by q∞SD,
        translations per unit x/R.  (n_freq, 6, 6) complex."""
        q = 0.5 * self.density_kg_m3[op] * self.airspeed_m_s[op] ** 2
        s = math.pi * self.radius_m**2
        row = np.array([q * s] * 3 + [q * s * 2.0 * self.radius_m] * 3)
        col = np.array([self.radius_m] * 3 + [1.0] * 3)
        return self.H[op] * col[None, None, :] / row[None, :, None]

    def plot(self, ax=None, op: int = 0, entries=None):
        """Bode plot of the main entries of H; see ``plots.plot_transfer_matrix``."""
        from .plots import plot_transfer_matrix
        return plot_transfer_matrix(self, op=op, entries=entries, axes=ax)


def _frequency_kernel(time_s: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """exp(−iωt) on (n_freq, n_t): the DTFT evaluated at the base frequencies."""
    return np.exp(-1j * np.outer(omega, time_s))


@dataclass(frozen=True)
class RunJob:
    """One simulation of an identification: a pulse in one DOF (or none) at one air density.

    ``blades`` is the model simulated: for the no-air runs of an elastic propeller it is ``rigid``
    (the blades locked, FIELD-NOTES pitfall 2), at the elastic time step ``timestep_s``.
    """

    prop: Propeller
    op: OperatingPoint
    collective_rad: float
    blades: str
    aero_model: str
    settings: IdentificationSettings
    dof: int | None
    amplitude: float
    density_kg_m3: float
    timestep_s: float
    blade_qpos: tuple[float, ...] = ()

    @property
    def n_steps(self) -> int:
        return int(round((self.settings.lead_s + self.settings.record_s) / self.timestep_s))

    def trajectory(self) -> Trajectory:
        s = self.settings
        if self.dof is None:
            return Trajectory.still(self.n_steps, self.timestep_s)
        return pulse_trajectory(self.n_steps, self.timestep_s, self.dof, self.amplitude, s.lead_s, s.pulse_width_s)


@lru_cache(maxsize=8)
def _compiled(prop: Propeller, collective_rad: float, blades: str, settings: IdentificationSettings) -> CompiledModel:
    return build_model(prop, collective_rad, blades, settings)


def _model_settings(settings: IdentificationSettings, blades: str, timestep_s: float) -> IdentificationSettings:
    # the model of a run is built at the run's time step
    return replace(settings, timestep_s=timestep_s) if blades == "rigid" else settings


def run_job(job: RunJob) -> np.ndarray:
    """Hub loads (n_steps, 6) of one identification run."""
    cm = _compiled(job.prop, job.collective_rad, job.blades, _model_settings(job.settings, job.blades, job.timestep_s))
    what = "reference run" if job.dof is None else f"{DOF_NAMES[job.dof]} pulse run"
    if job.density_kg_m3 == 0.0:
        what += " without air"
    run = simulate(cm, job.trajectory(), job.op.rotor_speed_rad_s, job.prop.spin_sign, job.op.airspeed_m_s,
                   job.density_kg_m3, job.aero_model, what=f"{what} at V = {job.op.airspeed_m_s:.4g} m/s",
                   blade_qpos=np.array(job.blade_qpos) if job.blade_qpos else None)
    return run.loads


def pulse_amplitude(settings: IdentificationSettings, dof: int) -> float:
    return settings.rotation_amplitude_rad if dof in ROTATIONAL_DOFS else settings.translation_amplitude_m


def _jobs_for(prop, op, trim: TrimResult, blades, aero_model, settings) -> list[RunJob]:
    """Per density (with air, then without): a reference run and a pulse in each DOF at the two
    amplitudes.  All runs of an operating point share the time step of the blade model."""
    jobs = []
    dt = settings.timestep_for(blades)
    for density, model, qpos in ((op.density_kg_m3, blades, tuple(trim.blade_qpos)), (0.0, "rigid", ())):
        base = RunJob(prop, op, trim.collective_rad, model, aero_model, settings, None, 0.0, density, dt, qpos)
        jobs.append(base)
        for factor in (1.0, settings.linearity_factor):
            for dof in range(6):
                jobs.append(replace(base, dof=dof, amplitude=factor * pulse_amplitude(settings, dof)))
    return jobs


def _transfer(loads: dict, jobs: list[RunJob], settings: IdentificationSettings, density: float, factor: float):
    ref_index = next(i for i, j in enumerate(jobs) if j.dof is None and j.density_kg_m3 == density)
    ref = loads[ref_index]
    t = np.arange(jobs[ref_index].n_steps) * jobs[ref_index].timestep_s
    kern = _frequency_kernel(t, settings.omega_rad_s)
    H = np.zeros((len(settings.omega_rad_s), 6, 6), complex)
    for i, job in enumerate(jobs):
        if job.dof is None or job.density_kg_m3 != density:
            continue
        if not math.isclose(job.amplitude, factor * pulse_amplitude(settings, job.dof)):
            continue
        x_hat = kern @ job.trajectory().position[:, job.dof]
        f_hat = kern @ (loads[i] - ref)
        H[:, :, job.dof] = f_hat / x_hat[:, None]
    return H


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


class Progress:
    """A tqdm bar on stderr, or nothing when not ``enabled`` (``--quiet``, library use)."""

    def __init__(self, total: int, enabled: bool, desc: str, unit: str = "run", initial: int = 0):
        self.bar = None
        if enabled:
            from tqdm import tqdm
            self.bar = tqdm(total=total, initial=initial, desc=desc, unit=unit, leave=False)

    def update(self, n=1):
        if self.bar is not None:
            self.bar.update(n)

    def close(self):
        if self.bar is not None:
            self.bar.close()


def inputs_digest(prop: Propeller, ops, blades: str, aero_model: str, settings: IdentificationSettings) -> str:
    """SHA-256 of everything an identification depends on (model, settings, software version)."""
    payload = {"propeller": asdict(prop), "operating_points": [asdict(o) for o in ops], "blades": blades,
               "aero_model": aero_model, "settings": asdict(settings), "software_version": __version__}
    text = json.dumps(payload, sort_keys=True, default=float)
    return hashlib.sha256(text.encode()).hexdigest()


def identify(prop: Propeller, operating_points: list[OperatingPoint], blades: str = "rigid",
             aero_model: str = "unsteady", settings: IdentificationSettings | None = None, jobs: int = 1,
             progress: bool = False) -> TransferMatrix:
    """Trim and identify H at every operating point.

    Parameters
    ----------
    prop : Propeller
        The propeller (variant applied).
    operating_points : list of OperatingPoint
    blades : {"rigid"}
    aero_model : {"quasi-steady", "unsteady"}
    settings : IdentificationSettings
    jobs : int
        Worker processes for the pulse runs (1 runs them here).
    progress : bool
        Show a progress bar on stderr.
    """
    from .aero import AERO_MODELS
    from .derivatives import fit_derivatives, isotropy_error
    if aero_model not in AERO_MODELS:
        raise InputError(f"unknown aerodynamic model {aero_model!r}; use 'quasi-steady' or 'unsteady'")
    if not operating_points:
        raise InputError("no operating point to identify")
    if jobs < 1:
        raise InputError("--jobs must be at least 1")
    settings = settings or IdentificationSettings()
    omega = settings.omega_rad_s
    n_op, n_f = len(operating_points), len(omega)
    H = np.zeros((n_op, n_f, 6, 6), complex)
    H_in = np.zeros_like(H)
    lin = np.zeros(n_op)
    trims = []
    check_operating_points(prop, operating_points, settings, blades)
    n_runs = 2 * (1 + 12)  # per density: a reference and six DOFs at two amplitudes
    bar = Progress(n_op * (n_runs + 1), progress, f"identify {prop.name}/{prop.variant}/{blades}/{aero_model}")
    executor = None
    try:
        if jobs > 1:
            method = "fork" if "fork" in _start_methods() else "spawn"
            executor = ProcessPoolExecutor(max_workers=jobs, mp_context=get_context(method),
                                           initializer=worker_init)
        for k, op in enumerate(operating_points):
            trim = trim_windmilling(prop, op, blades, aero_model, settings)
            trims.append(trim)
            bar.update()
            job_list = _jobs_for(prop, op, trim, blades, aero_model, settings)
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
            H_tot = _transfer(results, job_list, settings, op.density_kg_m3, 1.0)
            H_in[k] = _transfer(results, job_list, settings, 0.0, 1.0)
            H_tot_b = _transfer(results, job_list, settings, op.density_kg_m3, settings.linearity_factor)
            H_in_b = _transfer(results, job_list, settings, 0.0, settings.linearity_factor)
            H[k] = H_tot - H_in[k]
            H_b = H_tot_b - H_in_b
            rows = np.array([1.0] * 3 + [1.0 / (2.0 * prop.radius_m)] * 3)
            cols = np.array([prop.radius_m] * 3 + [1.0] * 3)
            lin[k] = linearity_error(H[k] * rows[:, None] * cols, H_b * rows[:, None] * cols)
    finally:
        bar.close()
        if executor is not None:
            executor.shutdown(cancel_futures=True)
    cm = _compiled(prop, trims[0].collective_rad, blades, settings)
    mass, diametral = rotor_mass_properties(cm)
    tm = TransferMatrix(
        propeller=prop.name, variant=prop.variant, blades=blades, aero_model=aero_model,
        radius_m=prop.radius_m, n_blades=prop.n_blades, polar_inertia_kg_m2=cm.polar_inertia_kg_m2,
        rotation=prop.rotation, rotor_mass_kg=mass, diametral_inertia_kg_m2=diametral,
        airspeed_m_s=np.array([o.airspeed_m_s for o in operating_points]),
        rotor_speed_rad_s=np.array([o.rotor_speed_rad_s for o in operating_points]),
        density_kg_m3=np.array([o.density_kg_m3 for o in operating_points]),
        collective_rad=np.array([t.collective_rad for t in trims]),
        thrust_N=np.array([t.thrust_N for t in trims]), torque_Nm=np.array([t.torque_Nm for t in trims]),
        omega_rad_s=omega, H=H, H_inertial=H_in, linearity_error=lin, isotropy_error=np.zeros(n_op),
        settings=_settings_dict(settings),
        created_utc=datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        inputs_sha256=inputs_digest(prop, operating_points, blades, aero_model, settings))
    iso = isotropy_error(fit_derivatives(tm, settings.fit_band_hz))
    return replace(tm, isotropy_error=iso)


def worker_init():
    """Start of a pool worker: Ctrl-C reaches the whole process group — let the parent stop the
    pool, quietly; one BLAS thread per worker (the workers already fill the cores: two workers with
    two BLAS threads each made the p-k sweeps 2.2 times slower)."""
    import signal
    from threadpoolctl import threadpool_limits
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threadpool_limits(1)


def check_operating_points(prop: Propeller, operating_points, settings: IdentificationSettings,
                           blades: str = "rigid") -> list[str]:
    """Refuse operating points the identification cannot resolve; return warnings for those
    outside the strip theory's validity (helical tip Mach number)."""
    warnings = []
    for op in operating_points:
        dt = settings.timestep_for(blades)
        spin = op.rotor_speed_rad_s * dt
        if spin > MAX_SPIN_PER_STEP_RAD:
            raise InputError(f"the rotor turns {spin:.3g} rad per time step at {rad_s_to_rpm(op.rotor_speed_rad_s):.5g} "
                             f"rpm: lower the time step to at most "
                             f"{MAX_SPIN_PER_STEP_RAD / op.rotor_speed_rad_s:.3g} s (--timestep)")
        tip_mach = math.hypot(op.airspeed_m_s, op.rotor_speed_rad_s * prop.radius_m) / op.speed_of_sound_m_s
        if tip_mach > 0.9:
            warnings.append(f"helical tip Mach number {tip_mach:.2f} at V = {op.airspeed_m_s:.4g} m/s, "
                            f"{rad_s_to_rpm(op.rotor_speed_rad_s):.5g} rpm: incompressible strip theory is far "
                            "outside its validity")
    return warnings


def _settings_dict(settings: IdentificationSettings) -> dict:
    d = asdict(settings)
    d["trim"] = asdict(settings.trim)
    return d


def _start_methods():
    import multiprocessing
    return multiprocessing.get_all_start_methods()


def rotor_mass_properties(cm: CompiledModel) -> tuple[float, float]:
    """Mass [kg] and diametral inertia about the hub centre [kg m²] of the rotor (hub + blades),
    read from MuJoCo's mass matrix: the carrier's y-slide and θ-hinge diagonal minus armature."""
    import mujoco
    full = cm.mass_matrix()
    arm = cm.model.dof_armature
    carrier_mass = cm.model.body_mass[mujoco.mj_name2id(cm.model, mujoco.mjtObj.mjOBJ_BODY, "carrier")]
    carrier_inertia = cm.model.body_inertia[mujoco.mj_name2id(cm.model, mujoco.mjtObj.mjOBJ_BODY, "carrier")]
    dy, dth = cm.carrier_dof[1], cm.carrier_dof[4]
    return (float(full[dy, dy] - arm[dy] - carrier_mass), float(full[dth, dth] - arm[dth] - carrier_inertia[1]))


_PER_OPERATING_POINT = ("airspeed_m_s", "rotor_speed_rad_s", "density_kg_m3", "collective_rad", "thrust_N",
                        "torque_Nm", "H", "H_inertial", "linearity_error", "isotropy_error")


def combine_operating_points(parts: list[TransferMatrix], inputs_sha256: str) -> TransferMatrix:
    """One transfer matrix from identifications of the same configuration at single operating
    points (in the given order) — what ``identify`` returns for all of them at once; the rotor's
    inertia is the first part's, as ``identify`` takes the first operating point's."""
    if not parts:
        raise InputError("no transfer matrix to combine")
    first = parts[0]
    for p in parts[1:]:
        same = (p.propeller, p.variant, p.blades, p.aero_model, p.settings) == \
            (first.propeller, first.variant, first.blades, first.aero_model, first.settings)
        if not same or not np.array_equal(p.omega_rad_s, first.omega_rad_s):
            raise InputError(f"cannot combine {p.propeller}/{p.variant}/{p.blades}/{p.aero_model} with "
                             f"{first.propeller}/{first.variant}/{first.blades}/{first.aero_model}: different "
                             "configurations or settings")
    stacked = {name: np.concatenate([np.asarray(getattr(p, name)) for p in parts]) for name in _PER_OPERATING_POINT}
    return replace(first, **stacked, inputs_sha256=inputs_sha256)
