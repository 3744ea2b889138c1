"""The evaluation of one configuration of a study — derivatives and the pylon vertex at the
reference operating point, the aircraft's flutter point over the identified airspeeds — its cache
key and the worker's job."""

from __future__ import annotations

import hashlib
import json
import math
import time
from dataclasses import asdict, dataclass
from functools import lru_cache

import numpy as np

from ..aircraft_model import AircraftModel
from ..conventions import finite_or_none
from ..derivatives import PITCH_DERIVATIVES
from ..inputs.pylon import PylonModel
from ..transfer_matrix import TransferMatrix
from ..units import DEG_TO_RAD
from .fingerprint import EVALUATION_ENTRIES, code_fingerprint


def _json_form(result) -> dict:
    """A result as JSON data: its ``_OPTIONAL`` numbers None where not finite."""
    d = asdict(result)
    for k in result._OPTIONAL:
        d[k] = finite_or_none(d[k])
    return d


def _from_json_form(cls, d: dict):
    """The result of class ``cls`` from its JSON form, or None if the form is not this version's."""
    try:
        d = dict(d)
        for k in cls._OPTIONAL:
            d[k] = math.nan if d[k] is None else float(d[k])
        return cls(**d)
    except (TypeError, KeyError, ValueError):
        return None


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
    aero_model : str
    thrust_N, torque_Nm : float
        Trimmed thrust [N] and torque on the nacelle [N m] at the reference operating point.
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
    aero_model: str = ""
    thrust_N: float = math.nan
    torque_Nm: float = math.nan

    _OPTIONAL = ("omega_stab_rad_s", "V_F_m_s", "flutter_frequency_hz", "isotropy_error")

    def to_dict(self) -> dict:
        return _json_form(self)

    @classmethod
    def from_dict(cls, d: dict) -> "ConfigurationResult | None":
        """The result from its JSON form, or None if the form is not this version's."""
        return _from_json_form(cls, d)


def evaluate_configuration(tm: TransferMatrix, pylon_model: PylonModel, aircraft_model: AircraftModel | None,
                           reference_index: int, speed_step_m_s: float) -> tuple[ConfigurationResult, dict]:
    """Derivatives and pylon vertex at the reference operating point, aircraft flutter over the
    identified airspeed range (none without an aircraft model: V_F is NaN); returns the result and
    the time of each stage [s]."""
    from ..analysis.aircraft.flutter import aircraft_flutter
    from ..analysis.pylon import find_f_stab
    t0 = time.perf_counter()
    d = tm.derivatives()
    t1 = time.perf_counter()
    vertex = find_f_stab(tm, pylon_model, reference_index)
    t2 = time.perf_counter()
    V = tm.airspeed_m_s
    speeds = np.arange(V.min(), V.max() + 1e-9, speed_step_m_s)
    if speeds[-1] < V.max() - 1e-9:
        speeds = np.append(speeds, V.max())
    if aircraft_model is not None:
        flutter = aircraft_flutter(aircraft_model, speeds, tm, refined=True)
        V_F, f_F, mode = float(flutter.V_F_m_s), float(flutter.flutter_frequency_hz), flutter.critical_label
    else:
        V_F, f_F, mode = math.nan, math.nan, None
    t3 = time.perf_counter()
    times = {"derivatives": t1 - t0, "pylon": t2 - t1, "aircraft": t3 - t2}
    return ConfigurationResult(
        variant=tm.variant, blades=tm.blades, omega_stab_rad_s=float(vertex.omega_stab_rad_s),
        critical_whirl=vertex.critical_whirl, V_F_m_s=V_F, flutter_frequency_hz=f_F, flutter_mode=mode,
        V_max_m_s=float(speeds[-1]), derivatives={n: float(d.values[n][reference_index]) for n in PITCH_DERIVATIVES},
        collective_deg=float(tm.collective_rad[reference_index] / DEG_TO_RAD),
        linearity_error=float(np.max(tm.linearity_error)), isotropy_error=_largest_measured(tm.isotropy_error),
        inputs_sha256=tm.inputs_sha256, aero_model=tm.aero_model, thrust_N=float(tm.thrust_N[reference_index]),
        torque_Nm=float(tm.torque_Nm[reference_index])), times


