"""Two-parameter maps (docs/studies.md#interaction-maps): Δω_stab and ΔV_F over a grid of two Table-1 blade parameters
changed together, each against its blade model's nominal, with what is not additive — the
interaction I(a, b) = Δ(a, b) − Δ(a, b₀) − Δ(a₀, b), where a₀, b₀ are the nominal values (always
levels of the grid)."""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...conventions import BLADE_MODELS, NAME_PATTERN, finite_or_none
from ...errors import InputError
from ...inputs import arguments
from ...inputs.variants import (TABLE1_PARAMETERS, CombinedVariant, Variant, check_table1_name, nominal_value,
                                parameter_range, parameter_variant)
from ..definition import AIRSPEED_FACTORS, Configuration, Study, StudyInputs
from ..evaluate import standard_evaluation
from ..kind import Option, StudyRequest, check_nominals, variant_cases, with_request_settings
from ..outputs import Chart, ReportParts, fmt
from ..table import SensitivityTable
from .sensitivity import QUICK_SETTINGS

# the default maps (elastic blades; docs/studies.md#interaction-maps); rigid blades have no stiffness to vary
DEFAULT_PAIRS = {"elastic": (("sweep", "GJ"), ("CL0", "EI_oop"), ("CLa", "sweep")),
                 "rigid": (("CLa", "sweep"), ("CL0", "CMa"))}
MAX_LEVELS = 10
MAX_GRID_POINTS = 400
# the interaction and screening studies fly up to 1.4 × V_ref: the paper study's 1.2 leaves the
# elastic blade's V_F (163 m/s nominal, 170 m/s the top) out of range for many combinations, and at
# 1.5 × V_ref G5's blade tips run at Mach 0.97, beyond what the strip theory holds (limits.MACH_LIMIT;
# 1.4: 0.94) (the quick settings keep the paper study's airspeeds)
SCREENING_AIRSPEED_FACTORS = AIRSPEED_FACTORS + (1.4,)


def _number(v: float) -> str:
    return f"{v:.12g}".replace("+", "")  # (an exponent's sign is no name character)


def combination(values: dict, nominal: dict, inputs: StudyInputs, blades: str) -> tuple[str, CombinedVariant | None]:
    """The configuration that sets the Table-1 parameters to ``values`` (name → value): its variant
    name and the variant to add to the study (None: the nominal, or the variants file's own variant
    of a single change, e.g. ``CLa_const_plus`` — the same blade under the same name, so the same
    cache entry as the paper study's).  A new combination is named after its changes in Table-1
    order (``CLa7.2483-sweep0.1``), or by a digest of them where that is longer than a name may be;
    it is applied to the propeller here, so that a value the blade cannot take is refused now."""
    changed = {n: float(values[n]) for n in TABLE1_PARAMETERS
               if n in values and not math.isclose(values[n], nominal[n], rel_tol=1e-12, abs_tol=1e-15)}
    if not changed:
        return "nominal", None
    if len(changed) == 1:
        (n, v), = changed.items()
        for known in inputs.variants.values():
            if isinstance(known, Variant) and (known.parameter, known.kind) == TABLE1_PARAMETERS[n] and \
                    blades in known.blades and math.isclose(known.value, v, rel_tol=1e-12, abs_tol=1e-15):
                return known.name, None
    name = "-".join(f"{n}{_number(v)}" for n, v in changed.items())
    if not NAME_PATTERN.fullmatch(name):
        name = "combo-" + hashlib.sha256(repr(sorted(changed.items())).encode()).hexdigest()[:12]
    variant = CombinedVariant(name, tuple(parameter_variant(n, v) for n, v in changed.items()))
    try:
        variant.apply(inputs.propeller, blades)
    except InputError as exc:
        shown = ", ".join(f"{n} = {v:g}" for n, v in changed.items())
        raise InputError(f"the blade with {shown} is refused: {str(exc).removeprefix(f'variant {name}: ')}") from None
    return name, variant


