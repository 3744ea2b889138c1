"""The wingtip study (docs/studies.md#wingtip-study): X3 on the semi-span wing with its tip nacelle
— the mounts weakened, then at one weakened mount the rpm reduced and the blade pitch changed; per
configuration the aircraft p-k sweep over the identified airspeeds, its flutter point and the least
damping at cruise; its table, V-g / V-f charts and report."""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, replace
from pathlib import Path

from ...conventions import BLADE_MODELS, finite_or_none
from ...errors import InputError, TmflutterError
from ...inputs import arguments
from ...inputs.propeller import load_propeller
from ...inputs.pylon import PylonModel
from ...inputs.variants import Variant
from ...io.files import file_sha256
from ...io.shipped import locate
from ...units import DEG_TO_RAD
from ..definition import Configuration, Study, StudyInputs
from ..evaluate import EVALUATION_ENTRIES, Evaluation, WingtipResult, evaluate_wingtip, evaluation_key
from ..kind import Option, StudyRequest, variant_cases, with_request_settings
from ..outputs import Chart, ReportParts, fmt

# X3 rigid on the semi-span wing: the nacelle mounts weakened step by step (windmilling at the full
# rpm), then at one weakened mount the rpm reduced (windmilling) and the blade pitch held at offsets
# from the windmilling collective at 110 m/s (``collective`` trim).  Airspeeds 0.25–1.5 × cruise and
# 110 m/s itself; a fixed pitch that stalls the linear polar at the lower airspeeds is identified
# only where it does not (at least two airspeeds).
WINGTIP_NACELLE_SCALES = (1.0, 0.18, 0.15, 0.12, 0.05)
WINGTIP_RPM_FRACTIONS = (1.0, 0.9, 0.81, 0.75, 0.66, 0.5)
WINGTIP_COLLECTIVE_OFFSETS_DEG = (-4.0, 0.0, 4.0, 8.0, 12.0)
WINGTIP_WEAKENED_SCALE = 0.05
WINGTIP_COLLECTIVE_AIRSPEED_M_S = 110.0
WINGTIP_CRUISE_M_S = 77.2
WINGTIP_AIRSPEED_FACTORS = (0.25, 0.5, 0.75, 1.0, 1.25, WINGTIP_COLLECTIVE_AIRSPEED_M_S / WINGTIP_CRUISE_M_S, 1.5)
RPM_FRACTION_LIMITS = (0.0, 1.5)


@dataclass(frozen=True)
class WingtipPoint:
    """A configuration's mount and rotor: both mount springs × ``nacelle_stiffness_scale``, the rotor
    at ``rpm_fraction`` of its reference speed, trimmed as ``trim`` says or — a pitch offset [deg]
    above the windmilling collective at 110 m/s — a collective trim that ``resolve_collectives``
    finds, with the ``airspeed_factors`` at which that pitch stays within the linear polar."""

    nacelle_stiffness_scale: float
    rpm_fraction: float
    collective_offset_deg: float | None = None
    trim: tuple | None = None
    airspeed_factors: tuple | None = None

    def configuration_name(self, variant: str, blades: str) -> str:
        pitch = "" if self.collective_offset_deg is None else f"pitch{self.collective_offset_deg:+.10g}-"
        base = f"nacelle{self.nacelle_stiffness_scale:.10g}-rpm{self.rpm_fraction:.10g}-{pitch}{variant}-{blades}"
        if self.trim is not None:
            kind, target = self.trim
            base = f"{kind}{'' if target is None else f'{target:.10g}'}-{base}"
        return base


@dataclass(frozen=True)
class WingtipPlan:
    """The rotor the hub carries at the full rpm (``model.trim.rotor_properties`` items), found once
    when the study is prepared."""

    rotor: tuple