@dataclass(frozen=True)
class WingtipResult:
    """What the wingtip study keeps of one configuration (SI units, angles in degrees).

    Parameters
    ----------
    nacelle_stiffness_scale, rpm_fraction : float
    trim : str
        ``windmilling`` or ``collective``.
    collective_offset_deg : float or None
        Fixed pitch above the windmilling one at the collective airspeed (``collective`` trim).
    collective_deg : float
        Blade collective at the collective airspeed (110 m/s) [deg].
    thrust_N : float
        Thrust there [N].
    V_F_m_s, flutter_frequency_hz : float
        Lowest flutter point of the sweep (NaN: none in it).
    critical_mode : str or None
        Label of the mode that goes unstable; ``critical_whirl`` its whirl at the hub.
    unstable_from_start : bool
        A mode is unstable already at the lowest airspeed of the range: V_F is that airspeed and
        the true flutter speed lies at or below it (a fixed pitch that drives the propeller).
    min_damping_ratio_at_cruise, min_damping_ratio_at_collective_airspeed : float
        Least damping ratio of any mode at cruise and at the collective airspeed (NaN: outside the
        configuration's identified range).
    engine_damping_at_cruise, engine_damping_at_collective_airspeed : float
        The same over the engine (mount) modes only — the whirl modes, whose damping the
        mitigations move; the least of all modes is often a wing mode at its structural damping.
    V_min_m_s, V_max_m_s : float
        The p-k sweep's range (the identified one).
    sweep : dict
        ``airspeed_m_s`` (n_V,), ``labels`` (m,), ``damping_ratio`` and ``frequency_hz`` (n_V, m) of
        the tracked modes, for the V-g and V-f charts.
    """

    nacelle_stiffness_scale: float
    rpm_fraction: float
    trim: str
    collective_offset_deg: float | None
    collective_deg: float
    thrust_N: float
    V_F_m_s: float
    flutter_frequency_hz: float
    critical_mode: str | None
    critical_whirl: str | None
    unstable_from_start: bool
    min_damping_ratio_at_cruise: float
    min_damping_ratio_at_collective_airspeed: float
    engine_damping_at_cruise: float
    engine_damping_at_collective_airspeed: float
    V_min_m_s: float
    V_max_m_s: float
    linearity_error: float
    isotropy_error: float
    inputs_sha256: str
    sweep: dict

    _OPTIONAL = ("collective_deg", "thrust_N", "V_F_m_s", "flutter_frequency_hz", "min_damping_ratio_at_cruise",
                 "min_damping_ratio_at_collective_airspeed", "engine_damping_at_cruise",
                 "engine_damping_at_collective_airspeed", "isotropy_error")

    def to_dict(self) -> dict:
        return _json_form(self)

    @classmethod
    def from_dict(cls, d: dict) -> "WingtipResult | None":
        """The result from its JSON form, or None if the form is not this version's."""
        return _from_json_form(cls, d)


@lru_cache(maxsize=16)
def _wingtip_model(parameters: str, parameters_sha256: str, scale: float, rotor: tuple) -> AircraftModel:
    """The aircraft of one mount scale and rotor, built once per worker process — keyed by the
    parameter file's content, not its path only (an edited file is a new model)."""
    from ..analysis.aircraft.build import build_aircraft
    from ..io.files import file_sha256
    if file_sha256(parameters) != parameters_sha256:
        from ..errors import InputError
        raise InputError(f"{parameters} changed while the study ran: run it again")
    return build_aircraft(parameters, dict(rotor), scale)


def _largest_measured(errors: np.ndarray) -> float:
    """The largest self-check value measured (NaN: none was — the fast method's isotropy)."""
    errors = np.asarray(errors, dtype=float)
    return float(np.nanmax(errors)) if np.isfinite(errors).any() else math.nan


def _least_damping(V: np.ndarray, zeta: np.ndarray, at: float) -> float:
    i = np.flatnonzero(np.isclose(V, at, rtol=0.0, atol=1e-6))
    return float(np.min(zeta[i[0]])) if i.size else math.nan


