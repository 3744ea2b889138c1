"""An aircraft in modal coordinates (docs/models.md#the-generic-twin-turboprop): the data type that the aircraft builder, the model
files and the flutter analysis hand each other (numpy only).

Axes of the structural and aerodynamic model: x aft, y right, z up.  The propeller's hub frame is
x forward, y right, z down, so hub motion is ``HUB_FROM_MODEL`` = diag(−1, 1, −1, −1, 1, −1) times
the motion of the hub node in model axes (rotations transform like translations under this proper
rotation).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np

from .errors import InputError

HUB_FROM_MODEL = np.diag([-1.0, 1.0, -1.0, -1.0, 1.0, -1.0])
# Generalized forces per unit q∞ [m² per (unit modal coordinate)²], hub shapes and gyroscopic terms
# of mass-normalized modes scale as area/mass, 1/√mass, h/mass: a kilogram model aircraft stays far
# below these (the generic turboprop: 1.7, 0.05, 3.8).
Q_GEN_LIMIT, HUB_SHAPE_LIMIT, GYROSCOPIC_LIMIT = 1e6, 1e3, 1e9
RIGID_BODY_HZ = 0.05  # the builder's threshold between rigid-body and elastic modes


def _is_real(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def _real_array(values, name: str, ndim: int) -> np.ndarray:
    """A finite real array of ``ndim`` dimensions, or an ``InputError`` naming ``name``."""
    a = np.asarray(values)
    if a.ndim != ndim or a.dtype.kind not in "fi" or not np.all(np.isfinite(a)):
        raise InputError(f"{name} must be a finite real array of {ndim} dimension(s)")
    return a.astype(float)


@dataclass(frozen=True)
class GeneralizedAerodynamics:
    """Tabulated generalized aerodynamic forces: q∞ Q_hh(k_red) q is the aerodynamic load vector.

    Parameters
    ----------
    k_red : (n_k,) float
        Reduced frequencies ω c_ref/(2U), from 0.
    Q_hh : (n_k, n_modes, n_modes) complex
    c_ref : float
        Reference chord [m].
    mach : float
    """

    k_red: np.ndarray
    Q_hh: np.ndarray
    c_ref: float
    mach: float


@dataclass(frozen=True)
class AircraftModel:
    """A free-flying aircraft in modal coordinates.

    Parameters
    ----------
    name : str
    frequency_hz : (n,) float
        In-vacuo frequencies [Hz] (six rigid-body modes first, ≈ 0).
    labels : tuple of str
        Mode names ("rigid 1", "sym wing bending 1", "antisym engine yaw", …).
    rigid : (n,) bool
    damping_ratio : (n,) float
        Structural damping ratio of each mode.
    k_red : (n_k,) float
    Q_gen : (n_k, n, n) complex
        Generalized aerodynamic forces per unit q∞ of the lifting surfaces.
    reference_chord_m, mach : float
    hub_names : tuple of str
    hub_shapes : (n_hubs, 6, n) float
        Mode shapes at each propeller hub in the hub frame [m, rad per unit modal coordinate].
    gyroscopic : (n, n) float
        Σ_hubs Φᵀ G Φ of the turning rotors (G: σ I_x Ω coupling of hub pitch and yaw), a skew
        matrix that the flutter equation adds to the damping: part of the structure, present with
        and without propeller aerodynamics.
    rotor_angular_momentum : float
        σ I_x Ω of each rotor [kg m²/s] (sign: the rotation sense about the hub x axis).
    parameters : str
        The parameter file the model was built from (or the import file it was read by).
    damping_matrix : (n, n) float, optional
        Structural damping matrix of the mass-normalized modes [1/s], where it is not diagonal (an
        imported model's BHH); its diagonal is 2 ζ ω of ``damping_ratio``.  None: diag(2 ζ ω).
    """

    name: str
    frequency_hz: np.ndarray
    labels: tuple
    rigid: np.ndarray
    damping_ratio: np.ndarray
    k_red: np.ndarray
    Q_gen: np.ndarray
    reference_chord_m: float
    mach: float
    hub_names: tuple
    hub_shapes: np.ndarray
    gyroscopic: np.ndarray
    rotor_angular_momentum: float
    parameters: str = ""
    damping_matrix: np.ndarray | None = None

    def __post_init__(self):
        """Every field against the rules the builder writes it by (whether built or read)."""
        if not (isinstance(self.name, str) and self.name.isprintable() and 0 < len(self.name) <= 200):
            raise InputError(f"name must be one line of text, got {self.name!r}"[:120])
        f = _real_array(self.frequency_hz, "frequency_hz", 1)
        n = len(f)
        if n < 1 or np.any(f < 0.0) or np.any(f > 1e5):
            raise InputError("frequency_hz must hold one or more frequencies in [0, 1e5] Hz")
        if len(self.labels) != n or not all(isinstance(x, str) and x.isprintable() for x in self.labels):
            raise InputError(f"labels must be {n} lines of text, one per mode")
        rigid = np.asarray(self.rigid)
        if rigid.shape != (n,) or rigid.dtype != bool:
            raise InputError(f"rigid must be {n} booleans, one per mode")
        if np.all(rigid):
            raise InputError("the model has no elastic mode (every mode is marked rigid)")
        if np.any(rigid != (f < RIGID_BODY_HZ)):
            raise InputError(f"rigid must mark exactly the modes below {RIGID_BODY_HZ:g} Hz (rigid-body), and only them")
        zeta = _real_array(self.damping_ratio, "damping_ratio", 1)
        if zeta.shape != (n,) or np.any(zeta < 0.0) or np.any(zeta > 0.3):
            raise InputError(f"damping_ratio must be {n} numbers in [0, 0.3], one per mode")
        k = _real_array(self.k_red, "k_red", 1)
        if len(k) < 2 or k[0] != 0.0 or np.any(np.diff(k) <= 0.0):
            raise InputError("k_red must start at 0 and increase (at least two reduced frequencies)")
        Q = np.asarray(self.Q_gen)
        if Q.dtype.kind != "c" or Q.shape != (len(k), n, n) or not np.all(np.isfinite(Q)) or \
                np.max(np.abs(Q), initial=0.0) > Q_GEN_LIMIT:
            raise InputError(f"Q_gen must be a finite complex array of shape {(len(k), n, n)}, entries below "
                             f"{Q_GEN_LIMIT:g}")
        c, mach = self.reference_chord_m, self.mach
        if not (_is_real(c) and 1e-3 <= c <= 100.0):
            raise InputError(f"reference_chord_m must be a number in [0.001, 100] m, got {c!r}")
        if not (_is_real(mach) and 0.0 <= mach < 0.9):
            raise InputError(f"mach must be a number in [0, 0.9), got {mach!r}")
        names = self.hub_names
        if not names or not all(isinstance(x, str) and x.isprintable() for x in names) or len(set(names)) != len(names):
            raise InputError("hub_names must name one or more hubs, each once")
        shapes = _real_array(self.hub_shapes, "hub_shapes", 3)
        if shapes.shape != (len(names), 6, n) or np.max(np.abs(shapes), initial=0.0) > HUB_SHAPE_LIMIT:
            raise InputError(f"hub_shapes must have shape {(len(names), 6, n)}, entries below {HUB_SHAPE_LIMIT:g}")
        still = [name for name, phi in zip(names, shapes) if not np.any(phi[:, ~rigid])]
        if still:
            raise InputError(f"hub {still[0]} does not move in any elastic mode (its hub_shapes are zero)")
        G = _real_array(self.gyroscopic, "gyroscopic", 2)
        if np.max(np.abs(G), initial=0.0) > GYROSCOPIC_LIMIT:
            raise InputError(f"the gyroscopic matrix G_gen holds entries beyond {GYROSCOPIC_LIMIT:g}")
        if G.shape != (n, n) or np.max(np.abs(G + G.T), initial=0.0) > 1e-9 * max(np.max(np.abs(G), initial=0.0), 1.0):
            raise InputError(f"the gyroscopic matrix G_gen must be skew ({n} × {n})")
        h = self.rotor_angular_momentum
        if not (_is_real(h) and math.isfinite(h) and 0.0 < abs(h) < 1e9):
            raise InputError(f"rotor_angular_momentum_kg_m2_s must be a non-zero number (σ I_x Ω), got {h!r}")
        if not isinstance(self.parameters, str):
            raise InputError("parameters_toml must be text")
        if self.damping_matrix is not None:
            Dm = _real_array(self.damping_matrix, "damping_matrix", 2)
            expected = np.where(rigid, Dm.diagonal() if Dm.shape == (n, n) else 0.0, 2 * zeta * self.omega_rad_s)
            if Dm.shape != (n, n) or not np.allclose(Dm.diagonal(), expected, rtol=1e-9, atol=1e-12):
                raise InputError(f"damping_matrix must be {n} × {n} with the diagonal 2 ζ ω of damping_ratio")

    @property
    def n_modes(self) -> int:
        return len(self.frequency_hz)

    @property
    def spin_sign(self) -> float:
        """Sign of the rotors' spin along the hub x axis (−1: clockwise seen from the front)."""
        return float(np.sign(self.rotor_angular_momentum))

    @property
    def omega_rad_s(self) -> np.ndarray:
        return 2 * math.pi * self.frequency_hz

    @property
    def structural_damping(self) -> np.ndarray:
        """The (n, n) structural damping of the modes [1/s]."""
        if self.damping_matrix is not None:
            return np.asarray(self.damping_matrix, float)
        return np.diag(2 * self.damping_ratio * self.omega_rad_s)

    def surfaces(self) -> GeneralizedAerodynamics:
        return GeneralizedAerodynamics(self.k_red, self.Q_gen, self.reference_chord_m, self.mach)
