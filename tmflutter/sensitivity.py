"""The sensitivity study (SPEC §5–6): every blade-parameter variant, rigid and elastic, identified at
the airspeeds of the aircraft analysis; Δω_stab on the simplified pylon model, ΔV_F of the generic
twin turboprop and the relative change of each propeller derivative against the nominal blade of
the same blade model.

Work is split into one identification per (configuration, operating point) and one evaluation
(derivatives, pylon vertex, aircraft p-k sweep) per configuration.  Each result is cached under a
digest of everything it depends on, so an interrupted study restarts where it stopped, and the same
tasks run serially, on a local process pool or on a Dask cluster with identical results.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import asdict, dataclass, field, replace
from functools import lru_cache
from pathlib import Path

import numpy as np

from . import __version__
from .derivatives import PITCH_DERIVATIVES
from .errors import InputError, TmflutterError
from .flutter import finite_or_none
from .identify import Progress, TransferMatrix, identify, inputs_digest
from .pylon import relative_change
from .propeller import BLADE_MODELS, IdentificationSettings, OperatingPoint, Propeller, Variant, find_variant

AIRSPEED_FACTORS = (0.25, 0.5, 0.75, 1.0, 1.2)
# The derivatives drawn in derivatives.png, in the order of the issue.
CHART_DERIVATIVES = ("Cm_q", "Cy_theta", "Cz_theta", "Cm_theta", "Cn_theta", "Cz_q")
# The quick study: one aerodynamic pair (rigid and elastic) and the sweep, at coarse settings.
QUICK_CONFIGURATIONS = (("nominal", "rigid"), ("CMa_const_plus", "rigid"), ("CMa_const_minus", "rigid"),
                        ("sweep_plus", "rigid"), ("nominal", "elastic"), ("CMa_const_plus", "elastic"),
                        ("CMa_const_minus", "elastic"))
# Rigid blades: everything has decayed after 0.5 s (H identical to rounding against 1 s). Elastic
# blades keep the file's 1 s: the in-plane mode (ζ ≈ 2 %, τ ≈ 0.065 s) leaves 4 % of H below 5 Hz
# at 0.5 s, 0.08 % at 0.75 s, 2e-5 at 1 s.
QUICK_SETTINGS = {"rigid": {"record_s": 0.5, "df_hz": 0.5}}
# Antisymmetry check of a ± pair: flagged when |Δ+ + Δ−| exceeds this share of the larger |Δ|
# and the larger |Δ| exceeds the quantity's noise floor.
ANTISYMMETRY_LIMIT = 0.3
NOISE_FLOOR = {"d_omega_stab": 2e-3, "dV_F_m_s": 0.5, "derivative": 5e-3}
# A nominal derivative below this share of the largest of the eight is zero to rounding (the rigid
# blade's quasi-steady Cyθ and Cmθ, ~1e-10): its relative change is not a number.
DERIVATIVE_FLOOR = 1e-6


# The modules whose code an identification's / an evaluation's result depends on: their source
# is part of the cache keys, so a changed formula is never answered from a stale cache.
IDENTIFICATION_MODULES = ("aero", "beam", "derivatives", "identify", "kernels", "mjmodel", "propeller", "simulate",
                          "trim", "units")
EVALUATION_MODULES = IDENTIFICATION_MODULES + ("aircraft", "dlm", "fem", "flutter", "pylon", "sensitivity", "store")


@lru_cache(maxsize=4)
def code_fingerprint(modules: tuple[str, ...]) -> str:
    """SHA-256 of the source of the package modules ``modules`` (and the software version)."""
    h = hashlib.sha256(__version__.encode())
    here = Path(__file__).resolve().parent
    for name in sorted(modules):
        h.update(name.encode())
        h.update((here / f"{name}.py").read_bytes())
    return h.hexdigest()


def _digest(*parts: str) -> str:
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()


@dataclass(frozen=True)
class Configuration:
    """One propeller configuration of the study: a variant on a blade model."""

    variant: str
    blades: str

    @property
    def name(self) -> str:
        return f"{self.variant}-{self.blades}"


@dataclass(frozen=True)
class Study:
    """What a sensitivity study computes.

    Parameters
    ----------
    name : str
        ``paper``, ``quick`` or a user's name.
    configurations : tuple of Configuration
        Each must include ``nominal`` of its blade model (the reference of the Δs).
    aero_model : {"quasi-steady", "unsteady"}
    airspeed_factors : tuple of float
        Operating points as multiples of the reference airspeed [-]; the pylon model and the
        derivatives use the factor ``reference_factor``, the aircraft the whole range.
    reference_factor : float
    settings_overrides : dict of str to dict
        Identification settings replaced per blade model (``quick``: coarse for rigid blades).
    speed_step_m_s : float
        Airspeed step of the aircraft p-k sweep [m/s].
    """

    name: str
    configurations: tuple
    aero_model: str = "unsteady"
    airspeed_factors: tuple = AIRSPEED_FACTORS
    reference_factor: float = 1.0
    settings_overrides: dict = field(default_factory=dict)
    speed_step_m_s: float = 1.0

    def __post_init__(self):
        if not self.configurations:
            raise InputError(f"study {self.name} has no configuration")
        if any(b not in BLADE_MODELS for b in self.settings_overrides):
            raise InputError(f"study {self.name}: settings overrides are keyed by blade model (rigid, elastic)")
        if self.reference_factor not in self.airspeed_factors:
            raise InputError(f"study {self.name}: the reference airspeed factor {self.reference_factor:g} is not "
                             "one of the airspeed factors")
        if any(not (f > 0.0 and math.isfinite(f)) for f in self.airspeed_factors) or \
                len(set(self.airspeed_factors)) != len(self.airspeed_factors):
            raise InputError(f"study {self.name}: airspeed factors must be distinct positive numbers")
        for blades in {c.blades for c in self.configurations}:
            if Configuration("nominal", blades) not in self.configurations:
                raise InputError(f"study {self.name}: {blades} configurations need the nominal {blades} blade "
                                 "as their reference")

    @classmethod
    def named(cls, name: str, variants: dict[str, Variant], aero_model: str = "unsteady") -> "Study":
        """``paper``: every variant of the file on every blade model it is defined for (SPEC §5);
        ``quick``: a few variants at coarse settings, for CI and a first look."""
        if name == "paper":
            configs = tuple(Configuration(v.name, b) for b in BLADE_MODELS for v in variants.values() if b in v.blades)
            return cls("paper", configs, aero_model)
        if name == "quick":
            missing = [v for v, _ in QUICK_CONFIGURATIONS if v not in variants]
            if missing:
                raise InputError(f"the quick study needs the variants {', '.join(sorted(set(missing)))}, "
                                 "which the variants file does not define")
            return cls("quick", tuple(Configuration(v, b) for v, b in QUICK_CONFIGURATIONS), aero_model,
                       settings_overrides={b: dict(v) for b, v in QUICK_SETTINGS.items()})
        raise InputError(f"unknown study {name!r}; use 'paper' or 'quick'")

    def settings(self, base: IdentificationSettings, blades: str) -> IdentificationSettings:
        """The identification settings of the ``blades`` configurations."""
        overrides = self.settings_overrides.get(blades)
        return replace(base, **overrides) if overrides else base

    def operating_points(self, prop: Propeller) -> list[OperatingPoint]:
        ref = prop.reference
        return [replace(ref, airspeed_m_s=f * ref.airspeed_m_s) for f in self.airspeed_factors]

    @property
    def reference_index(self) -> int:
        return self.airspeed_factors.index(self.reference_factor)


@dataclass(frozen=True)
class IdentificationTask:
    """One identification: a configuration at one operating point."""

    configuration: Configuration
    prop: Propeller
    op: OperatingPoint
    aero_model: str
    settings: IdentificationSettings

    @property
    def inputs_sha256(self) -> str:
        """What the transfer-matrix file records as its inputs."""
        return inputs_digest(self.prop, [self.op], self.configuration.blades, self.aero_model, self.settings)

    @property
    def key(self) -> str:
        """Cache key: the inputs and the code that turns them into H."""
        return _digest(self.inputs_sha256, code_fingerprint(IDENTIFICATION_MODULES))

    @property
    def cost(self) -> float:
        """Rough relative run time, for scheduling the long ones first."""
        return 10.0 if self.configuration.blades == "elastic" else 1.0


def run_identification(task: IdentificationTask) -> tuple[TransferMatrix, float, str]:
    """The worker's job: trim and identify one operating point (no inner parallelism); returns
    the transfer matrix, the time it took [s] and the fingerprint of the worker's code (a cluster
    may run another version than the one that computed the cache key)."""
    t0 = time.perf_counter()
    tm = identify(task.prop, [task.op], task.configuration.blades, task.aero_model, task.settings, jobs=1)
    return tm, time.perf_counter() - t0, code_fingerprint(IDENTIFICATION_MODULES)


@dataclass(frozen=True)
class ConfigurationResult:
    """What the study keeps of one configuration.

    Parameters
    ----------
    variant, blades : str
    omega_stab_rad_s : float
        Vertex of the pylon model's stability map [rad/s] (NaN: stable on the whole diagonal).
    critical_whirl : str or None
        Whirl direction of the critical pylon mode.
    V_F_m_s, flutter_frequency_hz : float
        Flutter speed [m/s] and frequency [Hz] of the aircraft (NaN: none in the identified range).
    V_max_m_s : float
        Highest airspeed of the aircraft sweep [m/s]: without flutter, V_F lies above it.
    flutter_mode : str or None
        Label of the aircraft mode that goes unstable.
    derivatives : dict of str to float
        The eight pitch derivatives at the reference operating point [-].
    collective_deg : float
        Windmilling trim at the reference operating point [deg].
    linearity_error, isotropy_error : float
        Largest self-check errors over the operating points [-].
    inputs_sha256 : str
        Digest of the configuration's transfer matrix (all operating points).
    """

    variant: str
    blades: str
    omega_stab_rad_s: float
    critical_whirl: str | None
    V_F_m_s: float
    flutter_frequency_hz: float
    flutter_mode: str | None
    V_max_m_s: float
    derivatives: dict
    collective_deg: float
    linearity_error: float
    isotropy_error: float
    inputs_sha256: str

    def to_dict(self) -> dict:
        d = asdict(self)
        for k in ("omega_stab_rad_s", "V_F_m_s", "flutter_frequency_hz"):
            d[k] = finite_or_none(d[k])
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "ConfigurationResult | None":
        """The result from its JSON form, or None if the form is not this version's."""
        try:
            d = dict(d)
            for k in ("omega_stab_rad_s", "V_F_m_s", "flutter_frequency_hz"):
                d[k] = math.nan if d[k] is None else float(d[k])
            return cls(**d)
        except (TypeError, KeyError, ValueError):
            return None