def evaluate_wingtip(tm: TransferMatrix, parameters: str, parameters_sha256: str, scale: float, rpm_fraction: float,
                     rotor: tuple, offset_deg: float | None,
                     cruise_m_s: float, collective_airspeed_m_s: float,
                     speed_step_m_s: float) -> tuple[WingtipResult, dict]:
    """The aircraft built from ``parameters`` with the mount springs × ``scale`` and the rotor
    ``rotor`` (``rotor_properties`` items, the study's rpm), its p-k sweep over the identified
    airspeeds (every identified airspeed on the grid); returns the result and the stage times."""
    from ..analysis.aircraft.flutter import aircraft_flutter, hub_whirl
    t0 = time.perf_counter()
    model = _wingtip_model(parameters, parameters_sha256, scale, rotor)
    V = tm.airspeed_m_s
    grid = np.union1d(np.arange(V.min(), V.max() + 1e-9, speed_step_m_s), V)
    flutter = aircraft_flutter(model, grid, tm, refined=True, keep=V)
    sweep = flutter.sweep
    speeds = sweep.airspeed_m_s  # the speeds solved: every identified one among them
    zeta, freq = sweep.damping_ratio, sweep.frequency_hz
    exact = np.flatnonzero(np.isclose(V, collective_airspeed_m_s, rtol=0.0, atol=1e-6))
    V_F, f_F, label, whirls = flutter.V_F_m_s, flutter.flutter_frequency_hz, flutter.critical_label, flutter.critical_whirl
    early = bool(sweep.unstable_at_start())
    engine = np.array(["engine" in label for label in sweep.labels])
    if early:  # the least damped mode at the lowest airspeed is the critical one
        j = int(np.argmin(zeta[0]))
        V_F, f_F, label = float(speeds[0]), float(freq[0, j]), sweep.labels[j]
        whirls = tuple(hub_whirl(model, sweep.vectors[0, :, j]))
    whirl = ", ".join(w for w in whirls if w) or None
    result = WingtipResult(
        nacelle_stiffness_scale=scale, rpm_fraction=rpm_fraction,
        trim=tm.trim, collective_offset_deg=offset_deg, collective_deg=float(tm.collective_rad[exact[0]] / DEG_TO_RAD) if exact.size else math.nan,
        thrust_N=float(tm.thrust_N[exact[0]]) if exact.size else math.nan, V_F_m_s=float(V_F), flutter_frequency_hz=float(f_F), critical_mode=label,
        critical_whirl=whirl, unstable_from_start=early, min_damping_ratio_at_cruise=_least_damping(speeds, zeta, cruise_m_s),
        min_damping_ratio_at_collective_airspeed=_least_damping(speeds, zeta, collective_airspeed_m_s),
        engine_damping_at_cruise=_least_damping(speeds, zeta[:, engine], cruise_m_s) if engine.any() else math.nan,
        engine_damping_at_collective_airspeed=(_least_damping(speeds, zeta[:, engine], collective_airspeed_m_s)
                                               if engine.any() else math.nan),
        V_min_m_s=float(speeds[0]), V_max_m_s=float(speeds[-1]),
        linearity_error=float(np.max(tm.linearity_error)), isotropy_error=_largest_measured(tm.isotropy_error),
        inputs_sha256=tm.inputs_sha256,
        sweep={"airspeed_m_s": speeds.tolist(), "labels": list(sweep.labels), "damping_ratio": zeta.tolist(),
               "frequency_hz": freq.tolist()})
    return result, {"aircraft": time.perf_counter() - t0}


@dataclass(frozen=True)
class Evaluation:
    """How one configuration is evaluated: the cache key, the worker function and its arguments,
    the result type (its ``from_dict`` reads a cached entry back) and the modules the function's
    code fingerprint covers."""

    key: str
    function: Callable
    args: tuple
    result_type: type
    entries: tuple


def evaluation_key(tm_digest: str, pylon_model: PylonModel, aircraft_digest: str, reference_index: int,
                   speed_step_m_s: float, entries: tuple = EVALUATION_ENTRIES) -> str:
    """Cache key of a configuration's evaluation: its transfer matrix's inputs, the models, the
    reference operating point, the speed step and the code (of ``entries``)."""
    payload = {"transfer_matrix": tm_digest, "pylon": asdict(pylon_model), "aircraft": aircraft_digest,
               "reference_index": reference_index, "speed_step_m_s": speed_step_m_s,
               "code": code_fingerprint(entries)}
    return hashlib.sha256(json.dumps(payload, sort_keys=True, default=float).encode()).hexdigest()


def run_evaluation(function, args: tuple, entries: tuple) -> tuple:
    """The worker's job for a configuration: ``function(*args)`` — a result and the time of each
    stage [s] — with the fingerprint of the worker's code of ``entries`` (a cluster may run another
    version than the one that computed the cache key)."""
    result, times = function(*args)
    return result, times, code_fingerprint(entries)


def standard_evaluation(study: "Study", inputs: "StudyInputs", tm: TransferMatrix) -> Evaluation:
    """A configuration's derivatives and pylon vertex at the reference operating point and (where
    the study has an aircraft) its flutter point over the identified airspeeds
    (``evaluate_configuration``)."""
    aircraft = inputs.aircraft if study.aircraft else None
    key = evaluation_key(tm.inputs_sha256, inputs.pylon, inputs.aircraft_sha256 if study.aircraft else "none",
                         study.reference_index, study.speed_step_m_s)
    return Evaluation(key, evaluate_configuration,
                      (tm, inputs.pylon, aircraft, study.reference_index, study.speed_step_m_s),
                      ConfigurationResult, EVALUATION_ENTRIES)
