"""The thrust study (docs/studies.md#thrust-study): G5, rigid and elastic, at the reference airspeed
and rpm from windmilling to 1 MW of shaft power, with ``unsteady`` and ``unsteady-inflow``
aerodynamics — the eight pitch derivatives, the pylon's ω_stab and critical whirl, and the
aircraft's V_F with the power held along the airspeed sweep; its table, charts and report."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ...conventions import BLADE_MODELS, finite_or_none
from ...derivatives import PITCH_DERIVATIVES
from ..definition import Configuration, Study, StudyInputs
from ..evaluate import ConfigurationResult, standard_evaluation
from ..kind import StudyRequest, variant_cases, with_request_settings
from ..outputs import Chart, ReportParts, fmt

# G5 rigid and elastic from windmilling to 1 MW of shaft power, with and without induced inflow; the
# power is held along the aircraft's airspeed sweep.  The sweep starts at half the reference
# airspeed: at a quarter of it 1 MW would stall G5's blades without inflow (the most it makes within
# the linear polar there is 0.35 MW).
THRUST_POWERS_W = (0.0, 200e3, 400e3, 600e3, 800e3, 1000e3)
THRUST_AERO_MODELS = ("unsteady", "unsteady-inflow")
THRUST_AIRSPEED_FACTORS = (0.5, 0.75, 1.0, 1.2)
THRUST_COLUMNS = ("aero", "blades", "trim", "target", "thrust_N", "torque_Nm", "collective_deg", "omega_stab_rad_s",
                  "critical_whirl", "V_F_m_s") + PITCH_DERIVATIVES


@dataclass(frozen=True)
class ThrustPoint:
    """A configuration's own aerodynamic model and trim (kind, SI target; windmilling: None)."""

    aero_model: str
    trim: tuple

    def configuration_name(self, variant: str, blades: str) -> str:
        kind, target = self.trim
        return f"{kind}{'' if target is None else f'{target:.10g}'}-{variant}-{blades}-{self.aero_model}"


def thrust_configurations(powers_W=THRUST_POWERS_W, aero_models=THRUST_AERO_MODELS, blades=BLADE_MODELS) -> tuple:
    """Every blade model × aerodynamic model × shaft power (0: the windmilling trim)."""
    return tuple(Configuration("nominal", b, ThrustPoint(aero, ("windmilling", None) if p == 0.0 else ("power", p)))
                 for aero in aero_models for b in blades for p in powers_W)


def thrust_study(aero_model: str = "unsteady", configurations=None,
                 airspeed_factors=THRUST_AIRSPEED_FACTORS) -> Study:
    """The thrust study of ``configurations`` (default: ``thrust_configurations()``)."""
    return Study("thrust", configurations or thrust_configurations(), aero_model, airspeed_factors=airspeed_factors,
                 kind="thrust")


@dataclass(frozen=True)
class ThrustRow:
    """One configuration of the thrust study: its trim (kind, shaft power [W] or None) and result."""

    trim: str
    target: float | None
    result: ConfigurationResult

    def values(self) -> dict:
        r = self.result
        out = {"aero": r.aero_model, "blades": r.blades, "trim": self.trim, "target": self.target,
               "thrust_N": r.thrust_N, "torque_Nm": r.torque_Nm, "collective_deg": r.collective_deg,
               "omega_stab_rad_s": finite_or_none(r.omega_stab_rad_s), "critical_whirl": r.critical_whirl,
               "V_F_m_s": finite_or_none(r.V_F_m_s)}
        out.update({n: r.derivatives[n] for n in PITCH_DERIVATIVES})
        return out


