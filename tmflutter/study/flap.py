"""The flap study (issue 13): the simplified pylon's vertex ω_stab for G5's blades on articulated
and gimballed hubs, over the flap frequency ratio ν_β and damping ratio ζ_β, and precone and δ3
one at a time; its hubs, its table (CSV), charts and report.

A hub of the study is given by its dynamic parameters (``HubSetting``); ``apply_hub`` turns them
into the propeller's [hub] fields with MuJoCo's model of the same rotor: K_β = I_β (ν_β² Ω² − ω_β,0²)
with I_β the flap hinge's inertia (``model.flap.flap_properties``) and ω_β,0 the model's own flap
frequency without a spring (``model.flap.flap_modes``; ω_β² is linear in K_β with slope 1/I_β, so
the model's ν_β is the one asked for — SPEC §9's line-mass formula puts it 0.2 % lower, leaving out
the sections' chordwise inertia), C_β = 2 ζ_β I_β ν_β Ω.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, replace
from io import StringIO
from pathlib import Path

from ..conventions import finite_or_none
from ..errors import InputError
from ..inputs.propeller import Propeller
from ..inputs.settings import IdentificationSettings
from ..io.files import save_figure, write_text
from ..model.flap import flap_modes, flap_properties
from ..units import DEG_TO_RAD, HZ_TO_RAD_S
from ..present.plots import plot_flap_grid, plot_flap_one_at_a_time
from .definition import FLAP_DEFAULT, Configuration, HubSetting, Study
from .evaluate import ConfigurationResult

FLAP_COLUMNS = ("hub", "hinge_radius_m", "flap_frequency_ratio", "flap_damping_ratio", "precone_deg", "delta3_deg",
                "omega_stab_rad_s", "f_stab_hz", "critical_whirl")


def table_dict(table) -> dict:
    """The JSON form of a flap or thrust table: its rows' values, failures and tallies."""
    return {"study": table.study.name, "rows": [r.values() for r in table.rows], "failures": table.failures,
            "statistics": table.statistics}


def run_tally(count: str, st: dict) -> str:
    """The report line of a study run: ``count`` (e.g. "12 hubs"), identifications, wall time."""
    return (f"{count}; {st.get('identifications_computed', 0)} identifications computed, "
            f"{st.get('identifications_reused', 0)} reused; wall time {st.get('wall_s', math.nan):.1f} s "
            f"({st.get('workers', '')}).{fallback_note(st)}")


def fallback_note(st: dict) -> str:
    """The report's word on operating points the fast method handed to the full one (empty if none)."""
    fallen = st.get("fast_fallbacks") or {}
    if not fallen:
        return ""
    return (f" {len(fallen)} configurations identified in part by the full method (a response tail of the fast "
            "one did not fit decaying modes): " + "; ".join(f"{k}: {v}" for k, v in sorted(fallen.items())) + ".")


def rows_csv(columns: tuple, rows) -> str:
    """CSV text of table rows (each with ``values()``): numbers to 10 digits, None as empty."""
    buf = StringIO()
    w = csv.DictWriter(buf, fieldnames=columns, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if v is None else (f"{v:.10g}" if isinstance(v, float) else v)) for k, v in r.values().items()})
    return buf.getvalue()


def lowest_frequency_ratio(prop: Propeller, setting: HubSetting, settings: IdentificationSettings) -> float:
    """ν_β of the hub without a spring at the propeller's reference rotor speed, in vacuum, from
    MuJoCo's linearized model."""
    base = _geometry(prop, setting)
    return flap_modes(base, settings, prop.reference.rotor_speed_rad_s, _collective(prop)).frequency_ratio


def _collective(prop: Propeller) -> float:
    # the flap inertia turns a little with the sections' chordwise spread: take it at the collective
    # that puts the 75 % section at zero angle of attack (G5's windmilling trim, 30°)
    op = prop.reference
    r = 0.75 * prop.radius_m
    return math.atan2(op.airspeed_m_s, op.rotor_speed_rad_s * r) - float(prop.blade.twist(r))


