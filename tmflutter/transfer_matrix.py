"""The identified hub transfer matrices H(iω) of one propeller configuration: the data type that
identification, the HDF5 files, the derivatives, the pylon and aircraft analyses and the study
hand each other (numpy only)."""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field, replace

import numpy as np

from . import __version__
from .conventions import (AERO_MODELS, BLADE_MODELS, DOF_NAMES, LOAD_NAMES, NAME_PATTERN, ROTATIONS, TRIM_KINDS,
                          configuration_label)
from .derivatives import Derivatives, fit_derivatives
from .errors import InputError
from .limits import (AIRSPEED_M_S, COLLECTIVE_RAD, DENSITY_KG_M3, RADIUS_M, ROTOR_INERTIA_KG_M2, ROTOR_MASS_KG,
                     ROTOR_SPEED_RAD_S, TRANSFER_MATRIX_ENTRY, check_range, is_number)

# Self-check limits (docs/theory.md#identification): relative change of H with the second pulse amplitude, and the
# disagreement of the rotor symmetry pairs of the derivatives.
LINEARITY_LIMIT = 0.01
ISOTROPY_LIMIT = 0.02
# The aerodynamic response must stand above the inertial one that the no-air runs subtract by more
# than the subtraction's rounding: G5's is 2e-2 of it (rigid, 142 m/s); an H that is zero fails.
RESOLUTION_LIMIT = 1e-6
LOAD_AXES = ("nacelle: loads in the axes of the moving nacelle (they turn with the hub rotation), "
             "so a steady thrust does not appear as a lateral load when the hub tilts")


