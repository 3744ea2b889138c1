"""Pulse identification of the propeller's hub transfer matrix H(iω).

Per operating point: trim to windmilling; one reference run and one run per hub DOF with a
smooth pulse of prescribed hub motion (at two amplitudes, for the linearity check; mirrored for a
three-bladed rotor, see ``mirrored_pulses``); the same runs without air.  Each column of H is the DTFT of (loads − reference loads) over the DTFT of the pulse,
evaluated directly on the base frequencies.  The inertial and gyroscopic part — the no-air
identification — is subtracted and stored as ``H_inertial`` (exact for rigid blades: the prescribed
motion and the rotor kinematics are identical with and without air).

``plan`` says which runs an identification makes (and checks its inputs, and digests them),
``run`` makes them and transforms their records, ``assemble`` turns their loads into H and the
``TransferMatrix``; ``identify`` here is the recipe.  ``match`` tells whether a file is the
identification of a case.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
from dataclasses import replace
from typing import Sequence

from ..errors import InputError
from ..inputs.case import Case
from ..model.trim import TrimResult, trim_rotor
from ..present.progress import Progress
from ..transfer_matrix import TransferMatrix
from ..workers import pool_context, worker_init
from .assemble import IdentifiedPoint, aerodynamic_H, measured_H, transfer_matrix
from .plan import (as_cases, check_fast, check_operating_points, fast_case, halved_step, inputs_digest, jobs_for,
                   jobs_with_air, mirrored_pulses, runs_per_operating_point, trim_kind)
from .match import check_identified_as
from .run import TailFitError, modal_tail, run_jobs

__all__ = ["identify", "inputs_digest", "check_operating_points", "check_identified_as", "mirrored_pulses",
           "modal_tail", "TailFitError"]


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
    cases = as_cases(cases)
    given = _checked_trims(cases, jobs, trims)
    first = cases[0]
    bar = Progress(len(cases) * (runs_per_operating_point(first) + 1), progress, f"identify {first.label}")
    with _worker_pool(jobs, bar) as executor:
        points = [_operating_point(case, None if given is None else given[k], executor, bar)
                  for k, case in enumerate(cases)]
    return transfer_matrix(cases, points)


def _checked_trims(cases: list[Case], jobs: int, trims: Sequence[TrimResult] | None) -> list[TrimResult] | None:
    """The caller's trims, one per case (None: none given), once the request is known to be one the
    identification can make (one trim kind, a job count, the operating points' own checks)."""
    trim_kind([c.operating_point for c in cases])
    if jobs < 1:
        raise InputError("--jobs must be at least 1")
    given = list(trims) if trims is not None else None
    if given is not None and len(given) != len(cases):
        raise InputError(f"{len(given)} trims given for {len(cases)} operating points")
    check_operating_points(cases)
    return given


@contextmanager
def _worker_pool(jobs: int, bar: Progress):
    """The pool of ``jobs`` worker processes for the runs (None for one job: they run here); however
    the runs end, the progress bar is closed, then the pool shut down with its queued runs."""
    executor = None
    try:
        if jobs > 1:
            executor = ProcessPoolExecutor(max_workers=jobs, mp_context=pool_context(), initializer=worker_init)
        yield executor
    finally:
        bar.close()
        if executor is not None:
            executor.shutdown(cancel_futures=True)


def _operating_point(case: Case, trim: TrimResult | None, executor, bar: Progress) -> IdentifiedPoint:
    """One operating point trimmed (unless ``trim`` is given) and identified; by the full method
    where the fast method's response tail does not fit decaying modes (the file says why)."""
    run_case = case
    if case.settings.method == "fast":
        check_fast(case.propeller)
        run_case = fast_case(case)
    trim = trim if trim is not None else trim_rotor(run_case)
    bar.update()
    try:
        return IdentifiedPoint(trim, *_identified(run_case, trim, executor, bar))
    except TailFitError as exc:
        full = replace(case, settings=replace(case.settings, method="full"))
        return IdentifiedPoint(trim, *_identified(full, trim, executor, bar), fallback=str(exc))


def _identified(case: Case, trim: TrimResult, executor, bar: Progress):
    """H, H_inertial and the linearity error of one trimmed operating point; a flapping hub's H
    extrapolated from the runs with air at half the step (``plan.RICHARDSON``)."""
    jobs = jobs_for(case, trim)
    H, H_in, lin = measured_H(case, jobs, run_jobs(jobs, executor, bar))
    if case.propeller.hub.flapping:
        half = halved_step(case)
        half_jobs = jobs_with_air(half, trim)
        H = 2.0 * aerodynamic_H(half, half_jobs, run_jobs(half_jobs, executor, bar), H_in) - H
    return H, H_in, lin