def _geometry(prop: Propeller, setting: HubSetting) -> Propeller:
    hub = replace(prop.hub, type=setting.type,
                  hinge_radius_m=setting.hinge_radius_m if setting.type == "articulated" else None,
                  flap_spring_N_m_per_rad=0.0, flap_damping_N_m_s_per_rad=0.0,
                  precone_rad=setting.precone_deg * DEG_TO_RAD, delta3_rad=setting.delta3_deg * DEG_TO_RAD)
    return replace(prop, hub=hub)


def apply_hub(prop: Propeller, setting: HubSetting, settings: IdentificationSettings) -> Propeller:
    """The propeller on the study's hub, its variant named after the hub; a ν_β below the hub's
    lowest is refused."""
    base = _geometry(prop, setting)
    inertia = flap_properties(base, settings, _collective(prop)).inertia_kg_m2
    Omega = prop.reference.rotor_speed_rad_s
    lowest = lowest_frequency_ratio(prop, setting, settings)
    nu = lowest if setting.frequency_ratio is None else setting.frequency_ratio
    if nu < lowest - 1e-9:
        raise InputError(f"hub {setting.name}: a flap frequency ratio of {nu:g} is below the rotor's lowest without "
                         f"a spring ({lowest:.4g})")
    spring = max(inertia * (nu * nu - lowest * lowest) * Omega * Omega, 0.0)
    damper = 2.0 * setting.damping_ratio * inertia * nu * Omega
    hub = replace(base.hub, flap_spring_N_m_per_rad=spring, flap_damping_N_m_s_per_rad=damper)
    return replace(base, hub=hub, variant=setting.name)


def reachable(configurations: tuple, prop: Propeller, settings: IdentificationSettings) -> tuple:
    """The flap study's configurations without the ν_β below each hub's lowest (SPEC §9: "where
    reachable"); the lowest itself stays as ν_β = None."""
    lowest: dict = {}
    out = []
    for c in configurations:
        h = c.hub
        if h is None or h.frequency_ratio is None:
            out.append(c)
            continue
        key = replace(h, frequency_ratio=None, damping_ratio=0.0)
        if key not in lowest:
            lowest[key] = lowest_frequency_ratio(prop, key, settings)
        if h.frequency_ratio > lowest[key] + 1e-6:
            out.append(c)
    return tuple(out)


@dataclass(frozen=True)
class FlapRow:
    """One hub of the flap study and its pylon vertex."""

    hub: HubSetting
    frequency_ratio: float
    result: ConfigurationResult

    def values(self) -> dict:
        h, r = self.hub, self.result
        omega = r.omega_stab_rad_s
        return {"hub": h.type, "hinge_radius_m": h.hinge_radius_m, "flap_frequency_ratio": self.frequency_ratio,
                "flap_damping_ratio": h.damping_ratio, "precone_deg": h.precone_deg, "delta3_deg": h.delta3_deg,
                "omega_stab_rad_s": finite_or_none(omega),
                "f_stab_hz": finite_or_none(omega / HZ_TO_RAD_S), "critical_whirl": r.critical_whirl}


@dataclass(frozen=True)
class FlapTable:
    """The flap study's results: a row per hub, the failures and the run's tallies."""

    study: Study
    rows: tuple
    failures: dict
    statistics: dict

    @classmethod
    def from_results(cls, study: Study, results: dict, failures: dict, statistics: dict, prop: Propeller,
                     settings: IdentificationSettings) -> "FlapTable":
        rows = []
        lowest: dict = {}
        for config in study.configurations:
            if config not in results:
                continue
            h = config.hub
            nu = h.frequency_ratio
            if nu is None:
                key = replace(h, damping_ratio=0.0)
                if key not in lowest:
                    lowest[key] = lowest_frequency_ratio(prop, key, settings)
                nu = lowest[key]
            rows.append(FlapRow(h, nu, results[config]))
        rows.sort(key=lambda r: (r.hub.type, r.hub.hinge_radius_m, r.hub.precone_deg, r.hub.delta3_deg,
                                 r.hub.damping_ratio, r.frequency_ratio))
        return cls(study, tuple(rows), dict(failures), dict(statistics))

    def csv_text(self) -> str:
        return rows_csv(FLAP_COLUMNS, self.rows)

    def grid(self, hub_type: str, hinge_radius_m: float) -> dict:
        """The ν_β × ζ_β grid of one hub (no precone, no δ3): ζ_β → list of rows in ν_β order."""
        out: dict = {}
        for r in self.rows:
            h = r.hub
            if (h.type, h.hinge_radius_m, h.precone_deg, h.delta3_deg) == (hub_type, hinge_radius_m, 0.0, 0.0):
                out.setdefault(h.damping_ratio, []).append(r)
        return out

    def to_dict(self) -> dict:
        return table_dict(self)