def evaluate_configuration(tm: TransferMatrix, pylon_model, aircraft_model, reference_index: int,
                           speed_step_m_s: float) -> tuple[ConfigurationResult, dict, str]:
    """Derivatives and pylon vertex at the reference operating point, aircraft flutter over the
    identified airspeed range; returns the result, the time of each stage [s] and the fingerprint
    of the worker's code."""
    from .aircraft import aircraft_flutter
    from .pylon import find_f_stab
    from .units import DEG_TO_RAD
    t0 = time.perf_counter()
    d = tm.derivatives()
    t1 = time.perf_counter()
    vertex = find_f_stab(tm, pylon_model, reference_index)
    t2 = time.perf_counter()
    V = tm.airspeed_m_s
    speeds = np.arange(V.min(), V.max() + 1e-9, speed_step_m_s)
    if speeds[-1] < V.max() - 1e-9:
        speeds = np.append(speeds, V.max())
    flutter = aircraft_flutter(aircraft_model, speeds, tm)
    t3 = time.perf_counter()
    times = {"derivatives": t1 - t0, "pylon": t2 - t1, "aircraft": t3 - t2}
    return ConfigurationResult(
        variant=tm.variant, blades=tm.blades, omega_stab_rad_s=float(vertex.omega_stab_rad_s),
        critical_whirl=vertex.critical_whirl, V_F_m_s=float(flutter.V_F_m_s),
        flutter_frequency_hz=float(flutter.flutter_frequency_hz), flutter_mode=flutter.critical_label,
        V_max_m_s=float(speeds[-1]), derivatives={n: float(d.values[n][reference_index]) for n in PITCH_DERIVATIVES},
        collective_deg=float(tm.collective_rad[reference_index] / DEG_TO_RAD),
        linearity_error=float(np.max(tm.linearity_error)), isotropy_error=float(np.max(tm.isotropy_error)),
        inputs_sha256=tm.inputs_sha256), times, code_fingerprint(EVALUATION_MODULES)


