"""The statistics of a global screening (docs/studies.md#morris-screening): Morris elementary
effects with SALib over parameter ranges; where a parameter's effects vary from run to run (σ
comparable to μ*) it acts nonlinearly or together with others, and a quadratic response surface
fitted to the runs and SALib's Sobol indices of the surface (first order S1, total ST) tell the two
apart — ST − S1 is the share of the variance that parameter carries only together with others.  The
study kind that runs the design on the study machinery: ``study.kinds.morris``."""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import combinations

import numpy as np

from ..errors import InputError

# More runs than this is a study to split or a cluster to ask for: a screening of k parameters
# takes r (k + 1) runs.
MAX_RUNS = 2000


@dataclass(frozen=True)
class Screening:
    """Morris elementary effects per parameter: μ* (mean absolute effect), μ (mean effect) and σ
    (their standard deviation), in the output's units per unit of the parameter range's width."""

    names: tuple
    mu_star: np.ndarray
    mu: np.ndarray
    sigma: np.ndarray

    def ranking(self) -> list[str]:
        """The parameters by μ*, the most influential first."""
        return [self.names[i] for i in np.argsort(-self.mu_star)]


def _problem(bounds: dict) -> dict:
    if not bounds:
        raise InputError("a screening needs at least one parameter")
    for name, (lo, hi) in bounds.items():
        if not (math.isfinite(lo) and math.isfinite(hi)) or not hi > lo:
            raise InputError(f"parameter {name}: its range {lo:g} … {hi:g} has no width")
    return {"num_vars": len(bounds), "names": list(bounds), "bounds": [list(b) for b in bounds.values()]}


def morris_design(bounds: dict, trajectories: int, levels: int = 4, seed: int = 0) -> np.ndarray:
    """The Morris runs (r (k + 1), k) over ``bounds`` (name → (low, high)): ``trajectories`` one-at-a-
    time paths through a grid of ``levels`` levels."""
    problem = _problem(bounds)
    if not (isinstance(trajectories, int) and trajectories >= 2):
        raise InputError(f"a Morris screening needs at least 2 trajectories, got {trajectories!r}")
    runs = trajectories * (len(bounds) + 1)
    if runs > MAX_RUNS:
        raise InputError(f"{trajectories} trajectories of {len(bounds)} parameters are {runs} runs, more than the "
                         f"{MAX_RUNS} a screening may take")
    from SALib.sample import morris as sample
    return sample.sample(problem, trajectories, num_levels=levels, seed=seed)


def morris_effects(bounds: dict, design: np.ndarray, outputs: np.ndarray, levels: int = 4, seed: int = 0) -> Screening:
    """μ*, μ and σ of the elementary effects from the design's outputs, effects per range width."""
    problem = _problem(bounds)
    outputs = np.asarray(outputs, dtype=float)
    if outputs.shape != (len(design),) or not np.all(np.isfinite(outputs)):
        raise InputError(f"a Morris screening needs one finite output per run ({len(design)}), got {outputs.shape}")
    from SALib.analyze import morris as analyze
    res = analyze.analyze(problem, np.asarray(design), outputs, num_levels=levels, seed=seed, num_resamples=10)
    # SALib takes the steps on the unit cube of the ranges: its effects are already per range width,
    # which compares across parameters of different units
    return Screening(tuple(bounds), np.asarray(res["mu_star"]), np.asarray(res["mu"]), np.asarray(res["sigma"]))


# σ/μ* above this for a parameter that matters (μ* at least INFLUENTIAL of the largest): its
# effects depend on where it is taken — nonlinear or interacting (Garcia Sanchez et al. 2014 read
# σ/μ* > 0.5 as "almost monotonic" at best)
INTERACTION_RATIO = 0.5
INFLUENTIAL = 0.1
DEFAULT_TRAJECTORIES = 4
QUICK_TRAJECTORIES = 2
SOBOL_SAMPLES = 2**13


@dataclass(frozen=True)
class Surrogate:
    """A quadratic response surface on the unit cube of the parameters' ranges: a constant, every
    parameter linearly, and the products and squares of the ``flagged`` ones chosen by their
    leave-one-out error (``terms``: index tuples, () the constant, (i,) linear, (i, j) a product or
    square).

    ``loo_r2`` is the leave-one-out coefficient of determination (1 − PRESS / Σ(y − ȳ)²) over the
    design's distinct points."""

    names: tuple
    flagged: tuple
    terms: tuple
    coefficients: np.ndarray
    r2: float
    loo_r2: float

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """The surface at unit-cube points (n, k)."""
        return _columns(np.atleast_2d(x), self.terms) @ self.coefficients

    @property
    def n_extra(self) -> int:
        """Products and squares kept."""
        return sum(1 for t in self.terms if len(t) == 2)