def flap_report(table: FlapTable, context: dict, charts: dict) -> str:
    st = table.statistics
    lines = [f"# Flap study — {context.get('propeller', '')}", "",
             f"Pylon model of SPEC §6.1 at the reference point ({context.get('airspeeds', '')} m/s), rigid blades, "
             f"{table.study.aero_model} aerodynamics, "
             f"{'windmilling' if table.study.trim is None else ':'.join(str(x) for x in table.study.trim)} trim.  Created {context.get('created_utc', '')}.", "",
             run_tally(f"{len(table.rows)} hubs", st), ""]
    for name, path in charts.items():
        lines += [f"![{name}]({path.name})", ""]
    if context.get("maps"):
        lines += ["Stability maps of a few hubs:", ""] + [f"![{p.stem}]({p.name})" for p in context["maps"]] + [""]
    lines += ["| hub | e [m] | ν_β | ζ_β | precone [deg] | δ3 [deg] | ω_stab [rad/s] | whirl |", "|" + "---|" * 8]
    for r in table.rows:
        v = r.values()
        w = "—" if v["omega_stab_rad_s"] is None else f"{v['omega_stab_rad_s']:.3f}"
        lines.append(f"| {v['hub']} | {v['hinge_radius_m']:g} | {v['flap_frequency_ratio']:.4g} | "
                     f"{v['flap_damping_ratio']:g} | {v['precone_deg']:g} | {v['delta3_deg']:g} | {w} | "
                     f"{v['critical_whirl'] or '—'} |")
    if table.failures:
        lines += ["", "## No result", ""] + [f"- {k}: {v}" for k, v in table.failures.items()]
    return "\n".join(lines) + "\n"


FLAP_PANELS = (("articulated, e = 0 m", "articulated", 0.0), ("articulated, e = 0.12 m", "articulated", 0.12),
               ("gimbal", "gimbal", 0.0))
MAP_CASES = (HubSetting("articulated", 0.0, None, 0.0), HubSetting("articulated", 0.12, 1.1, 0.0),
             HubSetting("articulated", 0.12, 1.5, 0.0), HubSetting("gimbal", 0.0, 1.1, 0.0))


def write_flap_outputs(table: FlapTable, out_dir: str | Path, context: dict, maps: dict) -> list[Path]:
    """``flap_study.csv``, the charts, the stability maps ``maps`` (name → StabilityMap) and
    ``report.md`` in ``out_dir``."""
    out = Path(out_dir)
    csv_path = out / "flap_study.csv"
    write_text(csv_path, table.csv_text())
    charts = {"ω_stab against ν_β": out / "flap_nu.png", "precone and δ3": out / "flap_precone_delta3.png"}
    save_figure(plot_flap_grid(table, FLAP_PANELS), charts["ω_stab against ν_β"])
    save_figure(plot_flap_one_at_a_time(table, FLAP_DEFAULT), charts["precone and δ3"])
    map_paths = []
    for name, smap in maps.items():
        path = out / f"map_{name}.png"
        save_figure(smap.plot().figure, path)
        map_paths.append(path)
    report_path = out / "report.md"
    write_text(report_path, flap_report(table, dict(context, maps=map_paths), charts))
    return [csv_path, *charts.values(), *map_paths, report_path]


def configuration_of(study: Study, setting: HubSetting) -> Configuration:
    for c in study.configurations:
        if c.hub == setting:
            return c
    raise InputError(f"the flap study has no hub {setting.name}")