def check_ranges(ranges: dict | None, blades: str) -> dict:
    """User ranges (name → (low, high)): Table-1 names, finite, of positive width."""
    out = {}
    for name, (lo, hi) in (ranges or {}).items():
        check_table1_name(name, blades)
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise InputError(f"the range of {name} must be finite, got {lo:g} … {hi:g}")
        if not hi > lo:
            raise InputError(f"the range of {name}, {lo:g} … {hi:g}, has no width: give LOW < HIGH")
        if TABLE1_PARAMETERS[name][1] == "scale" and lo <= 0.0:
            raise InputError(f"the range of {name} scales a stiffness: it must stay above 0, got {lo:g}")
        out[name] = (float(lo), float(hi))
    return out


def bounds_of(names, inputs: StudyInputs, ranges: dict) -> dict:
    """name → (low, high): the user's range, else the variants file's (the ± changes of
    docs/models.md#blade-parameter-variants)."""
    return {n: ranges.get(n) or parameter_range(inputs.propeller, inputs.variants, n) for n in names}


@dataclass(frozen=True)
class InteractionPlan:
    """The grid of an interaction study.

    Parameters
    ----------
    blades : str
    pairs : tuple of (str, str)
        The Table-1 parameters mapped together.
    levels : tuple of (str, tuple of float)
        Each parameter's grid values, its nominal among them, ascending.
    nominal : tuple of (str, float)
    names : tuple of ((a, value, b, value), str)
        The variant name of each grid point.
    """

    blades: str
    pairs: tuple
    levels: tuple
    nominal: tuple

    def levels_of(self, name: str) -> tuple:
        return dict(self.levels)[name]

    names: tuple = ()

    def point(self, a: str, va: float, b: str, vb: float) -> Configuration:
        """The configuration of one grid point of the map of (a, b)."""
        return Configuration(dict(self.names)[(a, va, b, vb)], self.blades)


def interactions_study(inputs: StudyInputs, pairs=None, n_levels: int = 3, blades: str = "elastic",
                       aero_model: str = "unsteady", quick: bool = False, ranges: dict | None = None) -> Study:
    """The maps of ``pairs`` (default: ``DEFAULT_PAIRS``) on ``blades``: ``n_levels`` equally spaced values
    over each parameter's range, with its nominal value added where it is not one of them."""
    if blades not in BLADE_MODELS:
        raise InputError(f"unknown blade model {blades!r}; use {' or '.join(BLADE_MODELS)}")
    pairs = tuple(tuple(p) for p in (pairs or DEFAULT_PAIRS[blades]))
    if len({frozenset(p) for p in pairs}) != len(pairs):
        raise InputError("a pair of parameters is mapped twice (A:B and B:A are one map)")
    for a, b in pairs:
        check_table1_name(a, blades)
        check_table1_name(b, blades)
        if a == b:
            raise InputError(f"a map needs two different parameters, got {a} twice")
    if not (isinstance(n_levels, int) and 2 <= n_levels <= MAX_LEVELS):
        raise InputError(f"a map takes 2 to {MAX_LEVELS} levels per parameter, got {n_levels!r}")
    ranges = check_ranges(ranges, blades)
    params = list(dict.fromkeys(n for p in pairs for n in p))
    unused = sorted(set(ranges) - set(params))
    if unused:
        raise InputError(f"--range {unused[0]} is not a parameter of the maps ({', '.join(params)})")
    bounds = bounds_of(params, inputs, ranges)
    nominal = {n: nominal_value(inputs.propeller, n) for n in params}
    levels = {}
    for n in params:
        lo, hi = bounds[n]
        # the nominal exactly (a level within rounding of it becomes it): the lines through it
        values = [v for v in map(float, np.linspace(lo, hi, n_levels))
                  if not math.isclose(v, nominal[n], rel_tol=1e-12, abs_tol=1e-15)]
        levels[n] = tuple(sorted(values + [nominal[n]]))
    points = sum(len(levels[a]) * len(levels[b]) for a, b in pairs)
    if points > MAX_GRID_POINTS:
        raise InputError(f"the maps have {points} grid points, more than the {MAX_GRID_POINTS} an interaction study "
                         "may take: fewer levels or pairs")
    variants, names = {}, {}
    for a, b in pairs:
        for va in levels[a]:
            for vb in levels[b]:
                name, v = combination({a: va, b: vb}, nominal, inputs, blades)
                names[(a, va, b, vb)] = name
                if v is not None:
                    variants[name] = v
    plan = InteractionPlan(blades, pairs, tuple(levels.items()), tuple(nominal.items()), tuple(names.items()))
    configs = tuple(Configuration(n, blades) for n in dict.fromkeys(["nominal", *names.values()]))
    overrides = {b: dict(v) for b, v in QUICK_SETTINGS.items()} if quick else {}
    return Study("interactions", configs, aero_model,
                 airspeed_factors=AIRSPEED_FACTORS if quick else SCREENING_AIRSPEED_FACTORS,
                 settings_overrides=overrides, kind="interactions", variants=tuple(variants.values()), plan=plan)


