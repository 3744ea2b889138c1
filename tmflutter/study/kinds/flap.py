"""The flap study (docs/studies.md#flap-study): the simplified pylon's vertex ω_stab for G5's
blades on articulated and gimballed hubs, over the flap frequency ratio ν_β and damping ratio ζ_β,
and precone and δ3 one at a time; its hubs, its table, charts and report.

A hub of the study is given by its dynamic parameters (``HubSetting``); ``apply_hub`` turns them
into the propeller's [hub] fields with MuJoCo's model of the same rotor: K_β = I_β (ν_β² Ω² − ω_β,0²)
with I_β the flap hinge's inertia (``model.flap.flap_properties``) and ω_β,0 the model's own flap
frequency without a spring (``model.flap.flap_modes``; ω_β² is linear in K_β with slope 1/I_β, so
the model's ν_β is the one asked for — the line-mass formula of docs/hubs.md puts it 0.2 % lower,
leaving out the sections' chordwise inertia), C_β = 2 ζ_β I_β ν_β Ω.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

from ...conventions import finite_or_none
from ...errors import InputError
from ...inputs.propeller import Propeller
from ...inputs.settings import IdentificationSettings
from ...units import DEG_TO_RAD, HZ_TO_RAD_S
from ..definition import Configuration, Study, StudyInputs
from ..evaluate import ConfigurationResult, standard_evaluation
from ..kind import StudyRequest, variant_cases, with_request_settings
from ..outputs import Chart, ReportParts, fmt


@dataclass(frozen=True)
class HubSetting:
    """A flapping hub of the flap study (docs/hubs.md#hub-types), by its dynamic parameters.

    Parameters
    ----------
    type : {"articulated", "gimbal"}
    hinge_radius_m : float
        e (0 for a gimbal) [m].
    frequency_ratio : float or None
        ν_β at the reference rotor speed [-]; None: the lowest, without a spring.
    damping_ratio : float
        ζ_β [-].
    precone_deg, delta3_deg : float
    """

    type: str
    hinge_radius_m: float
    frequency_ratio: float | None
    damping_ratio: float
    precone_deg: float = 0.0
    delta3_deg: float = 0.0

    def configuration_name(self, variant: str, blades: str) -> str:
        return f"{self.name}-{blades}"

    @property
    def name(self) -> str:
        nu = "min" if self.frequency_ratio is None else f"{self.frequency_ratio:.4g}"
        e = f"-e{self.hinge_radius_m:g}" if self.type == "articulated" else ""
        return f"{self.type}{e}-nu{nu}-z{self.damping_ratio:g}-pc{self.precone_deg:g}-d{self.delta3_deg:g}"


# ν_β from the lowest without a spring to 1.5, finely near the lower end;
# the flap damping ratios; precone and δ3 one at a time about the default articulated rotor
# (propeller_models/g5_articulated.toml).
FLAP_FREQUENCY_RATIOS = (1.0, 1.025, 1.05, 1.075, 1.1, 1.15, 1.2, 1.3, 1.4, 1.5)
FLAP_DAMPING_RATIOS = (0.0, 0.02, 0.05, 0.1, 0.2)
FLAP_PRECONES_DEG = (-5.0, 0.0, 5.0, 10.0)
FLAP_DELTA3_DEG = (0.0, 15.0, 30.0, 45.0)
FLAP_HUBS = (("articulated", 0.0), ("articulated", 0.12), ("gimbal", 0.0))
FLAP_DEFAULT = HubSetting("articulated", 0.12, 1.1, 0.0)


def flap_configurations() -> tuple:
    """The flap study's hubs (rigid blades): the ν_β × ζ_β grid of each hub (ν_β = None is the
    lowest; the ratios below it are dropped when the study runs), then precone and δ3 one at a
    time about the default articulated rotor."""
    hubs = [HubSetting(t, e, nu, z) for t, e in FLAP_HUBS for nu in (None,) + FLAP_FREQUENCY_RATIOS
            for z in FLAP_DAMPING_RATIOS]
    hubs += [replace(FLAP_DEFAULT, precone_deg=p) for p in FLAP_PRECONES_DEG if p != 0.0]
    hubs += [replace(FLAP_DEFAULT, delta3_deg=d) for d in FLAP_DELTA3_DEG if d != 0.0]
    return tuple(Configuration("nominal", "rigid", h) for h in hubs)


def lowest_frequency_ratio(prop: Propeller, setting: HubSetting, settings: IdentificationSettings) -> float:
    """ν_β of the hub without a spring at the propeller's reference rotor speed, in vacuum, from
    MuJoCo's linearized model."""
    from ...model.flap import flap_modes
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
    from ...model.flap import flap_properties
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
    """The flap study's configurations without the ν_β below each hub's lowest (where reachable);
    the lowest itself stays as ν_β = None."""
    lowest: dict = {}
    out = []
    for c in configurations:
        h = c.point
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


