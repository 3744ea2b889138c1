"""Induced inflow of the ``unsteady-inflow`` aerodynamic model (docs/operating-points.md).

Steady part: blade-element momentum theory per annulus, axial induction only (no swirl), with
Prandtl's tip and hub loss factors.  The annulus of a strip (radius r, width dr) carrying the
axial force of its N blade sections dT satisfies

    dT = 4π r ρ F v (V + v) dr,      F = (2/π)² arccos(e^−f_tip) arccos(e^−f_hub),
    f_tip = N (R − r) / (2 r sin φ),  f_hub = N (r − r_hub) / (2 r_hub sin φ),  tan φ = (V + v) / (Ω r),

with v the induced velocity along the shaft (positive: more air through the disc, a thrusting
rotor), r_hub the blade root.  The solution is found on the MuJoCo model itself, so the section
loads are the simulation's own (elastic and flapping equilibria included).

Dynamic part: Pitt–Peters' three states about that steady solution (axial flight), the induced
velocity at a point (y, z) of the disc (nacelle axes, from the hub centre)

    v = v_steady(r) + v_0 + (v_y y + v_z z) / R,

driven by the perturbations of the thrust T and of its first moments S_y = Σ y dT, S_z = Σ z dT:

    M_0 ρ A R v̇_0 + 2 ρ A V_m v_0 = T − T_trim,     M_h ρ A R² v̇_y + ½ ρ A R V_m v_y = S_y  (z alike),

with M_0 = 8/(3π), M_h = 16/(45π) (the apparent masses of the impermeable disc), A = πR² and the
mass-flow parameter V_m = V + 2 v̄ of axial flight (v̄ the momentum inflow of the trimmed thrust,
T_trim = 2 ρ A v̄ (V + v̄)).  The quasi-steady limit of the harmonic equations is the annulus
momentum balance of a linear loading.  The states are integrated in the kernel every step, exactly
for loads held over the step.  Left out: swirl, and the skewed-wake coupling of Pitt–Peters' L
matrix (L₁₃ ∝ tan χ/2): a hub pitch θ skews the wake of a thrusting rotor by χ ≈ Vθ/(V + v̄), so the
uniform state would add a fore-aft gradient of the order of v̄ χ (a few per cent of the harmonic
response at G5's 1 MW, nothing at windmilling).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import TrimError
from .kernels import (E_C, E_N, INFLOW_STEADY, P_DECAY_0, P_DECAY_H, P_DISC_BODY, P_DT, P_FROZEN, P_GAIN_0,
                      P_GAIN_H, P_HUB_BODY, P_INFLOW, P_RADIUS, P_THRUST_TRIM, SHAFT)

PITT_PETERS_M0 = 8.0 / (3.0 * math.pi)
PITT_PETERS_MH = 16.0 / (45.0 * math.pi)


def prandtl_factor(r, radius_m: float, hub_radius_m: float, n_blades: int, phi) -> np.ndarray:
    """Prandtl's combined tip and hub loss factor F(r) at inflow angle φ [rad] (see the module)."""
    r = np.asarray(r, dtype=float)
    sin_phi = np.maximum(np.abs(np.sin(phi)), 1e-12)
    f_tip = 0.5 * n_blades * (radius_m - r) / (r * sin_phi)
    f_hub = 0.5 * n_blades * (r - hub_radius_m) / (hub_radius_m * sin_phi)
    return (2.0 / math.pi) ** 2 * np.arccos(np.exp(-f_tip)) * np.arccos(np.exp(-f_hub))


def momentum_inflow(thrust_N: float, airspeed_m_s: float, density_kg_m3: float, area_m2: float) -> float:
    """Uniform induced velocity v of an actuator disc, T = 2 ρ A v (V + v) [m/s]; raises
    ``TrimError`` in the turbulent-wake state (a windmilling disc braking the flow below V/2)."""
    disc = 0.25 * airspeed_m_s ** 2 + thrust_N / (2.0 * density_kg_m3 * area_m2)
    if disc < 0.0:
        raise TrimError(f"momentum theory has no solution for thrust {thrust_N:.5g} N at {airspeed_m_s:.4g} m/s: "
                        "the disc would brake the flow beyond half the airspeed (turbulent-wake state)")
    return -0.5 * airspeed_m_s + math.sqrt(disc)


@dataclass(frozen=True)
class Annuli:
    """The annuli of the sections: radius [m] and width [m] per section (the kernel's order), and
    the rotor's data that the momentum balance needs."""

    radius_m: np.ndarray
    width_m: np.ndarray
    n_blades: int
    rotor_radius_m: float
    hub_radius_m: float
    airspeed_m_s: float
    rotor_speed_rad_s: float
    density_kg_m3: float
    losses: bool = True

    def loss_factor(self, v: np.ndarray) -> np.ndarray:
        if not self.losses:
            return np.ones_like(self.radius_m)
        phi = np.arctan2(self.airspeed_m_s + v, self.rotor_speed_rad_s * self.radius_m)
        return prandtl_factor(self.radius_m, self.rotor_radius_m, self.hub_radius_m, self.n_blades, phi)

    def momentum_force(self, v: np.ndarray) -> np.ndarray:
        """One section's share (of N) of its annulus' momentum thrust at induced velocity v [N]."""
        return (4.0 * math.pi * self.radius_m * self.density_kg_m3 * self.loss_factor(v) * v
                * (self.airspeed_m_s + v) * self.width_m / self.n_blades)


