"""The runs of an identification and the transforms of their records: one run's hub loads, the
runs of an operating point (here or on a pool of workers), the DTFT on the base frequencies, and
the modal tail that carries a cut record's response to infinity (the fast method)."""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from ..conventions import DOF_NAMES
from ..errors import SimulationError
from ..modal_fit import ModalFit, matrix_pencil
from ..model.simulate import simulate
from ..workers import one_blas_thread
from .plan import RunJob, compiled_model, model_settings

TAIL_ORDER = 32
TAIL_SAMPLES = 300
TAIL_RESIDUAL = 2e-2
TAIL_FLOOR = 1e-7  # a channel below this share of the run's peak load after the pulse has died out


def run_job(job: RunJob) -> np.ndarray:
    """Hub loads (n_steps, 6) of one identification run."""
    case, op = job.case, job.case.operating_point
    cm = compiled_model(case.propeller, job.collective_rad, job.blades,
                        model_settings(case.settings, job.blades, case.timestep_s), job.locked_hub)
    what = "reference run" if job.dof is None else f"{DOF_NAMES[job.dof]} pulse run"
    if job.density_kg_m3 == 0.0:
        what += " without air"
    run = simulate(cm, job.trajectory(), op.rotor_speed_rad_s, case.propeller.spin_sign, op.airspeed_m_s,
                   job.density_kg_m3, case.aero_model, what=f"{what} at V = {op.airspeed_m_s:.4g} m/s",
                   blade_qpos=np.array(job.blade_qpos) if job.blade_qpos else None,
                   inflow=job.inflow if job.density_kg_m3 > 0.0 else None)
    return run.loads


def run_jobs(jobs: list[RunJob], executor, bar) -> list[np.ndarray]:
    """The hub loads of every run in ``jobs``, in their order: here one after the other, or on the
    worker pool ``executor`` (None: here); ``bar`` advances once per run."""
    if executor is None:
        results = (run_job(job) for job in jobs)  # each run when its turn comes
    else:
        futures = [executor.submit(run_job, job) for job in jobs]  # all queued at once
        results = (fut.result() for fut in futures)
    loads = []
    for result in results:
        loads.append(result)
        bar.update()
    return loads


def frequency_kernel(n_steps: int, dt: float, omega: np.ndarray) -> np.ndarray:
    """exp(−iωt) on (n_freq, n_steps) at t = k dt: the DTFT evaluated at the base frequencies
    (one per record length, step and frequency list: every run of an operating point shares it)."""
    return _kernel_cached(n_steps, dt, tuple(float(w) for w in omega))


@lru_cache(maxsize=4)
def _kernel_cached(n_steps: int, dt: float, omega: tuple[float, ...]) -> np.ndarray:
    kern = np.exp(-1j * np.outer(np.array(omega), np.arange(n_steps) * dt))
    kern.setflags(write=False)
    return kern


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
    out[:, active] = _geometric_tail(_decaying_modes(window, active, dt), n, start, dt, omega)
    return out


def _decaying_modes(window: np.ndarray, active: np.ndarray, dt: float) -> ModalFit:
    """The decaying modes of the ``active`` channels of ``window`` (n_samples, 6), sampled at ``dt``
    [s]; ``TailFitError`` where they do not reproduce it or a lasting pole carries energy."""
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
    return kept


def _geometric_tail(modes: ModalFit, n: int, start: int, dt: float, omega: np.ndarray) -> np.ndarray:
    """The DTFT (n_freq, n_channels) of ``modes`` (fitted from step ``start`` on, at step ``dt``)
    from step ``n`` to infinity: a geometric series per pole and its conjugate."""
    # the fit's sample k is step start + dec·k, so a pole's term at step m is R e^{p (m − start) dt}
    phase = np.exp(-1j * omega * dt)
    tail = np.zeros((len(omega), modes.residues.shape[0]), complex)
    for p, R in zip(modes.p, modes.residues.T):
        z = np.exp(p * dt)
        for Rc, zc in ((R, z), (np.conj(R), np.conj(z))) if p.imag > 0 else ((R, z),):
            # Σ_{m ≥ n} Rc zc^(m − start) e^{−iω m dt}
            geo = zc ** (n - start) * phase ** n / (1.0 - zc * phase)
            tail += geo[:, None] * Rc[None, :]
    return tail