FLAP_COLUMNS = ("hub", "hinge_radius_m", "flap_frequency_ratio", "flap_damping_ratio", "precone_deg", "delta3_deg",
                "omega_stab_rad_s", "f_stab_hz", "critical_whirl")
FLAP_PANELS = (("articulated, e = 0 m", "articulated", 0.0), ("articulated, e = 0.12 m", "articulated", 0.12),
               ("gimbal", "gimbal", 0.0))
# the hubs whose stability maps the report shows
MAP_CASES = (HubSetting("articulated", 0.0, None, 0.0), HubSetting("articulated", 0.12, 1.1, 0.0),
             HubSetting("articulated", 0.12, 1.5, 0.0), HubSetting("gimbal", 0.0, 1.1, 0.0))


@dataclass(frozen=True)
class FlapTable:
    """The flap study's results: a row per hub, the failures, the run's tallies and the pylon model
    (for the maps of the report)."""

    study: Study
    rows: tuple
    failures: dict
    statistics: dict
    pylon: object = None

    @classmethod
    def from_results(cls, study: Study, results: dict, failures: dict, statistics: dict, prop: Propeller,
                     settings: IdentificationSettings, pylon=None) -> "FlapTable":
        rows = []
        lowest: dict = {}
        for config in study.configurations:
            if config not in results:
                continue
            h = config.point
            nu = h.frequency_ratio
            if nu is None:
                key = replace(h, damping_ratio=0.0)
                if key not in lowest:
                    lowest[key] = lowest_frequency_ratio(prop, key, settings)
                nu = lowest[key]
            rows.append(FlapRow(h, nu, results[config]))
        rows.sort(key=lambda r: (r.hub.type, r.hub.hinge_radius_m, r.hub.precone_deg, r.hub.delta3_deg,
                                 r.hub.damping_ratio, r.frequency_ratio))
        return cls(study, tuple(rows), dict(failures), dict(statistics), pylon)

    def grid(self, hub_type: str, hinge_radius_m: float) -> dict:
        """The ν_β × ζ_β grid of one hub (no precone, no δ3): ζ_β → list of rows in ν_β order."""
        out: dict = {}
        for r in self.rows:
            h = r.hub
            if (h.type, h.hinge_radius_m, h.precone_deg, h.delta3_deg) == (hub_type, hinge_radius_m, 0.0, 0.0):
                out.setdefault(h.damping_ratio, []).append(r)
        return out

    # ---- the output scaffold's parts (study.outputs) ---------------------------------------
    json_name = "flap_study.json"

    def csv_tables(self) -> dict:
        return {"flap_study.csv": (FLAP_COLUMNS, [r.values() for r in self.rows])}

    def to_dict(self) -> dict:
        return {"study": self.study.name, "rows": [r.values() for r in self.rows], "failures": self.failures,
                "statistics": self.statistics}

    def results(self) -> dict:
        return {r.hub.configuration_name("nominal", r.result.blades): r.result for r in self.rows}

    def charts(self, out_dir: Path) -> list[Chart]:
        from ...present.plots import plot_flap_grid, plot_flap_one_at_a_time
        charts = [Chart("flap_nu.png", "ω_stab against ν_β", lambda: plot_flap_grid(self, FLAP_PANELS)),
                  Chart("flap_precone_delta3.png", "precone and δ3",
                        lambda: plot_flap_one_at_a_time(self, FLAP_DEFAULT))]
        done = {r.hub: r for r in self.rows}
        for setting in MAP_CASES:
            if setting in done and self.pylon is not None:
                path = Path(out_dir) / "transfer_matrices" / f"{setting.configuration_name('nominal', 'rigid')}.h5"
                charts.append(Chart(f"map_{setting.name}.png", f"stability map of {setting.name}",
                                    lambda path=path: _stability_map(path, self.pylon).plot().figure))
        return charts

    def report(self, context: dict, out_dir: Path) -> ReportParts:
        trim = "windmilling" if self.study.trim is None else ":".join(str(x) for x in self.study.trim)
        intro = (f"Pylon model (docs/theory.md#the-simplified-pylon-model) at the reference point "
                 f"({context.get('airspeeds', '')} m/s), rigid blades, {self.study.aero_model} aerodynamics, "
                 f"{trim} trim; {len(self.rows)} hubs.",)
        lines = ["| hub | e [m] | ν_β | ζ_β | precone [deg] | δ3 [deg] | ω_stab [rad/s] | whirl |", "|" + "---|" * 8]
        for r in self.rows:
            v = r.values()
            lines.append(f"| {v['hub']} | {v['hinge_radius_m']:g} | {v['flap_frequency_ratio']:.4g} | "
                         f"{v['flap_damping_ratio']:g} | {v['precone_deg']:g} | {v['delta3_deg']:g} | "
                         f"{fmt(v['omega_stab_rad_s'], '.3f')} | {v['critical_whirl'] or '—'} |")
        return ReportParts(f"Flap study — {context.get('propeller', '')}", intro, tuple(lines))

    def summary_lines(self) -> list[str]:
        return [f"  {r.hub.name:36s} ν_β {r.frequency_ratio:6.4f}  ω_stab {fmt(r.result.omega_stab_rad_s, '8.3f')} "
                f"rad/s ({r.result.critical_whirl or '—'})" for r in self.rows]


