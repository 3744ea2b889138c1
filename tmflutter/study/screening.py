"""Global screening of the blade parameters (issue 18, first step): Morris elementary effects with
SALib on the parameters' ranges — the design of the runs and the μ*, σ from their results.  A
parameter whose effects vary from run to run (σ comparable to μ*) acts nonlinearly or together
with others.  The study that runs the design on the study machinery is the issue's next part."""

from __future__ import annotations

import math
from dataclasses import dataclass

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
    width = np.array([hi - lo for lo, hi in bounds.values()])
    # SALib's effects are per unit of the parameter; per range width they compare across parameters
    return Screening(tuple(bounds), np.asarray(res["mu_star"]) * width, np.asarray(res["mu"]) * width,
                     np.asarray(res["sigma"]) * width)
