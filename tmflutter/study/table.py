"""The results of a sensitivity study as a table: each configuration's changes against the nominal
blade of its blade model, the antisymmetry check of the ± pairs, CSV and JSON forms."""

from __future__ import annotations

import csv
import math
from io import StringIO
from dataclasses import asdict, dataclass, field

from ..conventions import finite_or_none
from ..derivatives import PITCH_DERIVATIVES
from ..analysis.pylon import relative_change
from .definition import Configuration, Study
from .evaluate import ConfigurationResult

# The derivatives drawn in derivatives.png, in the order of the issue.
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

    ``failures`` maps a configuration name to the reason it has no result.
    """

    study: Study
    rows: tuple
    failures: dict = field(default_factory=dict)
    statistics: dict = field(default_factory=dict)

    @classmethod
    def from_results(cls, study: Study, results: dict, failures: dict, statistics: dict | None = None):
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
        return cls(study, tuple(rows), ordered, dict(statistics or {}))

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

    def to_csv(self) -> str:
        """SPEC §8 columns (then the critical modes, the self-checks and a status), one row per
        configuration in study order; empty cells where a value does not exist (no vertex; no
        flutter up to ``V_max_m_s``; a failed configuration, whose status says why)."""
        def cell(x):
            if x is None:
                return ""
            if isinstance(x, float):
                return "" if not math.isfinite(x) else repr(x)
            return str(x)
        buffer = StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(self.CSV_COLUMNS)
        by_config = {r.configuration: r for r in self.rows}
        for config in self.study.configurations:
            r = by_config.get(config)
            if r is None:
                why = self.failures.get(config.name, "no result")
                writer.writerow([config.variant, config.blades] + [""] * (len(self.CSV_COLUMNS) - 3) + [f"failed: {why}"])
                continue
            res = r.result
            values = [res.variant, res.blades, res.omega_stab_rad_s, r.d_omega_stab, res.V_F_m_s, r.dV_F_m_s]
            values += [res.derivatives[n] for n in PITCH_DERIVATIVES]
            values += [r.d_derivatives[n] for n in PITCH_DERIVATIVES]
            values += [res.critical_whirl, res.flutter_frequency_hz, res.flutter_mode, res.V_max_m_s, res.collective_deg,
                       res.linearity_error, res.isotropy_error, "ok"]
            writer.writerow([cell(v) for v in values])
        return buffer.getvalue()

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