@dataclass(frozen=True)
class TransferMatrix:
    """Identified hub transfer matrices of one propeller configuration.

    Parameters
    ----------
    propeller, variant, blades, aero_model : str
        Configuration, e.g. ``"g5"``, ``"nominal"``, ``"rigid"``, ``"unsteady"``.
    radius_m : float
        Propeller radius [m].
    n_blades : int
    polar_inertia_kg_m2 : float
        Polar inertia of the rotor [kg m²] (at the first operating point's collective).
    rotation : str
        ``"clockwise"`` or ``"counterclockwise"`` seen from the front.
    rotor_mass_kg, diametral_inertia_kg_m2 : float
        Mass [kg] and diametral inertia about the hub centre [kg m²] of the rotor.
    airspeed_m_s, rotor_speed_rad_s, density_kg_m3, collective_rad, thrust_N, torque_Nm : (n_op,) float
        Operating points after trim.
    omega_rad_s : (n_freq,) float
        Base frequencies [rad/s].
    H, H_inertial : (n_op, n_freq, 6, 6) complex
        Aerodynamic and removed inertial/gyroscopic transfer matrices, [load, dof] in the order
        [Fx, Fy, Fz, Mx, My, Mz] × [x, y, z, φ, θ, ψ], units N/m, N/rad, N m/m, N m/rad.
    linearity_error, isotropy_error : (n_op,) float
        Self-checks: relative change of H with a second pulse amplitude, and the largest
        disagreement of the rotor symmetry pairs of the derivatives (NaN: not measured — the fast
        method makes the z and ψ columns from the isotropy unless asked to check it).
    settings : dict
        The identification settings used.
    software_version, created_utc, inputs_sha256 : str
        Provenance.
    trim : str
        The trim kind of every operating point (docs/operating-points.md).
    trim_target : (n_op,) float or None
        Its target per operating point in SI units (collective [rad], thrust [N], shaft power [W]);
        NaN (or None: all NaN) for windmilling.
    """

    propeller: str
    variant: str
    blades: str
    aero_model: str
    radius_m: float
    n_blades: int
    polar_inertia_kg_m2: float
    rotation: str
    rotor_mass_kg: float
    diametral_inertia_kg_m2: float
    airspeed_m_s: np.ndarray
    rotor_speed_rad_s: np.ndarray
    density_kg_m3: np.ndarray
    collective_rad: np.ndarray
    thrust_N: np.ndarray
    torque_Nm: np.ndarray
    omega_rad_s: np.ndarray
    H: np.ndarray
    H_inertial: np.ndarray
    linearity_error: np.ndarray
    isotropy_error: np.ndarray
    settings: dict = field(default_factory=dict)
    software_version: str = __version__
    created_utc: str = ""
    inputs_sha256: str = ""
    trim: str = "windmilling"
    trim_target: np.ndarray | None = None

    load_names = LOAD_NAMES
    dof_names = DOF_NAMES

    def __post_init__(self):
        """Every field against the rules the identification writes it by (the same whether the
        object comes from ``identify`` or from a file): names, enumerations, physical ranges,
        shapes, finiteness, a complex H on increasing base frequencies from 0."""
        for name in ("propeller", "variant"):
            value = getattr(self, name)
            if not (isinstance(value, str) and NAME_PATTERN.fullmatch(value)):
                raise InputError(f"{name} must be a name of letters, digits, '_', '-' or '.', got {value!r}")
        for name, allowed in (("blades", BLADE_MODELS), ("aero_model", AERO_MODELS), ("rotation", ROTATIONS)):
            if getattr(self, name) not in allowed:
                raise InputError(f"{name} must be one of {', '.join(allowed)} (exactly), got {getattr(self, name)!r}")
        check_range(self.radius_m, "radius_m", RADIUS_M, "m")
        if not (isinstance(self.n_blades, numbers.Integral) and not isinstance(self.n_blades, (bool, np.bool_))
                and 2 <= self.n_blades <= 12):
            raise InputError(f"n_blades must be an integer from 2 to 12, got {self.n_blades!r}")
        check_range(self.rotor_mass_kg, "rotor_mass_kg", ROTOR_MASS_KG, "kg")
        for name in ("polar_inertia_kg_m2", "diametral_inertia_kg_m2"):
            check_range(getattr(self, name), name, ROTOR_INERTIA_KG_M2, "kg m^2")
        n_op = len(_per_operating_point(self.airspeed_m_s, "airspeed_m_s", None))
        for name, limits in (("airspeed_m_s", AIRSPEED_M_S), ("rotor_speed_rad_s", ROTOR_SPEED_RAD_S),
                             ("density_kg_m3", DENSITY_KG_M3), ("collective_rad", COLLECTIVE_RAD),
                             ("thrust_N", (-1e9, 1e9)), ("torque_Nm", (-1e9, 1e9)),
                             # relative changes: the isotropy pairs' by construction at most 2
                             ("linearity_error", (0.0, 1e6)), ("isotropy_error", (0.0, 2.0))):
            values = _per_operating_point(getattr(self, name), name, n_op)
            for k, v in enumerate(values):
                if name == "isotropy_error" and math.isnan(v):
                    continue  # not measured (the fast method without its isotropy check)
                check_range(v, f"{name}[{k}]", limits)
        if self.trim not in TRIM_KINDS:
            raise InputError(f"trim must be one of {', '.join(TRIM_KINDS)}, got {self.trim!r}")
        if self.trim_target is None:
            object.__setattr__(self, "trim_target", np.full(n_op, math.nan))
        target = np.asarray(self.trim_target)
        if target.shape != (n_op,) or target.dtype.kind not in "fi":
            raise InputError(f"trim_target must hold one number per operating point ({n_op})")
        if self.trim == "windmilling" and not np.all(np.isnan(target)):
            raise InputError("trim_target must be NaN for a windmilling trim (it has no target)")
        if self.trim != "windmilling" and not np.all(np.isfinite(target)):
            raise InputError(f"trim_target of a {self.trim} trim must be finite")
        points = set(zip(np.asarray(self.airspeed_m_s).tolist(), np.asarray(self.rotor_speed_rad_s).tolist(),
                         np.asarray(self.density_kg_m3).tolist()))
        if len(points) != n_op:
            raise InputError("the operating points must differ from each other (one airspeed is there twice)")
        w = np.asarray(self.omega_rad_s)
        if w.ndim != 1 or len(w) < 3 or w.dtype.kind not in "fi" or not np.all(np.isfinite(w)):
            raise InputError("omega_rad_s must be a list of at least three finite base frequencies")
        if w[0] != 0.0 or np.any(np.diff(w) <= 0.0):
            raise InputError("omega_rad_s must start at 0 and increase")
        for name in ("H", "H_inertial"):
            H = getattr(self, name)
            if not isinstance(H, np.ndarray) or H.dtype.kind != "c":
                raise InputError(f"{name} must be a complex array (a real one has lost the damping terms)")
            if H.shape != (n_op, len(w), 6, 6):
                raise InputError(f"{name} has shape {H.shape}, expected {(n_op, len(w), 6, 6)}")
            if not np.all(np.isfinite(H)) or np.max(np.abs(H), initial=0.0) > TRANSFER_MATRIX_ENTRY:
                raise InputError(f"{name} holds non-finite values or entries beyond {TRANSFER_MATRIX_ENTRY:g}")
        if not isinstance(self.settings, dict):
            raise InputError(f"settings must be a table (a JSON object), got {type(self.settings).__name__}")
        band = self.settings.get("fit_band_hz", 20.0)
        if not (is_number(band) and 0.0 < band <= w[-1] / (2 * math.pi) + 1e-9):
            raise InputError(f"settings fit_band_hz must be a number in (0, {w[-1] / (2 * math.pi):g}] Hz, got {band!r}")
        if np.count_nonzero(w <= 2 * math.pi * band * (1 + 1e-9)) < 3:
            raise InputError(f"settings fit_band_hz ({band:g} Hz) must hold at least three base frequencies")
        if not _all_finite(self.settings):
            raise InputError("settings hold a non-finite number")
        for name in ("software_version", "created_utc", "inputs_sha256"):
            if not isinstance(getattr(self, name), str):
                raise InputError(f"{name} must be text, got {getattr(self, name)!r}")

    @property
    def n_operating_points(self) -> int:
        return len(self.airspeed_m_s)

    @property
    def frequency_hz(self) -> np.ndarray:
        return self.omega_rad_s / (2.0 * math.pi)

    @property
    def label(self) -> str:
        """``propeller/variant/blades/aero_model``."""
        return configuration_label(self.propeller, self.variant, self.blades, self.aero_model)

    def derivatives(self, band_hz: float | None = None) -> Derivatives:
        """Propeller derivatives fitted over 0..band_hz (default: the identification setting)."""
        return fit_derivatives(self, band_hz if band_hz is not None else self.settings.get("fit_band_hz", 20.0))

    def normalized(self, op: int = 0) -> np.ndarray:
        """H of operating point ``op`` made non-dimensional: forces by q∞S, moments by q∞SD,
        translations per unit x/R.  (n_freq, 6, 6) complex."""
        q = 0.5 * self.density_kg_m3[op] * self.airspeed_m_s[op] ** 2
        s = math.pi * self.radius_m**2
        row = np.array([q * s] * 3 + [q * s * 2.0 * self.radius_m] * 3)
        col = np.array([self.radius_m] * 3 + [1.0] * 3)
        return self.H[op] * col[None, None, :] / row[None, :, None]

    def plot(self, ax=None, op: int = 0, entries=None):
        """Bode plot of the main entries of H; see ``plots.plot_transfer_matrix``."""
        from .present.plots import plot_transfer_matrix
        return plot_transfer_matrix(self, op=op, entries=entries, axes=ax)