def check_wingtip_grid(scales, rpm_fractions, offsets_deg, weakened: float) -> None:
    """Refuse a wingtip grid outside what the study can run: nacelle scales in (0, 100], rpm
    fractions in (0, 1.5], finite pitch offsets."""
    for s in tuple(scales) + (weakened,):
        if not (math.isfinite(s) and 0.0 < s <= 100.0):
            raise InputError(f"nacelle stiffness scale must lie in (0, 100], got {s:g}")
    lo, hi = RPM_FRACTION_LIMITS
    for f in rpm_fractions:
        if not (math.isfinite(f) and lo < f <= hi):
            raise InputError(f"rpm fraction must lie in (0, 1.5], got {f:g}")
    if any(not math.isfinite(d) or abs(d) > 45.0 for d in offsets_deg):
        raise InputError("collective offsets must be finite and within ±45°")
    if not (scales or rpm_fractions or offsets_deg):
        raise InputError("the wingtip study needs at least one nacelle scale, rpm fraction or collective offset")


def wingtip_configurations(scales=WINGTIP_NACELLE_SCALES, rpm_fractions=WINGTIP_RPM_FRACTIONS,
                           offsets_deg=WINGTIP_COLLECTIVE_OFFSETS_DEG, weakened: float = WINGTIP_WEAKENED_SCALE,
                           blades: str = "rigid") -> tuple:
    """The nacelle scales at full rpm, then at ``weakened`` the rpm fractions (windmilling) and the
    pitch offsets (full rpm), all on one blade model; each configuration once."""
    check_wingtip_grid(scales, rpm_fractions, offsets_deg, weakened)
    if blades not in BLADE_MODELS:
        raise InputError(f"unknown blade model {blades!r}; use {' or '.join(BLADE_MODELS)}")
    wind = ("windmilling", None)
    points = [WingtipPoint(float(s), 1.0, trim=wind) for s in scales]
    points += [WingtipPoint(float(weakened), float(f), trim=wind) for f in rpm_fractions]
    points += [WingtipPoint(float(weakened), 1.0, collective_offset_deg=float(d)) for d in offsets_deg]
    return tuple(dict.fromkeys(Configuration("nominal", blades, p) for p in points))


def wingtip_inputs(propeller: str | Path | None = None, parameters: str | Path | None = None) -> StudyInputs:
    """The wingtip study's inputs: the aircraft's parameter file (default: the shipped
    wingtip_semispan.toml) and the propeller its hub carries unless another is given."""
    from ...analysis.aircraft.build import aircraft_propeller
    params = locate(parameters or "wingtip_semispan", "aircraft parameters")
    if not params.exists():
        raise InputError(f"aircraft parameter file {params} not found")
    if params.suffix.lower() != ".toml":
        raise InputError(f"the wingtip study builds its aircraft from a parameter file (.toml), not {params.name}")
    propeller_path = locate(propeller or aircraft_propeller(params), "propeller")
    if not propeller_path.exists():
        raise InputError(f"propeller file {propeller_path} not found")
    prop, settings = load_propeller(propeller_path)
    if not math.isclose(prop.reference.airspeed_m_s, WINGTIP_CRUISE_M_S, rel_tol=1e-9):
        raise InputError(f"the wingtip study flies the case's cruise ({WINGTIP_CRUISE_M_S:g} m/s) and 110 m/s; "
                         f" propeller {prop.name}'s reference point is at "
                         f"{prop.reference.airspeed_m_s:g} m/s")
    nominal = {"nominal": Variant("nominal", "none", "none", 0.0, BLADE_MODELS)}
    return StudyInputs(prop, settings, nominal, PylonModel.from_toml(None), None, file_sha256(params), params)


# The grid point, its trim and flutter point and the least damping at cruise; then the pitch offset,
# the thrust and least damping at 110 m/s, the least damping of the engine (whirl) modes at cruise
# and at 110 m/s, the critical whirl, whether V_F is only a bound (unstable from the range's lowest
# airspeed) and the range
WINGTIP_COLUMNS = ("nacelle_stiffness_scale", "rpm_fraction", "trim", "collective_deg", "V_F_m_s",
                   "flutter_frequency_hz", "critical_mode", "min_damping_ratio_at_cruise",
                   "collective_offset_deg", "thrust_N", "min_damping_ratio_at_110_m_s",
                   "engine_damping_ratio_at_cruise", "engine_damping_ratio_at_110_m_s", "critical_whirl",
                   "unstable_from_start", "V_min_m_s", "V_max_m_s")