def evaluation_key(tm_digest: str, pylon_model, aircraft_digest: str, reference_index: int,
                   speed_step_m_s: float) -> str:
    payload = {"transfer_matrix": tm_digest, "pylon": asdict(pylon_model), "aircraft": aircraft_digest,
               "reference_index": reference_index, "speed_step_m_s": speed_step_m_s,
               "code": code_fingerprint(EVALUATION_MODULES)}
    return hashlib.sha256(json.dumps(payload, sort_keys=True, default=float).encode()).hexdigest()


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
        import csv
        import io

        def cell(x):
            if x is None:
                return ""
            if isinstance(x, float):
                return "" if not math.isfinite(x) else repr(x)
            return str(x)
        buffer = io.StringIO()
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
        from .plots import plot_sensitivity_derivatives
        return plot_sensitivity_derivatives(self, axes=axes)

    def plot_pylon(self, ax=None):
        from .plots import plot_sensitivity_bars
        return plot_sensitivity_bars(self, "pylon", ax=ax)

    def plot_aircraft(self, ax=None):
        from .plots import plot_sensitivity_bars
        return plot_sensitivity_bars(self, "aircraft", ax=ax)

    def report(self, context: dict) -> str:
        return _report(self, context)


def _fmt(x: float, spec: str, scale: float = 1.0) -> str:
    return "—" if not math.isfinite(x) else format(scale * x + 0.0, spec)  # + 0.0: no "−0.00"


