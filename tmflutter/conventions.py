"""Frames, signs and names that every stage shares (docs/conventions.md#frames-signs-and-units and docs/cli.md), each written once.

Hub frame: x forward (against the free stream), y right, z down.  Hub motion is
[x, y, z, φ, θ, ψ], the loads that the propeller exerts on the nacelle [Fx, Fy, Fz, Mx, My, Mz].
A rotor turning clockwise seen from the front has the spin vector −Ω e_x.
"""

from __future__ import annotations

import re

import numpy as np

DOF_NAMES = ("x", "y", "z", "phi", "theta", "psi")
LOAD_NAMES = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
ROTATIONS = ("clockwise", "counterclockwise")
BLADE_MODELS = ("rigid", "elastic")
# Aerodynamic models (docs/theory.md#strip-theory, docs/operating-points.md#induced-inflow): the last adds induced inflow (steady BEM + Pitt–Peters) to
# the unsteady strip theory.
AERO_MODELS = ("quasi-steady", "unsteady", "unsteady-inflow")
# Trim kinds of an operating point (docs/operating-points.md) and the field of the target each takes.
TRIM_KINDS = ("windmilling", "collective", "thrust", "power")
TRIM_TARGET_FIELDS = {"collective": "collective_deg", "thrust": "thrust_N", "power": "shaft_power_W"}
# Hub types (docs/hubs.md#hub-types): blades clamped to the hub, a flap hinge per blade, a two-axis gimbal.
HUB_TYPES = ("rigid", "articulated", "gimbal")
# Names of propellers, variants and studies: they become file names and MJCF attributes.
NAME_PATTERN = re.compile(r"[A-Za-z0-9_.-]{1,64}")


def is_unsteady(aero_model: str) -> bool:
    """Whether the aerodynamic model lags the circulatory lift (Wagner) and adds apparent mass."""
    return aero_model != "quasi-steady"


def has_inflow(aero_model: str) -> bool:
    """Whether the aerodynamic model has induced inflow."""
    return aero_model == "unsteady-inflow"


def shaft_power(torque_Nm, rotor_speed_rad_s, spin: float):
    """Shaft power that drives the rotor [W] from the torque Mx it exerts on the nacelle [N m]: the
    aerodynamic torque on the rotor is Mx, the shaft supplies −Mx, at spin rate σΩ: P = −σ Ω Mx
    (positive: the engine drives the propeller; windmilling: zero)."""
    return -spin * rotor_speed_rad_s * torque_Nm


def spin_sign(rotation: str) -> float:
    """Sign σ of the spin vector along the hub x axis: −1 for a rotor turning clockwise seen from
    the front, +1 for counterclockwise."""
    return -1.0 if rotation == "clockwise" else 1.0


def angular_momentum(rotation: str, polar_inertia_kg_m2, rotor_speed_rad_s):
    """σ I_x Ω of a rotor about the hub x axis [kg m²/s] (σ = ``spin_sign``)."""
    return spin_sign(rotation) * polar_inertia_kg_m2 * rotor_speed_rad_s


def whirl_sense(theta, psi, spin: float) -> np.ndarray:
    """'forward' or 'backward' per complex amplitude of hub pitch θ and yaw ψ (arrays broadcast),
    None where the hub does not circle: the sense in which the hub's axis circles in the y–z plane
    (y ∝ ψ, z ∝ −θ), against the rotor's spin sign ``spin`` (``spin_sign``).  ⟨y ż − z ẏ⟩ ∝
    Im(Y conj Z) is the circling about +x."""
    sense = np.sign(np.imag(np.asarray(psi) * np.conj(-np.asarray(theta))))
    out = np.where(sense == spin, "forward", "backward").astype(object)
    out[sense == 0] = None
    return out


def configuration_label(propeller: str, variant: str, blades: str, aero_model: str) -> str:
    """The name of a propeller configuration in messages and plots, e.g. ``g5/nominal/rigid/unsteady``."""
    return f"{propeller}/{variant}/{blades}/{aero_model}"


def root_frequency_hz(p: np.ndarray) -> np.ndarray:
    """Frequency |Im p|/2π of roots p [Hz]."""
    return np.abs(p.imag) / (2 * np.pi)


def root_damping_ratio(p: np.ndarray) -> np.ndarray:
    """Damping ratio −Re p/|p| of roots p (positive: stable; docs/conventions.md#damping-conventions)."""
    return -p.real / np.maximum(np.abs(p), 1e-300)


# Damping conventions of outputs (docs/conventions.md#damping-conventions): tmflutter's ζ and Nastran's g, of opposite sign.
DAMPING_CONVENTIONS = {"zeta": "zeta = -Re p/|p| (positive: stable)",
                       "g": "g = 2 Re p/Im p (Nastran's; positive: unstable)"}


def nastran_g(p: np.ndarray) -> np.ndarray:
    """Nastran's structural-damping-like g = 2 Re p / Im p of roots p (upper half-plane taken;
    positive: unstable, the opposite sign of ``root_damping_ratio``)."""
    p = np.asarray(p, complex)
    return 2.0 * p.real / np.maximum(np.abs(p.imag), 1e-300)


def finite_or_none(x: float) -> float | None:
    """``x`` as a float for a JSON report, or None where it is nan or infinite (no root, no vertex)."""
    return float(x) if np.isfinite(x) else None
