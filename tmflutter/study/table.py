"""The results of a sensitivity study as a table: each configuration's changes against the nominal
blade of its blade model, the antisymmetry check of the ± pairs, CSV and JSON forms."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

from ..conventions import BLADE_MODELS, finite_or_none
from ..derivatives import PITCH_DERIVATIVES
from .definition import Configuration, Study
from .evaluate import ConfigurationResult
from .outputs import Chart, ReportParts, csv_text, fmt

# The derivatives drawn in derivatives.png, the study's most telling first.
CHART_DERIVATIVES = ("Cm_q", "Cy_theta", "Cz_theta", "Cm_theta", "Cn_theta", "Cz_q")
# Antisymmetry check of a ± pair: flagged when |Δ+ + Δ−| exceeds this share of the larger |Δ|
# and the larger |Δ| exceeds the quantity's noise floor.
ANTISYMMETRY_LIMIT = 0.3
NOISE_FLOOR = {"d_omega_stab": 2e-3, "dV_F_m_s": 0.5, "derivative": 5e-3}
# A nominal derivative below this share of the largest of the eight is zero to rounding (the rigid
# blade's quasi-steady Cyθ and Cmθ, ~1e-10): its relative change is not a number.
DERIVATIVE_FLOOR = 1e-6


@dataclass(frozen=True)
class SensitivityRow:
    """A configuration's result and its changes against the nominal blade of its blade model."""

    result: ConfigurationResult
    d_omega_stab: float
    dV_F_m_s: float
    d_derivatives: dict
    # no flutter in the sweep: ΔV_F exceeds this [m/s]; the nominal without flutter: ΔV_F is below it
    dV_F_bound_m_s: float = math.nan

    @property
    def configuration(self) -> Configuration:
        return Configuration(self.result.variant, self.result.blades)


@dataclass(frozen=True)
class AntisymmetryFlag:
    """A ± pair whose changes are not roughly opposite: Δ+ + Δ− against the larger |Δ|."""

    parameter: str
    blades: str
    quantity: str
    plus: float
    minus: float

    @property
    def asymmetry(self) -> float:
        return abs(self.plus + self.minus) / max(abs(self.plus), abs(self.minus))


