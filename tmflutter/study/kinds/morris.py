"""The Morris screening of the blade parameters (docs/studies.md#morris-screening): SALib's Morris
design over the Table-1 parameters' ranges run on the study machinery (cache, resume, local pool or
Dask), the elementary effects of Δω_stab and V_F, and where a parameter is flagged as nonlinear or
interacting the Sobol indices of a quadratic surface fitted to the runs (``study.screening``)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...conventions import BLADE_MODELS, finite_or_none
from ...errors import InputError
from ...inputs import arguments
from ...inputs.variants import ELASTIC_ONLY_PARAMETERS, TABLE1_PARAMETERS, TABLE1_UNITS, check_table1_name, nominal_value
from ..definition import AIRSPEED_FACTORS, Configuration, Study, StudyInputs
from ..evaluate import standard_evaluation
from ..kind import Option, StudyRequest, check_nominals, variant_cases, with_request_settings
from ..outputs import Chart, ReportParts, fmt
from ..screening import (DEFAULT_TRAJECTORIES, INFLUENTIAL, INTERACTION_RATIO, QUICK_TRAJECTORIES, Screening,
                         SobolIndices, fit_surrogate, morris_design, morris_effects, sobol_indices)
from ..table import SensitivityTable
from .interactions import (BLADES_OPTION, QUICK_OPTION, RANGE_OPTION, SCREENING_AIRSPEED_FACTORS, OnSensitivity,
                           bounds_of, check_ranges, combination, screening_ranges)
from .sensitivity import QUICK_SETTINGS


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
        from ...present.plots import plot_morris
        return plot_morris(self, {k: OUTPUTS[k][2] for k in OUTPUTS})

    # ---- the output scaffold's parts (study.outputs) ---------------------------------------
    json_name = "morris.json"

    def csv_tables(self) -> dict:
        columns = ("run", "configuration") + tuple(b[0] for b in self.plan.bounds) + RUN_COLUMNS_TAIL
        return {"morris_runs.csv": (columns, [r.values() for r in self.run_rows()]),
                "morris.csv": (EFFECT_COLUMNS, [r.values() for r in self.effect_rows()])}

    def charts(self, out_dir: Path) -> list[Chart]:
        return [Chart("morris.png", "μ*, σ", self.plot)]

    def report(self, context: dict, out_dir: Path) -> ReportParts:
        plan, s = self.plan, self.study
        intro = [f"{plan.blades} blades, {s.aero_model} aerodynamics; operating points at "
                 f"{', '.join(f'{f:g}' for f in s.airspeed_factors)} × V_ref = {context.get('airspeeds', '')} m/s.  "
                 f"{plan.trajectories} trajectories on a {plan.levels}-level grid (seed {plan.seed}): "
                 f"{len(plan.design)} runs, {len(set(plan.run_names))} distinct.", "",
                 "| parameter | range | unit |", "|---|---|---|"]
        intro += [f"| {n} | {lo:g} … {hi:g} | {TABLE1_UNITS.get(n, '-')} |" for n, lo, hi in plan.bounds]
        intro += ["", "μ* (mean |elementary effect|), μ (mean effect) and σ (their spread), each in the output's unit "
                  "per full range of the parameter.  σ/μ* > 0.5 on a parameter with μ* ≥ 10 % of the largest flags an "
                  "effect that depends on where it is taken (nonlinear or interacting); then a quadratic surface is "
                  "fitted to the runs and its Sobol indices (parameters uniform on their ranges) tell the two apart: "
                  "S1 is the variance share of the parameter alone (its linear and its own curved part), ST − S1 the "
                  "share it carries only together with others — ST ≈ S1 means no interaction."]
        lines = []
        for key, (_, _, label) in OUTPUTS.items():
            lines += [f"### {label}", ""] + self._output_lines(key) + [""]
        return ReportParts(f"Morris screening — {context.get('propeller', '')}, {plan.blades} blades", tuple(intro),
                           tuple(lines))

    def _output_lines(self, key: str) -> list[str]:
        scr = self.effects.get(key)
        if not isinstance(scr, Screening):
            return [f"Not computed: {scr}."]
        ind = self.sobol.get(key)
        missing = ind if isinstance(ind, NotScreened) else None
        ind = ind if isinstance(ind, SobolIndices) else None
        lines = ["| rank | parameter | μ* | μ | σ | σ/μ* | S1 | ST |", "|---:|---|---:|---:|---:|---:|---:|---:|"]
        for rank, i in enumerate(np.argsort(-scr.mu_star), 1):
            ratio = scr.sigma[i] / scr.mu_star[i] if scr.mu_star[i] > 0 else math.nan
            lines.append(f"| {rank} | {scr.names[i]} | {scr.mu_star[i]:.4g} | {scr.mu[i]:+.4g} | {scr.sigma[i]:.4g} | "
                         f"{fmt(ratio, '.2f')} | {fmt(ind.S1[i] if ind else math.nan, '.3f')} | "
                         f"{fmt(ind.ST[i] if ind else math.nan, '.3f')} |")
        if ind is not None:
            sur = self.surrogates[key]
            lines += ["", f"Flagged: {', '.join(self.flagged[key])}.  Surface: linear in every parameter and "
                      f"{sur.n_extra} products and squares of the flagged (chosen by the leave-one-out error: "
                      f"{', '.join('·'.join(sur.names[i] for i in t) for t in sur.terms if len(t) == 2) or 'none'}); "
                      f"R² {sur.r2:.4f}, leave-one-out R² {sur.loo_r2:.4f} (the score the terms were chosen by: "
                      "optimistic)" + (" — the surface does not predict the runs well: read S1 and ST as rough"
                                       if sur.loo_r2 < 0.8 else "") + "."]
        elif missing is not None:
            lines += ["", f"Flagged: {', '.join(self.flagged[key])}; no Sobol analysis: {missing}."]
        else:
            lines += ["", "No parameter flagged: the effects are close to linear and additive over the ranges "
                      "(no Sobol analysis)."]
        return lines

    def summary_lines(self) -> list[str]:
        lines = []
        for key, (_, _, label) in OUTPUTS.items():
            scr = self.effects.get(key)
            if isinstance(scr, Screening):
                top = ", ".join(f"{scr.names[i]} {scr.mu_star[i]:.3g}" for i in np.argsort(-scr.mu_star)[:5])
                flagged = self.flagged.get(key)
                lines.append(f"  {label}: μ* {top}" + (f"; interacting or nonlinear: {', '.join(flagged)}"
                                                       if flagged else ""))
            else:
                lines.append(f"  {label}: not computed — {scr}")
        return lines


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


RUN_COLUMNS_TAIL = tuple(OUTPUTS)
EFFECT_COLUMNS = ("output", "parameter", "mu_star", "mu", "sigma", "sigma_over_mu_star", "S1", "ST")


class MorrisKind:
    """The Morris screening of the Table-1 blade parameters, on the blade-parameter study's machinery."""

    name = "morris"
    summary = "a Morris screening of the Table-1 parameters, Sobol indices of a surface fitted to it where they interact"
    options = (
        Option("--parameters", "the Table-1 parameters screened (default: all of the blade model)",
               arguments.name_list, "NAME,..."),
        Option("--trajectories", "one-at-a-time paths, r (k + 1) runs (default 4; --quick 2)",
               arguments.count(2, 10000, "--trajectories"), "R"),
        Option("--seed", "the design's seed (default 0)", arguments.count(0, 2**31 - 1, "--seed")),
        RANGE_OPTION,
        Option("--levels", "grid levels (even, default 4)", arguments.count(2, 10, "--levels"), "N"),
        Option("--quick", "the quick study's coarse identification of rigid blades and two trajectories",
               action="store_true"),
        BLADES_OPTION,
    )

    def make(self, request: StudyRequest) -> tuple[Study, StudyInputs]:
        inputs = StudyInputs.from_files(request.propeller, request.variants, request.pylon_model,
                                        request.aircraft_model)
        study = morris_study(inputs, request.option("parameters"), request.option("trajectories"),
                             request.option("levels", 4), request.option("seed", 0), request.option("blades", "elastic"),
                             request.aero_model, request.option("quick", False), screening_ranges(request))
        return with_request_settings(study, request), inputs

    def prepare(self, study: Study, inputs: StudyInputs) -> Study:
        check_nominals(study)
        return study

    def cases(self, study: Study, propeller, settings, config: Configuration) -> list:
        return variant_cases(study, propeller, settings, config)

    def evaluation(self, study: Study, inputs: StudyInputs, config: Configuration, tm):
        return standard_evaluation(study, inputs, tm)

    def table(self, study: Study, inputs: StudyInputs, results: dict, failures: dict, statistics: dict):
        return ScreeningTable.from_sensitivity(SensitivityTable.from_results(study, results, failures, statistics))


KIND = MorrisKind()