def _stability_map(path: Path, pylon):
    from ...analysis.pylon import stability_map
    from ...io.hdf5 import read_transfer_matrix
    return stability_map(read_transfer_matrix(path), pylon)


def flap_study(aero_model: str = "unsteady", hubs=None) -> Study:
    """The flap study of ``hubs`` (HubSetting; default: the whole grid, ``flap_configurations``),
    rigid blades at the reference point, the pylon only, its map's diagonal scanned to 40 Hz."""
    configs = flap_configurations() if hubs is None else tuple(Configuration("nominal", "rigid", h) for h in hubs)
    return Study("flap", configs, aero_model, airspeed_factors=(1.0,), aircraft=False, kind="flap", map_f_max_hz=40.0)


class FlapKind:
    """G5's blades on articulated and gimballed hubs: the pylon's ω_stab over the flap parameters."""

    name = "flap"
    summary = "G5 on flapping hubs, pylon only"
    options = ()

    def make(self, request: StudyRequest) -> tuple[Study, StudyInputs]:
        inputs = StudyInputs.from_files(request.propeller, request.variants, request.pylon_model,
                                        request.aircraft_model)
        return with_request_settings(flap_study(request.aero_model), request), inputs

    def prepare(self, study: Study, inputs: StudyInputs) -> Study:
        """Without the ν_β below a hub's lowest."""
        return replace(study, configurations=reachable(study.configurations, inputs.propeller, inputs.settings))

    def cases(self, study: Study, propeller, settings, config: Configuration) -> list:
        return variant_cases(study, apply_hub(propeller, config.point, settings), settings, config)

    def evaluation(self, study: Study, inputs: StudyInputs, config: Configuration, tm):
        return standard_evaluation(study, inputs, tm)

    def table(self, study: Study, inputs: StudyInputs, results: dict, failures: dict, statistics: dict):
        return FlapTable.from_results(study, results, failures, statistics, inputs.propeller, inputs.settings,
                                      inputs.pylon)


KIND = FlapKind()