def _columns(x: np.ndarray, terms) -> np.ndarray:
    return np.column_stack([np.prod(x[:, list(t)], axis=1) if t else np.ones(len(x)) for t in terms])


# a term that gives one point a leverage this close to 1 fits that point alone: its leave-one-out
# residual is not defined, and a term that only absorbs one run is no surface
LEVERAGE_LIMIT = 1.0 - 1e-6


def _press(A: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, float]:
    """Least-squares coefficients and the leave-one-out sum of squares (from the leverages; inf
    where a point's leverage reaches ``LEVERAGE_LIMIT``)."""
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    residual = y - A @ coef
    hat = np.einsum("ij,ji->i", A, np.linalg.pinv(A))
    if np.max(hat) > LEVERAGE_LIMIT:
        return coef, math.inf
    return coef, float(np.sum((residual / (1.0 - hat)) ** 2))


def fit_surrogate(bounds: dict, design: np.ndarray, outputs: np.ndarray, flagged) -> Surrogate:
    """Least squares of the quadratic surface to the design's distinct points (trajectories that
    cross meet a point twice, with the same output): the linear terms, then — forward selection by
    the leave-one-out error — the products among ``flagged``, of a flagged parameter with any other,
    and the squares of the flagged, each added while it is independent on the design, lowers the
    leave-one-out error, and the terms stay at most half the points (no surface that merely
    interpolates the runs; on a two-level grid a square is its linear term and never enters)."""
    names = tuple(bounds)
    lo = np.array([b[0] for b in bounds.values()])
    width = np.array([b[1] - b[0] for b in bounds.values()])
    x, first = np.unique((np.asarray(design, dtype=float) - lo) / width, axis=0, return_index=True)
    y = np.asarray(outputs, dtype=float)[first]
    idx = [names.index(f) for f in flagged if f in names]
    others = [i for i in range(len(names)) if i not in idx]
    terms = [()] + [(i,) for i in range(len(names))]
    limit = len(y) // 2
    if len(terms) >= limit or np.linalg.matrix_rank(_columns(x, terms)) < len(terms):
        raise InputError(f"{len(y)} distinct runs are too few for a surface with products in {len(names)} "
                         "parameters: more trajectories")
    candidates = list(dict.fromkeys(tuple(sorted(t)) for t in list(combinations(idx, 2))
                                    + [(i, j) for i in idx for j in others] + [(i, i) for i in idx]))
    _, best = _press(_columns(x, terms), y)
    while len(terms) < limit and candidates:
        scored = []
        for t in candidates:
            A = _columns(x, terms + [t])
            if np.linalg.matrix_rank(A) == A.shape[1]:
                scored.append((_press(A, y)[1], t))
        if not scored:
            break
        press, t = min(scored)
        if not press < best * (1.0 - 1e-6):
            break
        terms.append(t)
        candidates.remove(t)
        best = press
    A = _columns(x, terms)
    coef, press = _press(A, y)
    ss = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(np.sum((y - A @ coef) ** 2)) / ss if ss > 0.0 else 1.0
    loo = 1.0 - press / ss if ss > 0.0 else 1.0
    return Surrogate(names, tuple(names[i] for i in idx), tuple(terms), coef, r2, loo)


@dataclass(frozen=True)
class SobolIndices:
    """First-order and total Sobol indices of a surrogate over uniform inputs on their ranges."""

    names: tuple
    S1: np.ndarray
    ST: np.ndarray


def sobol_indices(surrogate: Surrogate, samples: int = SOBOL_SAMPLES, seed: int = 0) -> SobolIndices:
    """SALib's Saltelli/Sobol estimates of S1 and ST of the surface (uniform on the unit cube: the
    parameters uniform on their ranges)."""
    from SALib.analyze import sobol as analyze
    from SALib.sample import sobol as sample
    k = len(surrogate.names)
    problem = {"num_vars": k, "names": list(surrogate.names), "bounds": [[0.0, 1.0]] * k}
    x = sample.sample(problem, samples, calc_second_order=False, seed=seed)
    res = analyze.analyze(problem, surrogate(x), calc_second_order=False, seed=seed)
    return SobolIndices(surrogate.names, np.asarray(res["S1"]), np.asarray(res["ST"]))