def _report(table: SensitivityTable, ctx: dict) -> str:
    s = table.study
    lines = [f"# Whirl-flutter sensitivity study `{s.name}` — {ctx.get('propeller', '')}", ""]
    lines += [f"tmflutter {__version__}, {ctx.get('created_utc', '')}. Aerodynamics: **{s.aero_model}**; "
              f"operating points at {', '.join(f'{f:g}' for f in s.airspeed_factors)} × V_ref = "
              f"{ctx.get('airspeeds', '')} m/s; pylon model and derivatives at {s.reference_factor:g} × V_ref; "
              f"aircraft p-k sweep over the identified range in {s.speed_step_m_s:g} m/s steps.", ""]
    for blades, overrides in s.settings_overrides.items():
        lines += [f"Coarse identification settings for {blades} blades: "
                  f"{', '.join(f'{k} = {v:g}' for k, v in overrides.items())}.", ""]
    lines += ["Δω_stab = (ω_stab − ω_stab,nominal)/ω_stab,nominal, positive = less stable; ΔV_F = V_F − V_F,nominal, "
              "negative = less stable; derivative changes (C − C_nominal)/C_nominal (positive: the derivative grew in "
              "its nominal sign's direction; below −100 % it changed sign; n/a: the nominal is zero to rounding), each "
              "against the nominal blade of the same blade model. `sensitivity.csv` holds the same changes as "
              "fractions.", ""]
    for blades in BLADE_MODELS:
        try:
            ref = table.row("nominal", blades).result
        except KeyError:
            continue
        flutter = (f"V_F = {ref.V_F_m_s:.2f} m/s at {ref.flutter_frequency_hz:.3f} Hz ({ref.flutter_mode})"
                   if math.isfinite(ref.V_F_m_s) else f"no flutter up to {ref.V_max_m_s:.1f} m/s (no ΔV_F)")
        lines.append(f"- nominal {blades}: ω_stab = {_fmt(ref.omega_stab_rad_s, '.4f')} rad/s "
                     f"({ref.critical_whirl or '—'} whirl), {flutter}")
    lines += ["", "V_F “> V” means no flutter up to the highest identified airspeed V (ΔV_F then gives a lower bound, "
              "a hatched bar in the chart; “< Δ” an upper bound where the nominal has no flutter in range). "
              "Missing bars are marked n/a.", "", "![Δω_stab](pylon.png)", "", "![ΔV_F](aircraft.png)", "", "![derivatives](derivatives.png)", ""]
    lines += ["## Results", "",
              "| variant | blades | ω_stab [rad/s] | Δω_stab [%] | V_F [m/s] | ΔV_F [m/s] | "
              + " | ".join(f"Δ{n} [%]" for n in CHART_DERIVATIVES) + " |",
              "|---|---|---:|---:|---:|---:|" + "---:|" * len(CHART_DERIVATIVES)]
    for r in table.rows:
        res = r.result
        v_f, dv_f = _fmt(res.V_F_m_s, '.2f'), _fmt(r.dV_F_m_s, '+.2f')
        if not math.isfinite(res.V_F_m_s):
            v_f = f"> {res.V_max_m_s:.1f}"
            dv_f = f"> {r.dV_F_bound_m_s:+.2f}" if math.isfinite(r.dV_F_bound_m_s) else "—"
        elif math.isfinite(r.dV_F_bound_m_s):  # the nominal has no flutter in range
            dv_f = f"< {r.dV_F_bound_m_s:+.2f}"
        lines.append(f"| {res.variant} | {res.blades} | {_fmt(res.omega_stab_rad_s, '.4f')} | "
                     f"{_fmt(r.d_omega_stab, '+.3f', 100)} | {v_f} | {dv_f} | "
                     + " | ".join(_fmt(r.d_derivatives[n], "+.2f", 100) if math.isfinite(r.d_derivatives[n])
                                  else "n/a" for n in CHART_DERIVATIVES) + " |")
    lines += ["", "## Linearity of the ± pairs", ""]
    flags = table.antisymmetry_flags()
    if flags:
        lines += [f"Pairs whose changes are not roughly opposite (|Δ+ + Δ−| > {ANTISYMMETRY_LIMIT:g} × max |Δ|, "
                  "above the noise floor): the response to that parameter is not linear over the variant's range.", "",
                  "| parameter | blades | quantity | Δ+ | Δ− | asymmetry |", "|---|---|---|---:|---:|---:|"]
        for f in flags:
            lines.append(f"| {f.parameter} | {f.blades} | {f.quantity} | {f.plus:+.4g} | {f.minus:+.4g} | "
                         f"{f.asymmetry:.2f} |")
    else:
        lines.append("Every ± pair changes every quantity roughly antisymmetrically.")
    lines += ["", "## Self-checks", ""]
    worst_lin = max((r.result.linearity_error for r in table.rows), default=math.nan)
    worst_iso = max((r.result.isotropy_error for r in table.rows), default=math.nan)
    lines.append(f"Largest linearity error {100 * worst_lin:.3f} %, largest isotropy error {100 * worst_iso:.3f} % "
                 "over all identifications.")
    if table.failures:
        lines += ["", "## Failed configurations", ""]
        lines += [f"- {name}: {why}" for name, why in table.failures.items()]
    st = table.statistics
    if st:
        lines += ["", "## Run", "",
                  f"{st.get('identifications_computed', 0)} identifications computed, "
                  f"{st.get('identifications_reused', 0)} reused from the cache; "
                  f"{st.get('evaluations_computed', 0)} evaluations computed, "
                  f"{st.get('evaluations_reused', 0)} reused; wall time {st.get('wall_s', 0.0):.1f} s "
                  f"({st.get('workers', '')})."]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------------------------