def _trim(inputs: StudyInputs, study: Study, config: Configuration, airspeed_m_s: float, trim: tuple):
    from ...inputs.case import Case
    from ...model.trim import trim_rotor
    prop = inputs.propeller
    op = replace(prop.reference, airspeed_m_s=airspeed_m_s, trim=trim[0], trim_target=trim[1],
                 rotor_speed_rad_s=config.point.rpm_fraction * prop.reference.rotor_speed_rad_s)
    return trim_rotor(Case(prop, op, config.blades, study.aero_model, study.settings(inputs.settings, config.blades)))


def resolve_collectives(study: Study, inputs: StudyInputs) -> Study:
    """The study with each pitch offset turned into a ``collective`` trim (the windmilling
    collective at 110 m/s plus the offset) and the airspeeds at which that pitch stays within the
    linear polar (idempotent).  A pitch that stalls at 110 m/s itself is refused."""
    ref = inputs.propeller.reference.airspeed_m_s
    configs = []
    for c in study.configurations:
        point = c.point
        if point.collective_offset_deg is None or point.trim is not None:
            configs.append(c)
            continue
        V = WINGTIP_COLLECTIVE_AIRSPEED_M_S
        try:
            windmilling = _trim(inputs, study, c, V, ("windmilling", None)).collective_rad
        except TmflutterError as exc:
            raise InputError(f"collective offset {point.collective_offset_deg:+g}°: the windmilling trim at {V:g} m/s "
                             f"it is taken from: {exc}") from None
        pitch = windmilling + point.collective_offset_deg * DEG_TO_RAD
        what = (f"collective offset {point.collective_offset_deg:+g}° (blade collective {pitch / DEG_TO_RAD:.2f}°, "
                f"windmilling {windmilling / DEG_TO_RAD:.2f}° at {V:g} m/s)")
        try:
            _trim(inputs, study, c, V, ("collective", pitch))
        except TmflutterError as exc:
            raise InputError(f"{what}: {exc}") from None
        valid = []
        for f in study.airspeed_factors:
            try:
                _trim(inputs, study, c, f * ref, ("collective", pitch))
                valid.append(f)
            except TmflutterError:
                pass
        if len(valid) < 2:
            raise InputError(f"{what}: the blades stay within the linear polar at only one airspeed of the study")
        configs.append(replace(c, point=replace(point, trim=("collective", pitch), airspeed_factors=tuple(valid))))
    return replace(study, configurations=tuple(configs))


@dataclass(frozen=True)
class WingtipRow:
    """One configuration of the wingtip study and its result."""

    configuration: Configuration
    result: WingtipResult

    @property
    def group(self) -> str:
        """``nacelle`` (mount scales at full rpm, windmilling), ``rpm`` or ``collective``."""
        r = self.result
        if r.trim == "collective":
            return "collective"
        return "rpm" if r.rpm_fraction != 1.0 else "nacelle"

    def values(self) -> dict:
        r = self.result
        return {"nacelle_stiffness_scale": r.nacelle_stiffness_scale, "rpm_fraction": r.rpm_fraction,
                "trim": r.trim, "collective_deg": r.collective_deg, "V_F_m_s": finite_or_none(r.V_F_m_s),
                "flutter_frequency_hz": finite_or_none(r.flutter_frequency_hz), "critical_mode": r.critical_mode,
                "min_damping_ratio_at_cruise": finite_or_none(r.min_damping_ratio_at_cruise),
                "collective_offset_deg": r.collective_offset_deg, "thrust_N": r.thrust_N,
                "min_damping_ratio_at_110_m_s": finite_or_none(r.min_damping_ratio_at_collective_airspeed),
                "engine_damping_ratio_at_cruise": finite_or_none(r.engine_damping_at_cruise),
                "engine_damping_ratio_at_110_m_s": finite_or_none(r.engine_damping_at_collective_airspeed),
                "critical_whirl": r.critical_whirl, "unstable_from_start": r.unstable_from_start,
                "V_min_m_s": r.V_min_m_s, "V_max_m_s": r.V_max_m_s}