@dataclass(frozen=True)
class SensitivityTable:
    """The study's results, one row per configuration (nominal rows included, with zero Δs).

    ``failures`` maps a configuration name to the reason it has no result; ``inputs`` (the study's
    ``StudyInputs``, optional) lets the report split each change into the derivatives' shares.
    """

    study: Study
    rows: tuple
    failures: dict = field(default_factory=dict)
    statistics: dict = field(default_factory=dict)
    inputs: object = None

    @classmethod
    def from_results(cls, study: Study, results: dict, failures: dict, statistics: dict | None = None,
                     inputs=None):
        from ..analysis.pylon import relative_change
        rows = []
        for config in study.configurations:
            res = results.get(config)
            if res is None:
                continue
            ref = results.get(Configuration("nominal", config.blades))
            if ref is None:
                rows.append(SensitivityRow(res, math.nan, math.nan, {n: math.nan for n in PITCH_DERIVATIVES}))
                continue
            dw = relative_change(res.omega_stab_rad_s, ref.omega_stab_rad_s)
            dv = res.V_F_m_s - ref.V_F_m_s if math.isfinite(res.V_F_m_s) and math.isfinite(ref.V_F_m_s) else math.nan
            bound = res.V_max_m_s - ref.V_F_m_s if not math.isfinite(res.V_F_m_s) else math.nan
            if math.isfinite(res.V_F_m_s) and not math.isfinite(ref.V_F_m_s):
                bound = res.V_F_m_s - ref.V_max_m_s  # the nominal has none in range: ΔV_F is below this
            floor = DERIVATIVE_FLOOR * max(abs(v) for v in ref.derivatives.values())
            dd = {n: relative_change(res.derivatives[n], ref.derivatives[n]) if abs(ref.derivatives[n]) > floor
                  else math.nan for n in PITCH_DERIVATIVES}
            rows.append(SensitivityRow(res, dw, dv, dd, bound))
        ordered = {c.name: failures[c.name] for c in study.configurations if c.name in failures}
        return cls(study, tuple(rows), ordered, dict(statistics or {}), inputs)

    def row(self, variant: str, blades: str) -> SensitivityRow:
        for r in self.rows:
            if r.result.variant == variant and r.result.blades == blades:
                return r
        raise KeyError(f"{variant}-{blades}")

    @property
    def variants(self) -> list[str]:
        """Non-nominal variant names in study order (each once)."""
        out = []
        for r in self.rows:
            if r.result.variant != "nominal" and r.result.variant not in out:
                out.append(r.result.variant)
        return out

    def antisymmetry_flags(self) -> list[AntisymmetryFlag]:
        """± pairs (``X_plus``/``X_minus``) whose changes are not roughly opposite (a linearity check)."""
        flags = []
        by_name = {(r.result.variant, r.result.blades): r for r in self.rows}
        for (name, blades), plus in by_name.items():
            if not name.endswith("_plus"):
                continue
            minus = by_name.get((name[:-5] + "_minus", blades))
            if minus is None:
                continue
            pairs = [("d_omega_stab", plus.d_omega_stab, minus.d_omega_stab, NOISE_FLOOR["d_omega_stab"]),
                     ("dV_F_m_s", plus.dV_F_m_s, minus.dV_F_m_s, NOISE_FLOOR["dV_F_m_s"])]
            pairs += [(f"d_{n}", plus.d_derivatives[n], minus.d_derivatives[n], NOISE_FLOOR["derivative"])
                      for n in PITCH_DERIVATIVES]
            for quantity, a, b, floor in pairs:
                if not (math.isfinite(a) and math.isfinite(b)):
                    continue
                big = max(abs(a), abs(b))
                if big > floor and abs(a + b) > ANTISYMMETRY_LIMIT * big:
                    flags.append(AntisymmetryFlag(name[:-5], blades, quantity, a, b))
        return flags

    # ---- outputs -------------------------------------------------------------------------
    CSV_COLUMNS = (("variant", "blades", "omega_stab_rad_s", "d_omega_stab", "V_F_m_s", "dV_F_m_s")
                   + PITCH_DERIVATIVES + tuple(f"d_{n}" for n in PITCH_DERIVATIVES)
                   + ("critical_whirl", "flutter_frequency_hz", "flutter_mode", "V_max_m_s", "collective_deg",
                      "linearity_error", "isotropy_error", "status"))

    def csv_rows(self) -> list[dict]:
        """The columns of docs/files.md#study-directories (then the critical modes, the self-checks and a status), one row per
        configuration in study order; no value where one does not exist (no vertex; no flutter up
        to ``V_max_m_s``; a failed configuration, whose status says why)."""
        by_config = {r.configuration: r for r in self.rows}
        out = []
        for config in self.study.configurations:
            r = by_config.get(config)
            if r is None:
                why = self.failures.get(config.name, "no result")
                out.append({"variant": config.variant, "blades": config.blades, "status": f"failed: {why}"})
                continue
            res = r.result
            values = [res.variant, res.blades, res.omega_stab_rad_s, r.d_omega_stab, res.V_F_m_s, r.dV_F_m_s]
            values += [res.derivatives[n] for n in PITCH_DERIVATIVES]
            values += [r.d_derivatives[n] for n in PITCH_DERIVATIVES]
            values += [res.critical_whirl, res.flutter_frequency_hz, res.flutter_mode, res.V_max_m_s, res.collective_deg,
                       res.linearity_error, res.isotropy_error, "ok"]
            out.append(dict(zip(self.CSV_COLUMNS, values)))
        return out

    def to_csv(self) -> str:
        """``sensitivity.csv``'s text."""
        return csv_text(self.CSV_COLUMNS, self.csv_rows())

    def to_dict(self) -> dict:
        return {"study": self.study.name, "aero_model": self.study.aero_model,
                "airspeed_factors": list(self.study.airspeed_factors),
                "rows": [dict(r.result.to_dict(), d_omega_stab=finite_or_none(r.d_omega_stab),
                              dV_F_m_s=finite_or_none(r.dV_F_m_s), dV_F_bound_m_s=finite_or_none(r.dV_F_bound_m_s),
                              d_derivatives={k: finite_or_none(v) for k, v in r.d_derivatives.items()})
                         for r in self.rows],
                "failures": self.failures, "statistics": self.statistics,
                "antisymmetry_flags": [asdict(f) for f in self.antisymmetry_flags()]}

    def plot_derivatives(self, axes=None):
        from ..present.plots import plot_sensitivity_derivatives
        return plot_sensitivity_derivatives(self, CHART_DERIVATIVES, axes=axes)

    def plot_pylon(self, ax=None):
        from ..present.plots import plot_sensitivity_bars
        return plot_sensitivity_bars(self, "pylon", ax=ax)

    def plot_aircraft(self, ax=None):
        from ..present.plots import plot_sensitivity_bars
        return plot_sensitivity_bars(self, "aircraft", ax=ax)

    # ---- the output scaffold's parts (study.outputs) ---------------------------------------
    json_name = "sensitivity.json"

    def csv_tables(self) -> dict:
        return {"sensitivity.csv": (self.CSV_COLUMNS, self.csv_rows())}

    def results(self) -> dict:
        return {r.configuration.name: r.result for r in self.rows}

    def charts(self, out_dir: Path) -> list[Chart]:
        return [Chart("pylon.png", "Δω_stab", self.plot_pylon), Chart("aircraft.png", "ΔV_F", self.plot_aircraft),
                Chart("derivatives.png", "derivatives", self.plot_derivatives)]

    def report(self, context: dict, out_dir: Path) -> ReportParts:
        """The blade-parameter study's report: settings, the nominals, the changes, the ± pairs'
        linearity and (with the inputs) the changes split into the derivatives' shares."""
        s = self.study
        trim = "the propeller file's" if s.trim is None else ":".join(str(x) for x in s.trim if x is not None)
        intro = [f"Aerodynamics: **{s.aero_model}**; trim: {trim}; operating points at "
                 f"{', '.join(f'{f:g}' for f in s.airspeed_factors)} × V_ref = {context.get('airspeeds', '')} m/s; "
                 f"pylon model and derivatives at {s.reference_factor:g} × V_ref; aircraft p-k sweep over the "
                 f"identified range in {s.speed_step_m_s:g} m/s steps.", ""]
        for blades, overrides in s.settings_overrides.items():
            shown = ", ".join(f"{k} = {v:g}" if isinstance(v, (int, float)) else f"{k} = {v}"
                              for k, v in overrides.items())
            intro += [f"Identification settings for {blades} blades: {shown}.", ""]
        intro += ["Δω_stab = (ω_stab − ω_stab,nominal)/ω_stab,nominal, positive = less stable; ΔV_F = V_F − "
                  "V_F,nominal, negative = less stable; derivative changes (C − C_nominal)/C_nominal (positive: the "
                  "derivative grew in its nominal sign's direction; below −100 % it changed sign; n/a: the nominal is "
                  "zero to rounding), each against the nominal blade of the same blade model. `sensitivity.csv` "
                  "holds the same changes as fractions.", ""]
        for blades in BLADE_MODELS:
            try:
                ref = self.row("nominal", blades).result
            except KeyError:
                continue
            flutter = (f"V_F = {ref.V_F_m_s:.2f} m/s at {ref.flutter_frequency_hz:.3f} Hz ({ref.flutter_mode})"
                       if math.isfinite(ref.V_F_m_s) else f"no flutter up to {ref.V_max_m_s:.1f} m/s (no ΔV_F)")
            intro.append(f"- nominal {blades}: ω_stab = {fmt(ref.omega_stab_rad_s, '.4f')} rad/s "
                         f"({ref.critical_whirl or '—'} whirl), {flutter}")
        intro += ["", "V_F “> V” means no flutter up to the highest identified airspeed V (ΔV_F then gives a lower "
                  "bound, a hatched bar in the chart; “< Δ” an upper bound where the nominal has no flutter in range). "
                  "Missing bars are marked n/a."]
        sections = [("Linearity of the ± pairs", self._linearity_lines())]
        if self.inputs is not None:
            from .explain import decomposition_lines
            sections.append(("Why: the changes split into the derivatives' shares",
                             decomposition_lines(self, self.inputs, Path(out_dir) / "transfer_matrices")))
        return ReportParts(f"Whirl-flutter sensitivity study `{s.name}` — {context.get('propeller', '')}",
                           tuple(intro), tuple(self._result_lines()), tuple(sections))

    def _result_lines(self) -> list[str]:
        lines = ["| variant | blades | ω_stab [rad/s] | Δω_stab [%] | V_F [m/s] | ΔV_F [m/s] | "
                 + " | ".join(f"Δ{n} [%]" for n in CHART_DERIVATIVES) + " |",
                 "|---|---|---:|---:|---:|---:|" + "---:|" * len(CHART_DERIVATIVES)]
        for r in self.rows:
            res = r.result
            v_f, dv_f = fmt(res.V_F_m_s, '.2f'), fmt(r.dV_F_m_s, '+.2f')
            if not math.isfinite(res.V_F_m_s):
                v_f = f"> {res.V_max_m_s:.1f}"
                dv_f = f"> {r.dV_F_bound_m_s:+.2f}" if math.isfinite(r.dV_F_bound_m_s) else "—"
            elif math.isfinite(r.dV_F_bound_m_s):  # the nominal has no flutter in range
                dv_f = f"< {r.dV_F_bound_m_s:+.2f}"
            lines.append(f"| {res.variant} | {res.blades} | {fmt(res.omega_stab_rad_s, '.4f')} | "
                         f"{fmt(r.d_omega_stab, '+.3f', 100)} | {v_f} | {dv_f} | "
                         + " | ".join(fmt(r.d_derivatives[n], "+.2f", 100) if math.isfinite(r.d_derivatives[n])
                                      else "n/a" for n in CHART_DERIVATIVES) + " |")
        return lines

    def _linearity_lines(self) -> list[str]:
        flags = self.antisymmetry_flags()
        if not flags:
            return ["Every ± pair changes every quantity roughly antisymmetrically."]
        lines = [f"Pairs whose changes are not roughly opposite (|Δ+ + Δ−| > {ANTISYMMETRY_LIMIT:g} × max |Δ|, above "
                 "the noise floor): the response to that parameter is not linear over the variant's range.", "",
                 "| parameter | blades | quantity | Δ+ | Δ− | asymmetry |", "|---|---|---|---:|---:|---:|"]
        for f in flags:
            lines.append(f"| {f.parameter} | {f.blades} | {f.quantity} | {f.plus:+.4g} | {f.minus:+.4g} | "
                         f"{f.asymmetry:.2f} |")
        return lines

    def summary_lines(self) -> list[str]:
        lines = []
        for r in self.rows:
            res = r.result
            if math.isfinite(res.V_F_m_s):
                flutter = f"V_F {res.V_F_m_s:8.2f} m/s ({r.dV_F_m_s:+7.2f} m/s)"
            else:
                flutter = f"V_F > {res.V_max_m_s:.1f} m/s (no flutter in range)"
            lines.append(f"  {res.variant:16s} {res.blades:8s} ω_stab {res.omega_stab_rad_s:8.4f} rad/s "
                         f"({100 * r.d_omega_stab:+7.3f} %)   {flutter}")
        return lines