# Execution: serial, local processes or a Dask cluster, behind one small interface

class _SerialRunner:
    """Runs each task in this process when it is waited for, in submission order (so every
    result reaches the cache as soon as it exists)."""

    description = "serial"

    def __init__(self):
        self.queue = {}

    def submit(self, fn, *args) -> Future:
        fut = Future()
        self.queue[fut] = (fn, args)
        return fut

    def wait_first(self, pending):
        fut = next(f for f in self.queue if f in pending)
        fn, args = self.queue.pop(fut)
        try:
            fut.set_result(fn(*args))
        except TmflutterError as exc:
            fut.set_exception(exc)
        return {fut}, set(pending) - {fut}

    def cancel(self, fut) -> bool:
        self.queue.pop(fut, None)
        return True

    def salvage(self, pending: dict):
        return []  # nothing runs in the background

    def close(self):
        self.queue.clear()


class _ProcessRunner:
    def __init__(self, jobs: int):
        from multiprocessing import get_context
        from .identify import _start_methods, worker_init
        method = "fork" if "fork" in _start_methods() else "spawn"
        self.pool = ProcessPoolExecutor(max_workers=jobs, mp_context=get_context(method), initializer=worker_init)
        self.description = f"{jobs} local processes"

    def submit(self, fn, *args):
        return self.pool.submit(fn, *args)

    def wait_first(self, pending):
        done, rest = wait(pending, return_when=FIRST_COMPLETED)
        return done, rest

    def cancel(self, fut) -> bool:
        return fut.cancel()

    def salvage(self, pending: dict):
        """Cancel the tasks not started, wait for the running ones (the workers ignore Ctrl-C; a
        second Ctrl-C abandons them) and return the finished (future, task) pairs."""
        running = [f for f in pending if not f.cancel()]
        if running:
            import sys
            print(f"tmflutter: stopping — finishing {len(running)} running task(s) to keep their results "
                  "(Ctrl-C again to abandon them)", file=sys.stderr)
            wait(running)
        return [(f, pending[f]) for f in running if f.done() and not f.cancelled()]

    def close(self):
        self.pool.shutdown(cancel_futures=True)