def _all_finite(value) -> bool:
    """No NaN or infinity anywhere in a JSON-like value."""
    if isinstance(value, dict):
        return all(_all_finite(v) for v in value.values())
    if isinstance(value, (list, tuple)):
        return all(_all_finite(v) for v in value)
    return not (isinstance(value, float) and not math.isfinite(value))


def self_check_failures(tm: TransferMatrix) -> list[str]:
    """What the identification's self-checks find wrong, one line per failed check and operating
    point (empty: all pass): linearity, isotropy, and a response that stands above the rounding of
    the inertial one."""
    failed = []
    resolution = response_resolution(tm)
    for k, V in enumerate(tm.airspeed_m_s):
        lin, iso = tm.linearity_error[k], tm.isotropy_error[k]
        if lin > LINEARITY_LIMIT:
            failed.append(f"linearity {100 * lin:.2f} % > {100 * LINEARITY_LIMIT:g} % at V = {V:.4g} m/s")
        if iso > ISOTROPY_LIMIT:
            failed.append(f"isotropy {100 * iso:.2f} % > {100 * ISOTROPY_LIMIT:g} % at V = {V:.4g} m/s")
        if not resolution[k] >= RESOLUTION_LIMIT:
            failed.append(f"the aerodynamic response is {resolution[k]:.2g} of the inertial one (below "
                          f"{RESOLUTION_LIMIT:g}: nothing above rounding) at V = {V:.4g} m/s")
    return failed