@dataclass(frozen=True)
class WingtipTable:
    """The wingtip study's results: a row per configuration, the failures and the run's tallies."""

    study: Study
    rows: tuple
    failures: dict
    statistics: dict

    @classmethod
    def from_results(cls, study: Study, results: dict, failures: dict, statistics: dict) -> "WingtipTable":
        rows = [WingtipRow(c, results[c]) for c in study.configurations if c in results]
        return cls(study, tuple(rows), dict(failures), dict(statistics))

    def groups(self) -> dict:
        """``nacelle`` / ``rpm`` / ``collective`` → rows; the rpm group starts with the weakened
        mount's full-rpm windmilling row (its 100 % point); the pitch rows by offset."""
        out: dict = {"nacelle": [], "rpm": [], "collective": []}
        for r in self.rows:
            out[r.group].append(r)
        scales = {r.result.nacelle_stiffness_scale for g in ("rpm", "collective") for r in out[g]}
        base = [r for r in out["nacelle"] if r.result.nacelle_stiffness_scale in scales]
        out["rpm"] = base + sorted(out["rpm"], key=lambda r: -r.result.rpm_fraction) if out["rpm"] else []
        out["collective"] = sorted(out["collective"], key=lambda r: r.result.collective_offset_deg)
        return {k: v for k, v in out.items() if v}

    # ---- the output scaffold's parts (study.outputs) ---------------------------------------
    json_name = "wingtip_study.json"

    def csv_tables(self) -> dict:
        return {"wingtip_study.csv": (WINGTIP_COLUMNS, [r.values() for r in self.rows])}

    def to_dict(self) -> dict:
        return {"study": self.study.name, "rows": [r.values() for r in self.rows], "failures": self.failures,
                "statistics": self.statistics}

    def results(self) -> dict:
        return {r.configuration.name: r.result for r in self.rows}

    def charts(self, out_dir: Path) -> list[Chart]:
        from ...present.plots import plot_wingtip_sweeps
        return [Chart(f"wingtip_vg_{group}.png", f"V-g and V-f: {GROUP_TITLES[group]}",
                      lambda rows=rows, group=group: plot_wingtip_sweeps(rows, GROUP_TITLES[group]))
                for group, rows in self.groups().items()]

    def report(self, context: dict, out_dir: Path) -> ReportParts:
        intro = (f"Aircraft p-k sweeps (V-g, V-f) over the identified airspeeds ({context.get('airspeeds', '')} m/s; "
                 f"cruise {WINGTIP_CRUISE_M_S:g} m/s): the nacelle mounts weakened at the full rpm (windmilling), "
                 f"then at the weakened mount the rpm reduced (windmilling) and the blade pitch held at offsets from "
                 f"the windmilling one at {WINGTIP_COLLECTIVE_AIRSPEED_M_S:g} m/s (`collective` trim, only at the "
                 f"airspeeds where that pitch stays within the linear polar).  V_F “≤ V” marks a mode unstable "
                 f"already at the lowest airspeed of the configuration's range.",)
        lines = ["| mounts | rpm | trim | pitch offset [deg] | collective at 110 m/s [deg] | thrust at 110 m/s [N] | "
                 "V_F [m/s] | f_F [Hz] | critical mode | whirl | least ζ at cruise | least ζ at 110 m/s | "
                 "engine modes' ζ at cruise | at 110 m/s | range [m/s] |", "|" + "---|" * 15]
        for r in self.rows:
            v = r.values()
            lines.append(f"| {100 * v['nacelle_stiffness_scale']:g} % | {100 * v['rpm_fraction']:g} % | {v['trim']} | "
                         f"{fmt(v['collective_offset_deg'], '+g')} | {fmt(v['collective_deg'], '.2f')} | "
                         f"{fmt(v['thrust_N'], '.0f')} | {'≤ ' if v['unstable_from_start'] else ''}"
                         f"{fmt(v['V_F_m_s'], '.1f')} | {fmt(v['flutter_frequency_hz'], '.2f')} | "
                         f"{v['critical_mode'] or '—'} | {v['critical_whirl'] or '—'} | "
                         f"{fmt(v['min_damping_ratio_at_cruise'], '.4f')} | {fmt(v['min_damping_ratio_at_110_m_s'], '.4f')} | "
                         f"{fmt(v['engine_damping_ratio_at_cruise'], '.4f')} | "
                         f"{fmt(v['engine_damping_ratio_at_110_m_s'], '.4f')} | "
                         f"{v['V_min_m_s']:.1f}–{v['V_max_m_s']:.1f} |")
        return ReportParts(f"Wingtip study — {context.get('propeller', '')} on {context.get('aircraft', '')}", intro,
                           tuple(lines))

    def summary_lines(self) -> list[str]:
        lines = []
        for r in self.rows:
            v = r.values()
            what = (f"pitch {v['collective_offset_deg']:+g}°" if v["trim"] == "collective" else "windmilling")
            bound = "≤ " if v["unstable_from_start"] else ""
            f = "no flutter" if v["V_F_m_s"] is None else f"V_F {bound}{v['V_F_m_s']:.1f} m/s ({v['critical_mode']})"
            lines.append(f"  mounts {100 * v['nacelle_stiffness_scale']:5g} %  rpm {100 * v['rpm_fraction']:4g} %  "
                         f"{what:13s} {f}; engine modes' least ζ at 110 m/s {fmt(v['engine_damping_ratio_at_110_m_s'], '.4f')}")
        return lines


