"""Global screening of the blade parameters (issue 18): Morris elementary effects with SALib over
the Table-1 parameters' ranges, run on the study machinery (cache, resume, local pool or Dask).  A
parameter whose effects vary from run to run (σ comparable to μ*) acts nonlinearly or together with
others; then a quadratic response surface is fitted to the runs and SALib's Sobol indices of the
surface (first order S1, total ST) tell the two apart — ST − S1 is the share of the variance that
parameter carries only together with others."""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import combinations
from pathlib import Path

import numpy as np

from ..conventions import BLADE_MODELS, finite_or_none
from ..errors import InputError
from ..inputs.variants import ELASTIC_ONLY_PARAMETERS, TABLE1_PARAMETERS, TABLE1_UNITS, check_table1_name, nominal_value
from ..io.files import save_figure, write_json, write_text
from .definition import AIRSPEED_FACTORS, QUICK_SETTINGS, Configuration, Study, StudyInputs
from .flap import rows_csv, run_tally
from .interactions import SCREENING_AIRSPEED_FACTORS, OnSensitivity, bounds_of, check_ranges, combination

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


@dataclass(frozen=True)
class MorrisPlan:
    """The design of a Morris study: the parameters' ranges, the runs' values (r (k + 1), k) and
    each run's configuration name."""

    blades: str
    bounds: tuple
    trajectories: int
    levels: int
    seed: int
    design: tuple
    run_names: tuple

    @property
    def bounds_dict(self) -> dict:
        return {n: (lo, hi) for n, lo, hi in self.bounds}


def morris_study(inputs: StudyInputs, parameters=None, trajectories: int | None = None, levels: int = 4,
                 seed: int = 0, blades: str = "elastic", aero_model: str = "unsteady", quick: bool = False,
                 ranges: dict | None = None) -> Study:
    """The Morris screening of ``parameters`` (default: every Table-1 parameter of ``blades``) over
    their ranges (the variants file's ± changes, or ``ranges``) on the study machinery; ``quick``:
    the quick study's coarse identification and two trajectories."""
    if blades not in BLADE_MODELS:
        raise InputError(f"unknown blade model {blades!r}; use {' or '.join(BLADE_MODELS)}")
    if parameters is None:
        parameters = [n for n in TABLE1_PARAMETERS if blades == "elastic" or n not in ELASTIC_ONLY_PARAMETERS]
    parameters = list(dict.fromkeys(parameters))
    for n in parameters:
        check_table1_name(n, blades)
    ranges = check_ranges(ranges, blades)
    unused = sorted(set(ranges) - set(parameters))
    if unused:
        raise InputError(f"--range {unused[0]} is not one of the screened parameters ({', '.join(parameters)})")
    if not (isinstance(levels, int) and 2 <= levels <= 10 and levels % 2 == 0):
        raise InputError(f"a Morris grid takes an even number of levels from 2 to 10, got {levels!r}")
    if trajectories is None:
        trajectories = QUICK_TRAJECTORIES if quick else DEFAULT_TRAJECTORIES
    bounds = bounds_of(parameters, inputs, ranges)
    design = morris_design(bounds, trajectories, levels, seed)
    nominal = {n: nominal_value(inputs.propeller, n) for n in parameters}
    variants, names = {}, []
    for row in design:  # trajectories may cross: a point met twice is one configuration
        name, v = combination(dict(zip(parameters, map(float, row))), nominal, inputs, blades)
        names.append(name)
        if v is not None:
            variants[name] = v
    configs = tuple(Configuration(n, blades) for n in dict.fromkeys(["nominal", *names]))
    plan = MorrisPlan(blades, tuple((n, *bounds[n]) for n in parameters), trajectories, levels, seed,
                      tuple(tuple(float(v) for v in row) for row in design), tuple(names))
    overrides = {b: dict(v) for b, v in QUICK_SETTINGS.items()} if quick else {}
    return Study("morris", configs, aero_model, airspeed_factors=AIRSPEED_FACTORS if quick else SCREENING_AIRSPEED_FACTORS,
                 settings_overrides=overrides, kind="morris", variants=tuple(variants.values()), plan=plan)