def comparable_units(radius_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Row and column scales that make H's entries comparable (``H * rows[:, None] * cols``):
    moments by the diameter, translations by the radius."""
    return np.array([1.0] * 3 + [1.0 / (2.0 * radius_m)] * 3), np.array([radius_m] * 3 + [1.0] * 3)


def response_resolution(tm: TransferMatrix) -> np.ndarray:
    """Per operating point, the aerodynamic response against the inertial one the identification
    removed: max |H| / max |H_inertial| over all frequencies and entries, forces and moments, hub
    translations and rotations scaled to comparable units (by the diameter and the radius).  0 for
    an H that is zero (a pulse below the rounding of the loads, or no air), (n_op,) float."""
    rows, cols = comparable_units(tm.radius_m)
    aero = np.max(np.abs(tm.H * rows[:, None] * cols), axis=(1, 2, 3))
    inertial = np.max(np.abs(tm.H_inertial * rows[:, None] * cols), axis=(1, 2, 3))
    return np.where(inertial > 0.0, aero / np.where(inertial > 0.0, inertial, 1.0), 0.0)


def _per_operating_point(values, name: str, n_op: int | None) -> np.ndarray:
    """A 1-D array of real numbers, one per operating point (``n_op``; None: at least one)."""
    a = np.asarray(values)
    if a.ndim != 1 or a.dtype.kind not in "fi" or len(a) < 1 or (n_op is not None and len(a) != n_op):
        expected = f"{n_op} numbers" if n_op is not None else "one or more numbers"
        raise InputError(f"{name} must hold {expected}, one per operating point, got {a.shape} of {a.dtype}")
    return a


_PER_OPERATING_POINT = ("airspeed_m_s", "rotor_speed_rad_s", "density_kg_m3", "collective_rad", "thrust_N",
                        "torque_Nm", "H", "H_inertial", "linearity_error", "isotropy_error", "trim_target")


def combine_operating_points(parts: list[TransferMatrix], inputs_sha256: str) -> TransferMatrix:
    """One transfer matrix from identifications of the same configuration at single operating
    points (in the given order) — what ``identify`` returns for all of them at once; the rotor's
    inertia is the first part's, as ``identify`` takes the first operating point's."""
    if not parts:
        raise InputError("no transfer matrix to combine")
    first = parts[0]

    def common(settings: dict) -> dict:  # what the operating points share: all but their own fallbacks
        return {k: v for k, v in settings.items() if k != "fast_fallback"}

    for p in parts[1:]:
        same = (p.propeller, p.variant, p.blades, p.aero_model, common(p.settings), p.trim) == \
            (first.propeller, first.variant, first.blades, first.aero_model, common(first.settings), first.trim)
        if not same or not np.array_equal(p.omega_rad_s, first.omega_rad_s):
            raise InputError(f"cannot combine {p.label} with {first.label}: different configurations or settings")
    stacked = {name: np.concatenate([np.asarray(getattr(p, name)) for p in parts]) for name in _PER_OPERATING_POINT}
    fallbacks = [p.settings["fast_fallback"] for p in parts if "fast_fallback" in p.settings]
    settings = dict(common(first.settings), **({"fast_fallback": "; ".join(fallbacks)} if fallbacks else {}))
    return replace(first, **stacked, settings=settings, inputs_sha256=inputs_sha256)