GROUP_TITLES = {"nacelle": "mount stiffness (windmilling, full rpm)", "rpm": "rpm at the weakened mount (windmilling)",
                "collective": "blade pitch at the weakened mount (collective trim)"}


def wingtip_rotor(inputs: StudyInputs) -> dict:
    """The rotor the hub carries (mass, inertia, spin) at the full rpm."""
    from ...model.trim import rotor_properties
    return rotor_properties(inputs.propeller, inputs.settings)


def rotor_at(rotor, rpm_fraction: float) -> tuple:
    """The rotor's items at a fraction of its rpm (hashable, for the workers' model cache)."""
    rotor = dict(rotor)
    return tuple(sorted(dict(rotor, rotor_speed_rad_s=rpm_fraction * rotor["rotor_speed_rad_s"]).items()))


def wingtip_model_digest(inputs: StudyInputs, point: WingtipPoint, rotor: tuple) -> str:
    """What the configuration's aircraft is built from (part of the evaluation's cache key)."""
    payload = {"parameters": inputs.aircraft_sha256, "scale": point.nacelle_stiffness_scale,
               "rpm_fraction": point.rpm_fraction, "rotor": rotor, "offset": point.collective_offset_deg,
               "cruise": WINGTIP_CRUISE_M_S, "collective_airspeed": WINGTIP_COLLECTIVE_AIRSPEED_M_S}
    return hashlib.sha256(json.dumps(payload, sort_keys=True, default=str).encode()).hexdigest()


def wingtip_study(aero_model: str = "unsteady", **grid) -> Study:
    """The wingtip study of the grid ``grid`` (``wingtip_configurations``' keywords; default: the
    whole grid)."""
    return Study("wingtip", wingtip_configurations(**grid), aero_model, airspeed_factors=WINGTIP_AIRSPEED_FACTORS,
                 kind="wingtip")


GRID_OPTIONS = {"nacelle_scales": "scales", "rpm_fractions": "rpm_fractions", "collective_offsets": "offsets_deg",
                "weakened_scale": "weakened", "blades": "blades"}