@dataclass(frozen=True)
class InteractionCell:
    """One grid point of a map: the two values, the result's row (None: no result) and its change
    split into the additive part (the two one-parameter lines through the nominal) and the rest."""

    pair: tuple
    a_value: float
    b_value: float
    row: object
    additive: dict
    interaction: dict

    def values(self) -> dict:
        a, b = self.pair
        out = {"pair": f"{a}×{b}", "a": a, "a_value": self.a_value, "b": b, "b_value": self.b_value}
        r = self.row
        res = r.result if r is not None else None
        out.update({
            "omega_stab_rad_s": finite_or_none(res.omega_stab_rad_s) if res else None,
            "d_omega_stab": finite_or_none(r.d_omega_stab) if r else None,
            "d_omega_stab_additive": finite_or_none(self.additive["d_omega_stab"]),
            "d_omega_stab_interaction": finite_or_none(self.interaction["d_omega_stab"]),
            "V_F_m_s": finite_or_none(res.V_F_m_s) if res else None,
            "dV_F_m_s": finite_or_none(r.dV_F_m_s) if r else None,
            "dV_F_additive_m_s": finite_or_none(self.additive["dV_F_m_s"]),
            "dV_F_interaction_m_s": finite_or_none(self.interaction["dV_F_m_s"]),
            "V_max_m_s": res.V_max_m_s if res else None,
            "status": "ok" if r is not None else "no result"})
        return out


INTERACTION_COLUMNS = ("pair", "a", "a_value", "b", "b_value", "omega_stab_rad_s", "d_omega_stab",
                       "d_omega_stab_additive", "d_omega_stab_interaction", "V_F_m_s", "dV_F_m_s", "dV_F_additive_m_s",
                       "dV_F_interaction_m_s", "V_max_m_s", "status")
QUANTITIES = ("d_omega_stab", "dV_F_m_s")


class OnSensitivity:
    """A table read off a study's sensitivity table (its ``sensitivity``): the study, failures,
    tallies and rows are that table's."""

    @property
    def study(self) -> Study:
        return self.sensitivity.study

    @property
    def failures(self) -> dict:
        return self.sensitivity.failures

    @property
    def statistics(self) -> dict:
        return self.sensitivity.statistics

    @property
    def rows(self) -> tuple:
        return self.sensitivity.rows

    def results(self) -> dict:
        return self.sensitivity.results()


