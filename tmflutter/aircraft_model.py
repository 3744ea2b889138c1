"""An aircraft in modal coordinates (SPEC §6.2): the data type that the aircraft builder, the model
files and the flutter analysis hand each other (numpy only).

Axes of the structural and aerodynamic model: x aft, y right, z up.  The propeller's hub frame is
x forward, y right, z down, so hub motion is ``HUB_FROM_MODEL`` = diag(−1, 1, −1, −1, 1, −1) times
the motion of the hub node in model axes (rotations transform like translations under this proper
rotation).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

HUB_FROM_MODEL = np.diag([-1.0, 1.0, -1.0, -1.0, 1.0, -1.0])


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
        The parameter file the model was built from.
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

    def surfaces(self) -> GeneralizedAerodynamics:
        return GeneralizedAerodynamics(self.k_red, self.Q_gen, self.reference_chord_m, self.mach)