@dataclass(frozen=True)
class ThrustTable:
    """The thrust study's results: a row per configuration, the failures and the run's tallies."""

    study: Study
    rows: tuple
    failures: dict
    statistics: dict

    @classmethod
    def from_results(cls, study: Study, results: dict, failures: dict, statistics: dict) -> "ThrustTable":
        rows = [ThrustRow(c.point.trim[0], c.point.trim[1], results[c]) for c in study.configurations if c in results]
        rows.sort(key=lambda r: (r.result.aero_model, r.result.blades, r.result.thrust_N))
        return cls(study, tuple(rows), dict(failures), dict(statistics))

    def series(self) -> dict:
        """(aero model, blades) → rows in thrust order."""
        out: dict = {}
        for r in self.rows:
            out.setdefault((r.result.aero_model, r.result.blades), []).append(r)
        return out

    # ---- the output scaffold's parts (study.outputs) ---------------------------------------
    json_name = "thrust_study.json"

    def csv_tables(self) -> dict:
        return {"thrust_study.csv": (THRUST_COLUMNS, [r.values() for r in self.rows])}

    def to_dict(self) -> dict:
        return {"study": self.study.name, "rows": [r.values() for r in self.rows], "failures": self.failures,
                "statistics": self.statistics}

    def results(self) -> dict:
        return {ThrustPoint(r.result.aero_model, (r.trim, r.target)).configuration_name(r.result.variant, r.result.blades):
                r.result for r in self.rows}

    def charts(self, out_dir: Path) -> list[Chart]:
        from ...present.plots import plot_thrust_derivatives, plot_thrust_stability
        return [Chart("thrust_derivatives.png", "pitch derivatives against thrust",
                      lambda: plot_thrust_derivatives(self, PITCH_DERIVATIVES)),
                Chart("thrust_stability.png", "ω_stab and V_F against thrust", lambda: plot_thrust_stability(self))]

    def report(self, context: dict, out_dir: Path) -> ReportParts:
        intro = (f"Shaft power from windmilling to 1 MW at the reference rpm, held along the airspeed sweep "
                 f"({context.get('airspeeds', '')} m/s; pylon and derivatives at the reference airspeed), rigid and "
                 f"elastic blades, `unsteady` and `unsteady-inflow` aerodynamics; {len(self.rows)} configurations.",)
        lines = ["| aero | blades | trim | thrust [N] | collective [deg] | ω_stab [rad/s] | whirl | V_F [m/s] | "
                 "Czθ | Cnθ | Cmq |", "|" + "---|" * 11]
        for r in self.rows:
            v = r.values()
            trim = v["trim"] if v["target"] is None else f"{v['trim']} {v['target'] / 1e3:g} kW"
            lines.append(f"| {v['aero']} | {v['blades']} | {trim} | {v['thrust_N']:.0f} | {v['collective_deg']:.3f} | "
                         f"{fmt(v['omega_stab_rad_s'], '.3f')} | {v['critical_whirl'] or '—'} | "
                         f"{fmt(v['V_F_m_s'], '.2f')} | {v['Cz_theta']:.4f} | {v['Cn_theta']:.4f} | {v['Cm_q']:.4f} |")
        return ReportParts(f"Thrust study — {context.get('propeller', '')}", intro, tuple(lines))

    def summary_lines(self) -> list[str]:
        lines = []
        for r in self.rows:
            v = r.values()
            lines.append(f"  {v['aero']:16s} {v['blades']:8s} thrust {v['thrust_N']:9.1f} N  ω_stab "
                         f"{fmt(v['omega_stab_rad_s'], '.3f')} rad/s  V_F {fmt(v['V_F_m_s'], '.2f')} m/s")
        return lines


class ThrustKind:
    """G5 from windmilling to 1 MW of shaft power, with and without induced inflow."""

    name = "thrust"
    summary = "windmilling to 1 MW shaft power, with and without inflow"
    options = ()

    def make(self, request: StudyRequest) -> tuple[Study, StudyInputs]:
        inputs = StudyInputs.from_files(request.propeller, request.variants, request.pylon_model,
                                        request.aircraft_model)
        return with_request_settings(thrust_study(request.aero_model), request, own_trim=True), inputs

    def prepare(self, study: Study, inputs: StudyInputs) -> Study:
        return study

    def cases(self, study: Study, propeller, settings, config: Configuration) -> list:
        return variant_cases(study, propeller, settings, config, aero_model=config.point.aero_model,
                             trim=config.point.trim)

    def evaluation(self, study: Study, inputs: StudyInputs, config: Configuration, tm):
        return standard_evaluation(study, inputs, tm)

    def table(self, study: Study, inputs: StudyInputs, results: dict, failures: dict, statistics: dict):
        return ThrustTable.from_results(study, results, failures, statistics)


KIND = ThrustKind()