class WingtipKind:
    """X3 on the semi-span wing: the mounts weakened, the rpm and the blade pitch as mitigation."""

    name = "wingtip"
    summary = "X3 on the semi-span wing, mounts weakened, rpm and blade pitch as mitigation"
    options = (
        Option("--nacelle-scales", "mount stiffness scales at the full rpm (default 1,0.18,0.15,0.12,0.05)",
               arguments.number_list(lambda v: math.isfinite(v) and 0.0 < v <= 100.0,
                                     "a nacelle stiffness scale must lie in (0, 100]"), "S,S,..."),
        Option("--rpm-fractions", "rpm fractions at the weakened mount, windmilling (default 1,0.9,0.81,0.75,0.66,0.5)",
               arguments.number_list(lambda v: math.isfinite(v) and 0.0 < v <= 1.5,
                                     "an rpm fraction must lie in (0, 1.5]"), "F,F,..."),
        Option("--collective-offsets", "blade pitch above the windmilling one at 110 m/s, held (collective trim), "
               "at the weakened mount (default -4,0,4,8,12)",
               arguments.number_list(lambda v: math.isfinite(v) and abs(v) <= 45.0,
                                     "a collective offset must lie within ±45°"), "DEG,..."),
        Option("--weakened-scale", "the weakened mount of the rpm and pitch rows (default 0.05)",
               arguments.nacelle_scale, "S"),
        Option("--blades", "the blade model of every row (default rigid)", choices=BLADE_MODELS),
    )

    def make(self, request: StudyRequest) -> tuple[Study, StudyInputs]:
        request.refuse("wingtip", {"variants": "its propeller has the nominal blade only",
                                   "pylon_model": "it has no pylon (its aircraft is built from --aircraft-model, a "
                                                  "parameter file)"})
        inputs = wingtip_inputs(request.propeller, request.aircraft_model)
        grid = {key: request.options[name] for name, key in GRID_OPTIONS.items()
                if request.options.get(name) is not None}
        return with_request_settings(wingtip_study(request.aero_model, **grid), request, own_trim=True), inputs

    def prepare(self, study: Study, inputs: StudyInputs) -> Study:
        """Each pitch offset a collective trim, and the rotor the hub carries."""
        if inputs.aircraft_parameters is None:
            raise InputError("the wingtip study builds its aircraft from a parameter file (study.kinds.wingtip."
                             "wingtip_inputs)")
        for config in study.configurations:  # an rpm the identification cannot take: refused before any work
            try:
                study.operating_points(inputs.propeller, rpm_fraction=config.point.rpm_fraction)
            except InputError as exc:
                raise InputError(f"rpm fraction {config.point.rpm_fraction:g}: {exc}") from None
        study = resolve_collectives(study, inputs)
        if study.plan is None:
            study = replace(study, plan=WingtipPlan(tuple(sorted(wingtip_rotor(inputs).items()))))
        return study

    def cases(self, study: Study, propeller, settings, config: Configuration) -> list:
        point = config.point
        if point.collective_offset_deg is not None and point.trim is None:
            raise InputError(f"{config.name}: a pitch offset becomes a collective trim when the study is prepared")
        return variant_cases(study, propeller, settings, config, trim=point.trim, rpm_fraction=point.rpm_fraction,
                             airspeed_factors=point.airspeed_factors)

    def evaluation(self, study: Study, inputs: StudyInputs, config: Configuration, tm) -> Evaluation:
        point = config.point
        rotor = rotor_at(study.plan.rotor, point.rpm_fraction)
        key = evaluation_key(tm.inputs_sha256, inputs.pylon, wingtip_model_digest(inputs, point, rotor), 0,
                             study.speed_step_m_s)
        args = (tm, str(inputs.aircraft_parameters), inputs.aircraft_sha256, point.nacelle_stiffness_scale,
                point.rpm_fraction, rotor, point.collective_offset_deg, WINGTIP_CRUISE_M_S,
                WINGTIP_COLLECTIVE_AIRSPEED_M_S, study.speed_step_m_s)
        return Evaluation(key, evaluate_wingtip, args, WingtipResult, EVALUATION_ENTRIES)

    def table(self, study: Study, inputs: StudyInputs, results: dict, failures: dict, statistics: dict):
        return WingtipTable.from_results(study, results, failures, statistics)


KIND = WingtipKind()