class _DaskRunner:
    def __init__(self, address: str):
        try:
            from distributed import Client
        except ImportError:
            raise InputError("--scheduler needs Dask distributed: pip install 'tmflutter[dask]'") from None
        try:
            self.client = Client(address, timeout=10)
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(f"cannot connect to the Dask scheduler at {address}: {exc}") from None
        workers = self.client.scheduler_info().get("workers", {})
        self.description = f"Dask cluster at {address}, {len(workers)} workers"
        self.client.run(_single_blas_thread)  # the workers fill the cores already
        if any(w.get("nthreads", 1) > 1 for w in workers.values()):
            import sys
            print("tmflutter: warning: Dask workers with several threads run these tasks one at a time (the "
                  "simulation kernels hold the GIL): start the workers with --nthreads 1", file=sys.stderr)

    def submit(self, fn, *args):
        return self.client.submit(fn, *args, pure=False)

    def wait_first(self, pending):
        from distributed import wait as dask_wait
        done, rest = dask_wait(list(pending), return_when="FIRST_COMPLETED")
        return set(done), set(rest)

    def cancel(self, fut) -> bool:
        fut.cancel()
        return True

    def salvage(self, pending: dict):
        """Keep the tasks already finished on the cluster; cancel the rest."""
        done = [(f, pending[f]) for f in pending if f.status == "finished"]
        self.client.cancel([f for f in pending if f.status != "finished"])
        return done

    def close(self):
        self.client.close()


def _single_blas_thread():
    from threadpoolctl import threadpool_limits
    threadpool_limits(1)


def _runner(jobs: int, scheduler: str | None):
    if scheduler:
        return _DaskRunner(scheduler)
    if jobs > 1:
        return _ProcessRunner(jobs)
    return _SerialRunner()


@dataclass(frozen=True)
class StudyInputs:
    """The models a study runs on.

    Parameters
    ----------
    propeller : Propeller
        The nominal propeller (variants are applied to it).
    settings : IdentificationSettings
        Identification settings of the propeller file (a study may coarsen them).
    variants : dict of str to Variant
    pylon : PylonModel
    aircraft : AircraftModel
    aircraft_sha256 : str
        Identity of the aircraft model file (part of the evaluation cache key).
    """

    propeller: Propeller
    settings: IdentificationSettings
    variants: dict
    pylon: object
    aircraft: object
    aircraft_sha256: str

    @classmethod
    def from_files(cls, propeller: str | Path, variants: str | Path | None = None, pylon: str | Path | None = None,
                   aircraft: str | Path = "aircraft/generic_turboprop.h5") -> "StudyInputs":
        """Read the propeller, its variants (default: ``variants.toml`` beside it), the pylon model
        (default: SPEC §6.1) and the aircraft model file."""
        from .propeller import load_propeller, load_variants
        from .pylon import PylonModel
        from .store import file_sha256, read_aircraft_model
        for what, path in (("propeller", propeller), ("aircraft model", aircraft)):
            if not Path(path).exists():
                raise InputError(f"{what} file {path} not found (run from the project directory or give its path)")
        prop, settings = load_propeller(propeller)
        variants_path = Path(variants) if variants else Path(propeller).with_name("variants.toml")
        if not variants_path.exists():
            raise InputError(f"variants file {variants_path} does not exist")
        return cls(prop, settings, load_variants(variants_path),
                   PylonModel.from_toml(pylon) if pylon else PylonModel(), read_aircraft_model(aircraft),
                   file_sha256(aircraft))