@dataclass(frozen=True)
class NotScreened:
    """An output the screening could not screen, or a surface it could not fit, and why."""

    reason: str

    def __str__(self) -> str:
        return self.reason


# what the screening screens: the row's attribute, its scale, its label
OUTPUTS = {"d_omega_stab_pct": ("d_omega_stab", 100.0, "Δω_stab [%]"), "V_F_m_s": ("V_F", 1.0, "V_F [m/s]")}


@dataclass(frozen=True)
class ScreeningTable(OnSensitivity):
    """A Morris study's runs and, per output (Δω_stab in %, V_F in m/s), the elementary effects
    (a ``Screening``, or a ``NotScreened``: a run without a result or a value), the parameters flagged as nonlinear or
    interacting, and the Sobol indices of the surface fitted to the runs where any is flagged."""

    sensitivity: object
    plan: MorrisPlan
    effects: dict
    flagged: dict
    surrogates: dict
    sobol: dict

    @classmethod
    def from_sensitivity(cls, table) -> "ScreeningTable":
        plan = table.study.plan
        bounds = plan.bounds_dict
        design = np.array(plan.design)
        effects, flagged, surrogates, sobol = {}, {}, {}, {}
        for key, series in run_outputs(table, plan).items():
            missing = int(np.sum(~np.isfinite(series)))
            if missing:
                effects[key] = NotScreened(f"{missing} of {len(series)} runs have no {OUTPUTS[key][2].split(' [')[0]} "
                                           + ("(no flutter up to the highest airspeed, or no result)"
                                              if key == "V_F_m_s" else "(no vertex on the diagonal, or no result)"))
                continue
            scr = morris_effects(bounds, design, series, plan.levels, plan.seed)
            effects[key] = scr
            big = float(np.max(scr.mu_star)) if len(scr.mu_star) else 0.0
            ratio = np.where(scr.mu_star > 0.0, scr.sigma / np.where(scr.mu_star > 0.0, scr.mu_star, 1.0), 0.0)
            flagged[key] = tuple(scr.names[i] for i in np.argsort(-ratio)
                                 if big > 0.0 and scr.mu_star[i] >= INFLUENTIAL * big
                                 and scr.sigma[i] > INTERACTION_RATIO * scr.mu_star[i])
            if flagged[key]:
                try:
                    surrogates[key] = fit_surrogate(bounds, design, series, flagged[key])
                except InputError as exc:  # the runs are done: say why there is no surface, keep the rest
                    sobol[key] = NotScreened(str(exc))
                    continue
                sobol[key] = sobol_indices(surrogates[key], seed=plan.seed)
        return cls(table, plan, effects, flagged, surrogates, sobol)

    def run_rows(self) -> list:
        """One row per run of the design: the parameters' values and the outputs."""
        out = []
        names = [b[0] for b in self.plan.bounds]
        series = run_outputs(self.sensitivity, self.plan)
        for i, (run, values) in enumerate(zip(self.plan.run_names, self.plan.design)):
            row = {"run": i, "configuration": run, **dict(zip(names, values))}
            row.update({k: finite_or_none(float(v[i])) for k, v in series.items()})
            out.append(_Values(row))
        return out

    def effect_rows(self) -> list:
        out = []
        for key, scr in self.effects.items():
            if not isinstance(scr, Screening):
                continue
            ind = self.sobol.get(key)
            ind = ind if isinstance(ind, SobolIndices) else None
            for i, n in enumerate(scr.names):
                out.append(_Values({"output": key, "parameter": n, "mu_star": float(scr.mu_star[i]),
                                    "mu": float(scr.mu[i]), "sigma": float(scr.sigma[i]),
                                    "sigma_over_mu_star": finite_or_none(float(scr.sigma[i] / scr.mu_star[i])
                                                                         if scr.mu_star[i] > 0 else math.nan),
                                    "S1": None if ind is None else float(ind.S1[i]),
                                    "ST": None if ind is None else float(ind.ST[i])}))
        return out

    def to_dict(self) -> dict:
        effects = {}
        for key, scr in self.effects.items():
            if isinstance(scr, Screening):
                effects[key] = {"ranking": scr.ranking(), "flagged": list(self.flagged.get(key, ())),
                                "parameters": {n: {"mu_star": float(scr.mu_star[i]), "mu": float(scr.mu[i]),
                                                   "sigma": float(scr.sigma[i])} for i, n in enumerate(scr.names)}}
                if isinstance(self.sobol.get(key), NotScreened):
                    effects[key]["sobol"] = {"not_computed": str(self.sobol[key])}
                elif key in self.sobol:
                    s, ind = self.surrogates[key], self.sobol[key]
                    effects[key]["sobol"] = {"surrogate_r2": s.r2, "surrogate_loo_r2": s.loo_r2,
                                             "surrogate_terms": [[s.names[i] for i in t] for t in s.terms],
                                             "S1": dict(zip(ind.names, map(float, ind.S1))),
                                             "ST": dict(zip(ind.names, map(float, ind.ST)))}
            else:
                effects[key] = {"not_computed": str(scr)}
        return {"study": self.study.name, "blades": self.plan.blades, "aero_model": self.study.aero_model,
                "parameters": [n for n, _, _ in self.plan.bounds],
                "bounds": {n: [lo, hi] for n, lo, hi in self.plan.bounds}, "trajectories": self.plan.trajectories,
                "levels": self.plan.levels, "seed": self.plan.seed, "effects": effects,
                "runs": [r.values() for r in self.run_rows()], "failures": self.failures,
                "statistics": self.statistics}

    def plot(self):
        from ..present.plots import plot_morris
        return plot_morris(self, {k: OUTPUTS[k][2] for k in OUTPUTS})


