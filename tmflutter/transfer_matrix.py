"""The identified hub transfer matrices H(iω) of one propeller configuration: the data type that
identification, the HDF5 files, the derivatives, the pylon and aircraft analyses and the study
hand each other (numpy only)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from . import __version__
from .conventions import DOF_NAMES, LOAD_NAMES, configuration_label
from .derivatives import Derivatives, fit_derivatives
from .errors import InputError

# Self-check limits (issue 2): relative change of H with the second pulse amplitude, and the
# disagreement of the rotor symmetry pairs of the derivatives.
LINEARITY_LIMIT = 0.01
ISOTROPY_LIMIT = 0.02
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
        disagreement of the rotor symmetry pairs of the derivatives.
    settings : dict
        The identification settings used.
    software_version, created_utc, inputs_sha256 : str
        Provenance.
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

    load_names = LOAD_NAMES
    dof_names = DOF_NAMES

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


_PER_OPERATING_POINT = ("airspeed_m_s", "rotor_speed_rad_s", "density_kg_m3", "collective_rad", "thrust_N",
                        "torque_Nm", "H", "H_inertial", "linearity_error", "isotropy_error")


def combine_operating_points(parts: list[TransferMatrix], inputs_sha256: str) -> TransferMatrix:
    """One transfer matrix from identifications of the same configuration at single operating
    points (in the given order) — what ``identify`` returns for all of them at once; the rotor's
    inertia is the first part's, as ``identify`` takes the first operating point's."""
    if not parts:
        raise InputError("no transfer matrix to combine")
    first = parts[0]
    for p in parts[1:]:
        same = (p.propeller, p.variant, p.blades, p.aero_model, p.settings) == \
            (first.propeller, first.variant, first.blades, first.aero_model, first.settings)
        if not same or not np.array_equal(p.omega_rad_s, first.omega_rad_s):
            raise InputError(f"cannot combine {p.label} with {first.label}: different configurations or settings")
    stacked = {name: np.concatenate([np.asarray(getattr(p, name)) for p in parts]) for name in _PER_OPERATING_POINT}
    return replace(first, **stacked, inputs_sha256=inputs_sha256)