def section_axial_forces(section_columns: np.ndarray, work: np.ndarray) -> np.ndarray:
    """Axial (along-shaft, forward) force of each section [N] from the kernel's last loads (work
    rows 0–1) and the shaft axis it left in its work rows (inflow on)."""
    sec = section_columns
    e_c = sum(sec[E_C + j] * work[SHAFT + j] for j in range(3))
    e_n = sum(sec[E_N + j] * work[SHAFT + j] for j in range(3))
    return work[0] * e_c + work[1] * e_n


def solve_steady_inflow(axial_forces, annuli: Annuli, start: np.ndarray | None = None,
                        tolerance_m_s: float = 1e-10, max_iterations: int = 60) -> np.ndarray:
    """The induced velocities v (per section) at which each section's axial force
    ``axial_forces(v)`` equals its share of the annulus momentum thrust (Newton's method on the
    diagonal: a section's load depends on its own inflow, for elastic blades nearly so).
    Raises ``TrimError`` if it does not converge."""
    v = np.zeros_like(annuli.radius_m) if start is None else np.array(start, dtype=float)
    step = 1e-4 * max(1.0, annuli.airspeed_m_s)
    slope = None
    for iteration in range(max_iterations):
        f = axial_forces(v)
        residual = f - annuli.momentum_force(v)
        if iteration < 3 or slope is None:  # the slope from the first iterations, then held (chord Newton)
            f_up = axial_forces(v + step)
            slope = (f_up - f) / step - (annuli.momentum_force(v + step) - annuli.momentum_force(v)) / step
        if not np.all(np.isfinite(residual)) or np.any(slope == 0.0):
            break
        delta = -residual / slope
        # no step into the turbulent-wake state (v below −V/2) or beyond the airspeed's scale
        limit = 0.5 * max(annuli.airspeed_m_s, 1.0)
        delta = np.clip(delta, -limit, limit)
        v = np.maximum(v + delta, -0.49 * annuli.airspeed_m_s)
        if np.max(np.abs(delta)) <= tolerance_m_s * max(1.0, annuli.airspeed_m_s):
            return v
    raise TrimError("the blade-element momentum inflow did not converge "
                    f"(last correction {np.max(np.abs(delta)) if 'delta' in locals() else math.nan:.3g} m/s)")


@dataclass(frozen=True)
class SteadyInflow:
    """The trimmed induced inflow: per-section steady velocity [m/s] (kernel order), the kernel's
    aerodynamic thrust there [N] (the Pitt–Peters states are perturbations of it), and the
    momentum mean v̄ [m/s] of that thrust over the disc."""

    velocity_m_s: np.ndarray
    thrust_N: float
    mean_m_s: float


def pitt_peters_time_constants(radius_m: float, mass_flow_speed_m_s: float) -> tuple[float, float]:
    """Time constants of the uniform and the harmonic Pitt–Peters states without the blades'
    feedback [s]: M_0 R / (2 V_m) and 2 M_h R / V_m."""
    return (PITT_PETERS_M0 * radius_m / (2.0 * mass_flow_speed_m_s),
            2.0 * PITT_PETERS_MH * radius_m / mass_flow_speed_m_s)


def set_inflow(params: np.ndarray, state: np.ndarray, inflow: np.ndarray, radius_m: float, density_kg_m3: float,
               airspeed_m_s: float, hub_body: int, disc_body: int, thrust_trim_N: float = 0.0,
               mean_m_s: float = 0.0, frozen: bool = True) -> None:
    """Switch the kernel's induced inflow on: steady velocities per section into ``state``, the
    Pitt–Peters gains and decays at ``params``' time step into ``params`` (states at zero)."""
    state[INFLOW_STEADY] = inflow
    params[P_INFLOW] = 1.0
    params[P_FROZEN] = 1.0 if frozen else 0.0
    params[P_HUB_BODY], params[P_DISC_BODY] = hub_body, disc_body
    params[P_RADIUS] = radius_m
    area = math.pi * radius_m ** 2
    v_m = airspeed_m_s + 2.0 * mean_m_s
    if v_m <= 0.0:
        raise TrimError(f"the mass-flow speed V + 2 v = {v_m:.4g} m/s is not positive: Pitt–Peters inflow needs "
                        "axial flow through the disc")
    tau_0, tau_h = pitt_peters_time_constants(radius_m, v_m)
    dt = params[P_DT]
    params[P_GAIN_0] = 1.0 / (2.0 * density_kg_m3 * area * v_m)
    params[P_GAIN_H] = 2.0 / (density_kg_m3 * area * radius_m * v_m)
    params[P_DECAY_0], params[P_DECAY_H] = math.exp(-dt / tau_0), math.exp(-dt / tau_h)
    params[P_THRUST_TRIM] = thrust_trim_N