def run_study(study: Study, inputs: StudyInputs, out_dir: str | Path, jobs: int = 1, scheduler: str | None = None,
              progress: bool = False, on_identified=None) -> SensitivityTable:
    """Run (or resume) a study into ``out_dir``: cache under ``out_dir/cache``, the configurations'
    transfer matrices under ``out_dir/transfer_matrices``; returns the table (``write_outputs``
    writes the report files).

    Parameters
    ----------
    jobs : int
        Local worker processes (1: all in this process).
    scheduler : str, optional
        Address of a Dask distributed scheduler; the tasks run on its workers instead.
    on_identified : callable, optional
        ``on_identified(task, reused)`` after each identification is in the cache.
    """
    from .store import directory_lock, ensure_directory
    if jobs < 1:
        raise InputError("--jobs must be at least 1")
    with directory_lock(ensure_directory(out_dir)):
        return _run_study(study, inputs, Path(out_dir), jobs, scheduler, progress, on_identified)


def _run_study(study, inputs, out, jobs, scheduler, progress, on_identified) -> SensitivityTable:
    from .store import ensure_directory, read_cached_result, read_cached_transfer_matrix, remove_partial_files, \
        write_json, write_transfer_matrix
    cache_tm = ensure_directory(out / "cache" / "identify")
    cache_ev = ensure_directory(out / "cache" / "evaluate")
    tm_dir = ensure_directory(out / "transfer_matrices")
    for folder in (cache_tm, cache_ev, tm_dir, out):
        remove_partial_files(folder)  # left by a run killed while writing
    variants, propeller = inputs.variants, inputs.propeller
    pylon_model, aircraft_model, aircraft_digest = inputs.pylon, inputs.aircraft, inputs.aircraft_sha256
    t0 = time.perf_counter()

    # the tasks, configuration by configuration
    configs = {}
    for config in study.configurations:
        prop = find_variant(variants, config.variant).apply(propeller, config.blades)
        ops = study.operating_points(prop)
        settings = study.settings(inputs.settings, config.blades)
        configs[config] = (prop, [IdentificationTask(config, prop, op, study.aero_model, settings) for op in ops])
    stats = {"identifications_computed": 0, "identifications_reused": 0, "evaluations_computed": 0,
             "evaluations_reused": 0,
             "task_s": {"identify_rigid": 0.0, "identify_elastic": 0.0, "derivatives": 0.0, "pylon": 0.0,
                        "aircraft": 0.0}}
    identified: dict = {}  # task key -> TransferMatrix
    failures: dict = {}
    results: dict = {}
    todo = []
    for config, (_, tasks) in configs.items():
        for task in tasks:
            cached = read_cached_transfer_matrix(cache_tm / f"{task.key}.h5", task.inputs_sha256)
            if cached is not None:
                identified[task.key] = cached
                stats["identifications_reused"] += 1
                if on_identified:
                    on_identified(task, True)
            else:
                todo.append(task)
    todo.sort(key=lambda t: -t.cost)  # long ones first: better packing on the workers
    n_tasks = sum(len(t) for _, t in configs.values())
    runner = _runner(jobs, scheduler)
    stats["workers"] = runner.description
    bar = Progress(n_tasks + len(configs), progress, f"study {study.name}", unit="task", initial=n_tasks - len(todo))
    pending = {}

    def configuration_done(config):
        """All identifications of ``config`` are in: merge them, then evaluate (or reuse)."""
        from .identify import combine_operating_points
        prop, tasks = configs[config]
        if config.name in failures:
            bar.update()
            return
        tm = combine_operating_points([identified[t.key] for t in tasks],
                                      inputs_digest(prop, [t.op for t in tasks], config.blades, study.aero_model,
                                                    tasks[0].settings))
        write_transfer_matrix(tm_dir / f"{config.name}.h5", tm)
        key = evaluation_key(tm.inputs_sha256, pylon_model, aircraft_digest, study.reference_index,
                             study.speed_step_m_s)
        cached = read_cached_result(cache_ev / f"{key}.json", key)
        reused = ConfigurationResult.from_dict(cached) if cached is not None else None
        if reused is not None:
            results[config] = reused
            stats["evaluations_reused"] += 1
            bar.update()
            return
        fut = runner.submit(evaluate_configuration, tm, pylon_model, aircraft_model, study.reference_index,
                            study.speed_step_m_s)
        pending[fut] = ("evaluate", config, key)

    expected_code = {"identify": code_fingerprint(IDENTIFICATION_MODULES), "evaluate": code_fingerprint(EVALUATION_MODULES)}
    remaining = {config: sum(1 for t in tasks if t.key not in identified) for config, (_, tasks) in configs.items()}

    def keep(kind, item, key, value):
        """Put a finished task's result into the cache (and the study's tallies)."""
        if value[-1] != expected_code[kind]:
            raise InputError(f"a worker ran other tmflutter code than this process ({runner.description}): its "
                             "results would be cached under this code's keys — install the same version everywhere")
        if kind == "identify":
            tm, seconds, _ = value
            stats["task_s"][f"identify_{item.configuration.blades}"] += seconds
            write_transfer_matrix(cache_tm / f"{item.key}.h5", tm)
            identified[item.key] = tm
            stats["identifications_computed"] += 1
            if on_identified:
                on_identified(item, False)
        else:
            res, times, _ = value
            for stage, seconds in times.items():
                stats["task_s"][stage] += seconds
            write_json(cache_ev / f"{key}.json", {"key": key, "result": res.to_dict()})
            results[item] = res
            stats["evaluations_computed"] += 1

    def cancel_configuration(config):
        """A configuration failed: its identifications not yet started are not needed."""
        for f, (kind, item, _) in list(pending.items()):
            if kind == "identify" and item.configuration == config and runner.cancel(f):
                del pending[f]
                remaining[config] -= 1
                bar.update()

    def finish(fut):
        kind, item, key = pending.pop(fut)
        exc = fut.exception()
        if exc is not None and not isinstance(exc, TmflutterError):
            raise exc
        if kind == "identify":
            config = item.configuration
            if exc is not None:
                failures.setdefault(config.name, f"identification at V = {item.op.airspeed_m_s:.4g} m/s: {exc}")
                cancel_configuration(config)
            else:
                keep(kind, item, key, fut.result())
            bar.update()
            remaining[config] -= 1
            if remaining[config] == 0:
                configuration_done(config)
        else:
            if exc is not None:
                failures[item.name] = f"evaluation: {exc}"
            else:
                keep(kind, item, key, fut.result())
            bar.update()

    try:
        for config, n in remaining.items():
            if n == 0:
                configuration_done(config)
        for task in todo:
            pending[runner.submit(run_identification, task)] = ("identify", task, None)
        while pending:
            done, _ = runner.wait_first(set(pending))
            for fut in done:
                finish(fut)
    except BaseException:
        # stopping (Ctrl-C, an error): keep what the workers have finished or are finishing
        for fut, (kind, item, key) in runner.salvage(pending):
            if fut.exception() is None:
                keep(kind, item, key, fut.result())
        raise
    finally:
        bar.close()
        runner.close()
    stats["wall_s"] = time.perf_counter() - t0
    return SensitivityTable.from_results(study, results, failures, stats)


def write_outputs(table: SensitivityTable, out_dir: str | Path, context: dict) -> list[Path]:
    """``sensitivity.csv``, ``sensitivity.json``, ``derivatives.png``, ``pylon.png``, ``aircraft.png``
    and ``report.md`` in ``out_dir`` (each written atomically)."""
    from .plots import save
    from .store import write_json, write_text
    out = Path(out_dir)
    paths = {name: out / name for name in ("sensitivity.csv", "sensitivity.json", "derivatives.png", "pylon.png",
                                           "aircraft.png", "report.md")}
    write_text(paths["sensitivity.csv"], table.to_csv())
    write_json(paths["sensitivity.json"], table.to_dict())
    save(table.plot_derivatives(), paths["derivatives.png"])
    save(table.plot_pylon(), paths["pylon.png"])
    save(table.plot_aircraft(), paths["aircraft.png"])
    write_text(paths["report.md"], table.report(context))
    return list(paths.values())