@dataclass(frozen=True)
class InteractionTable(OnSensitivity):
    """The maps of an interaction study, read off its sensitivity table (the changes against the
    nominal)."""

    sensitivity: object
    plan: InteractionPlan

    @classmethod
    def from_sensitivity(cls, table) -> "InteractionTable":
        return cls(table, table.study.plan)

    def _row(self, config: Configuration):
        try:
            return self.sensitivity.row(config.variant, config.blades)
        except KeyError:
            return None

    def _delta(self, row, quantity: str) -> float:
        return math.nan if row is None else float(getattr(row, quantity))

    def cells(self, pair: tuple) -> list[InteractionCell]:
        """The grid of ``pair`` (a, b), a's values outer."""
        a, b = pair
        plan = self.plan
        nominal = dict(plan.nominal)
        out = []
        for va in plan.levels_of(a):
            line_a = self._row(plan.point(a, va, b, nominal[b]))
            for vb in plan.levels_of(b):
                row = self._row(plan.point(a, va, b, vb))
                line_b = self._row(plan.point(a, nominal[a], b, vb))
                additive = {q: self._delta(line_a, q) + self._delta(line_b, q) for q in QUANTITIES}
                interaction = {q: self._delta(row, q) - additive[q] for q in QUANTITIES}
                out.append(InteractionCell(pair, va, vb, row, additive, interaction))
        return out

    def grid(self, pair: tuple, quantity: str, part: str = "total") -> np.ndarray:
        """(n_a, n_b) of ``quantity`` (``d_omega_stab`` or ``dV_F_m_s``): ``total``, ``additive`` or
        ``interaction``."""
        a, b = pair
        cells = self.cells(pair)
        if part == "total":
            values = [self._delta(c.row, quantity) for c in cells]
        else:
            values = [getattr(c, part)[quantity] for c in cells]
        return np.array(values).reshape(len(self.plan.levels_of(a)), len(self.plan.levels_of(b)))

    def non_additivity(self, pair: tuple, quantity: str) -> float:
        """Largest |interaction| over the grid against the largest |Δ| (NaN: a value missing)."""
        total, inter = self.grid(pair, quantity), self.grid(pair, quantity, "interaction")
        if not np.all(np.isfinite(total)):
            return math.nan
        big = np.max(np.abs(total))
        return float(np.max(np.abs(inter)) / big) if big > 0.0 else 0.0

    # ---- the output scaffold's parts (study.outputs) ---------------------------------------
    json_name = "interactions.json"

    def csv_tables(self) -> dict:
        return {"interactions.csv": (INTERACTION_COLUMNS, [c.values() for p in self.plan.pairs for c in self.cells(p)])}

    def to_dict(self) -> dict:
        return {"study": self.study.name, "blades": self.plan.blades, "aero_model": self.study.aero_model,
                "levels": {n: list(v) for n, v in self.plan.levels},
                "pairs": [{"a": a, "b": b, "non_additivity": {q: finite_or_none(self.non_additivity((a, b), q))
                                                              for q in QUANTITIES},
                           "cells": [c.values() for c in self.cells((a, b))]} for a, b in self.plan.pairs],
                "failures": self.failures, "statistics": self.statistics}

    def plot(self):
        from ...present.plots import plot_interaction_maps
        return plot_interaction_maps(self)

    def charts(self, out_dir: Path) -> list[Chart]:
        return [Chart("interactions.png", "maps", self.plot)]

    def report(self, context: dict, out_dir: Path) -> ReportParts:
        plan, s = self.plan, self.study
        intro = (f"{plan.blades} blades, {s.aero_model} aerodynamics; operating points at "
                 f"{', '.join(f'{f:g}' for f in s.airspeed_factors)} × V_ref = {context.get('airspeeds', '')} m/s "
                 "(pylon at 1 × V_ref, aircraft over the range).", "",
                 "Δω_stab (relative, positive = less stable) and ΔV_F [m/s] (negative = less stable) against the "
                 "nominal; I = Δ(a, b) − Δ(a, b₀) − Δ(a₀, b) is what the two one-parameter changes through the nominal "
                 "(a₀, b₀) do not add up to — zero where the parameters act independently.")
        nominal = dict(plan.nominal)
        lines = []
        for a, b in plan.pairs:
            na = {q: self.non_additivity((a, b), q) for q in QUANTITIES}
            lines += [f"### {a} × {b}", "",
                      f"Nominal {a} = {nominal[a]:g}, {b} = {nominal[b]:g}.  Largest |I| / largest |Δ| on the grid: "
                      f"ω_stab {fmt(na['d_omega_stab'], '.1f', 100)} %, V_F {fmt(na['dV_F_m_s'], '.1f', 100)} %.", "",
                      f"| {a} | {b} | ω_stab [rad/s] | Δω_stab [%] | I [%] | V_F [m/s] | ΔV_F [m/s] | I [m/s] |",
                      "|---:|---:|---:|---:|---:|---:|---:|---:|"]
            for c in self.cells((a, b)):
                v = c.values()
                vf = fmt(v["V_F_m_s"], ".2f")
                if v["V_F_m_s"] is None and v["V_max_m_s"] is not None:
                    vf = f"> {v['V_max_m_s']:.1f}"
                lines.append(f"| {c.a_value:g} | {c.b_value:g} | {fmt(v['omega_stab_rad_s'], '.4f')} | "
                             f"{fmt(v['d_omega_stab'], '+.3f', 100)} | {fmt(v['d_omega_stab_interaction'], '+.3f', 100)} | "
                             f"{vf} | {fmt(v['dV_F_m_s'], '+.2f')} | {fmt(v['dV_F_interaction_m_s'], '+.2f')} |")
            lines.append("")
        return ReportParts(f"Two-parameter maps — {context.get('propeller', '')}, {plan.blades} blades", intro,
                           tuple(lines))

    def summary_lines(self) -> list[str]:
        lines = []
        for a, b in self.plan.pairs:
            w, v = (self.non_additivity((a, b), q) for q in QUANTITIES)
            shown = [f"{name} {100 * x:.1f} %" if math.isfinite(x) else f"{name} —"
                     for name, x in (("ω_stab", w), ("V_F", v))]
            lines.append(f"  {a} × {b}: largest interaction / largest change: {', '.join(shown)}")
        return lines