@dataclass(frozen=True)
class _Values:
    data: dict

    def values(self) -> dict:
        return self.data


def run_outputs(table, plan: MorrisPlan) -> dict:
    """Output name → (n_runs,) values of the design's runs (NaN: no result or no value)."""
    out = {}
    for key, (attr, scale, _) in OUTPUTS.items():
        values = []
        for run in plan.run_names:
            try:
                r = table.row(run, plan.blades)
            except KeyError:
                values.append(math.nan)
                continue
            values.append(scale * (r.d_omega_stab if attr == "d_omega_stab" else r.result.V_F_m_s))
        out[key] = np.array(values, dtype=float)
    return out


def _fmt(x, spec: str) -> str:
    return "—" if x is None or not math.isfinite(x) else format(x + 0.0, spec)


def morris_report(table: ScreeningTable, context: dict, chart: Path) -> str:
    plan, s = table.plan, table.study
    lines = [f"# Morris screening — {context.get('propeller', '')}, {plan.blades} blades", "",
             f"{s.aero_model} aerodynamics; operating points at {', '.join(f'{f:g}' for f in s.airspeed_factors)} × "
             f"V_ref = {context.get('airspeeds', '')} m/s.  {plan.trajectories} trajectories on a {plan.levels}-level "
             f"grid (seed {plan.seed}): {len(plan.design)} runs, {len(set(plan.run_names))} distinct.  Created "
             f"{context.get('created_utc', '')}.", "", run_tally(f"{len(table.rows)} configurations", table.statistics),
             "", "| parameter | range | unit |", "|---|---|---|"]
    lines += [f"| {n} | {lo:g} … {hi:g} | {TABLE1_UNITS.get(n, '-')} |" for n, lo, hi in plan.bounds]
    lines += ["", "μ* (mean |elementary effect|), μ (mean effect) and σ (their spread), each in the output's unit per "
              "full range of the parameter.  σ/μ* > 0.5 on a parameter with μ* ≥ 10 % of the largest flags an effect "
              "that depends on where it is taken (nonlinear or interacting); then a quadratic surface is fitted to the "
              "runs and its Sobol indices (parameters uniform on their ranges) tell the two apart: S1 is the variance "
              "share of the parameter alone (its linear and its own curved part), ST − S1 the share it carries only "
              "together with others — ST ≈ S1 means no interaction.", "", f"![μ*, σ]({chart.name})", ""]
    for key, (_, _, label) in OUTPUTS.items():
        scr = table.effects.get(key)
        lines += [f"## {label}", ""]
        if not isinstance(scr, Screening):
            lines += [f"Not computed: {scr}.", ""]
            continue
        ind = table.sobol.get(key)
        missing = ind if isinstance(ind, NotScreened) else None
        ind = ind if isinstance(ind, SobolIndices) else None
        lines += ["| rank | parameter | μ* | μ | σ | σ/μ* | S1 | ST |", "|---:|---|---:|---:|---:|---:|---:|---:|"]
        order = list(np.argsort(-scr.mu_star))
        for rank, i in enumerate(order, 1):
            ratio = scr.sigma[i] / scr.mu_star[i] if scr.mu_star[i] > 0 else math.nan
            lines.append(f"| {rank} | {scr.names[i]} | {scr.mu_star[i]:.4g} | {scr.mu[i]:+.4g} | {scr.sigma[i]:.4g} | "
                         f"{_fmt(ratio, '.2f')} | {_fmt(ind.S1[i] if ind else math.nan, '.3f')} | "
                         f"{_fmt(ind.ST[i] if ind else math.nan, '.3f')} |")
        if ind is not None:
            sur = table.surrogates[key]
            lines += ["", f"Flagged: {', '.join(table.flagged[key])}.  Surface: linear in every parameter and "
                      f"{sur.n_extra} products and squares of the flagged (chosen by the leave-one-out error: "
                      f"{', '.join('·'.join(sur.names[i] for i in t) for t in sur.terms if len(t) == 2) or 'none'}); "
                      f"R² {sur.r2:.4f}, leave-one-out R² {sur.loo_r2:.4f} (the score the terms were chosen by: "
                      "optimistic)" + (" — the surface does not predict the runs well: read S1 and ST as rough"
                                       if sur.loo_r2 < 0.8 else "") + "."]
        elif missing is not None:
            lines += ["", f"Flagged: {', '.join(table.flagged[key])}; no Sobol analysis: {missing}."]
        else:
            lines += ["", "No parameter flagged: the effects are close to linear and additive over the ranges "
                      "(no Sobol analysis)."]
        lines.append("")
    if table.failures:
        lines += ["## No result", ""] + [f"- {k}: {v}" for k, v in table.failures.items()]
    return "\n".join(lines) + "\n"


RUN_COLUMNS_TAIL = tuple(OUTPUTS)
EFFECT_COLUMNS = ("output", "parameter", "mu_star", "mu", "sigma", "sigma_over_mu_star", "S1", "ST")


def write_morris_outputs(table: ScreeningTable, out_dir: str | Path, context: dict) -> list[Path]:
    """``morris_runs.csv`` (the design and its outputs), ``morris.csv`` (the effects), ``morris.json``,
    ``morris.png`` and ``report.md``."""
    out = Path(out_dir)
    paths = {n: out / n for n in ("morris_runs.csv", "morris.csv", "morris.json", "morris.png", "report.md")}
    columns = ("run", "configuration") + tuple(b[0] for b in table.plan.bounds) + RUN_COLUMNS_TAIL
    write_text(paths["morris_runs.csv"], rows_csv(columns, table.run_rows()))
    write_text(paths["morris.csv"], rows_csv(EFFECT_COLUMNS, table.effect_rows()))
    write_json(paths["morris.json"], table.to_dict())
    save_figure(table.plot(), paths["morris.png"])
    write_text(paths["report.md"], morris_report(table, context, paths["morris.png"]))
    return list(paths.values())