def screening_ranges(request: StudyRequest) -> dict:
    """The ``--range NAME=LOW,HIGH`` options as name → (low, high), each name once."""
    ranges = {}
    for name, bounds in request.option("ranges", ()):
        if name in ranges:
            raise InputError(f"--range {name} is given twice")
        ranges[name] = bounds
    return ranges


# the options the interaction and Morris studies share
BLADES_OPTION = Option("--blades", "the blades whose parameters vary (default elastic)", choices=BLADE_MODELS)
RANGE_OPTION = Option("--range", "a parameter's range instead of the variants file's ± changes (repeatable)",
                      arguments.parameter_range, "NAME=LOW,HIGH", action="append", dest="ranges")
QUICK_OPTION = Option("--quick", "the quick study's coarse identification of rigid blades", action="store_true")


class InteractionKind:
    """Two-parameter maps of Table-1 blade parameters, on the blade-parameter study's machinery."""

    name = "interactions"
    summary = "two-parameter maps"
    options = (
        Option("--pairs", "the Table-1 parameters mapped together (default sweep:GJ,CL0:EI_oop,CLa:sweep; rigid "
               "blades CLa:sweep,CL0:CMa)", arguments.pairs, "A:B,..."),
        RANGE_OPTION,
        Option("--levels", "values per parameter on each map (default 3, the nominal added where it is not one)",
               arguments.count(2, 10, "--levels"), "N"),
        QUICK_OPTION,
        BLADES_OPTION,
    )

    def make(self, request: StudyRequest) -> tuple[Study, StudyInputs]:
        inputs = StudyInputs.from_files(request.propeller, request.variants, request.pylon_model,
                                        request.aircraft_model)
        study = interactions_study(inputs, request.option("pairs"), request.option("levels", 3),
                                   request.option("blades", "elastic"), request.aero_model,
                                   request.option("quick", False), screening_ranges(request))
        return with_request_settings(study, request), inputs

    def prepare(self, study: Study, inputs: StudyInputs) -> Study:
        check_nominals(study)
        return study

    def cases(self, study: Study, propeller, settings, config: Configuration) -> list:
        return variant_cases(study, propeller, settings, config)

    def evaluation(self, study: Study, inputs: StudyInputs, config: Configuration, tm):
        return standard_evaluation(study, inputs, tm)

    def table(self, study: Study, inputs: StudyInputs, results: dict, failures: dict, statistics: dict):
        return InteractionTable.from_sensitivity(SensitivityTable.from_results(study, results, failures, statistics))


KIND = InteractionKind()
