"""Strip-theory blade aerodynamics: a fast kernel for the simulation loop and a plain reference.

Conventions (docs/models.md#g5-the-reference-propeller).  A section has a chord vector e_c (pointing to the leading edge), a normal
e_n (lift is positive along e_n at positive angle of attack) and a span vector e_s = e_c × e_n.
The relative air velocity W = v_air − v(P) is taken at the three-quarter-chord point P and projected
on the section plane (the spanwise part is dropped).  With W_c = W·e_c and W_n = W·e_n,

    α = atan2(W_n, −W_c),       q = ½ ρ (W_c² + W_n²),

lift q c CL acts at the quarter chord perpendicular to W (along Ŵ × e_s), drag q c CD along W,
and the moment q c² CM about the quarter chord along e_s (nose up).

``quasi-steady``: CL = CL0 + CLa α, CM = CMa α with the instantaneous α.
``unsteady``: the circulatory angle lags through Wagner's function in the three-state form

    α_eff = (1 − ΣA_i) α + Σ x_i,     ẋ_i = λ_i (A_i α − x_i),   λ_i = B_i U / b,

(b the half chord), integrated exactly for α linear over a step; the non-circulatory terms of
Theodorsen's theory are added about the quarter chord:

    L_nc = π ρ b² ẇ_mid,     M_nc = −π ρ b³ (½ ẇ_mid + ½ U α̇ + b α̈ / 8),

with w_mid = W_n at mid-chord and α̇ = ω·e_s the section's pitch rate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import hankel2

from .kernels import (A_C, A_N, ALPHA_DOT_PREV, ALPHA_PREV, CD0, CHORD, CL0, CLA, CMA, DECAY_1, E_C, E_N,  # noqa: F401
                      E_S, INFLOW_STEADY, N_COLUMNS, N_PARAMS, N_STATES, N_WORK, P_34, P_DISC_BODY, P_DT, P_FROZEN,
                      P_HUB_BODY, P_INFLOW, P_MID, P_QC, P_RADIUS, P_RHO, P_THRUST, P_UNSTEADY, P_V0, P_V_AIR, RAMP_1,
                      W_MID_PREV, WAGNER_A, WAGNER_B, WIDTH, X_1, apply_aero_loads, fast_atan2, init_aero_state)


def theodorsen(k: np.ndarray | float) -> np.ndarray:
    """Theodorsen's function C(k) = H1⁽²⁾(k) / (H1⁽²⁾(k) + i H0⁽²⁾(k)), exact (k > 0)."""
    k = np.asarray(k, dtype=float)
    h1, h0 = hankel2(1, k), hankel2(0, k)
    return h1 / (h1 + 1j * h0)


def wagner_approximation(k: np.ndarray | float) -> np.ndarray:
    """C(k) of the three-state Wagner approximation used by the ``unsteady`` model."""
    p = 1j * np.asarray(k, dtype=float)[..., None]
    return 1.0 - np.sum(WAGNER_A * p / (p + WAGNER_B), axis=-1)


@dataclass(frozen=True)
class SectionTable:
    """Aerodynamic sections attached to MuJoCo bodies.

    Parameters
    ----------
    body : (n_sec,) int
        MuJoCo body id that carries each section; sections of one body are contiguous.
    table : (n_sec, N_COLUMNS) float
        Geometry (in the body frame, [m]), chord [m], strip width [m] and polar of each section.
    radius_m : (n_sec,) float
        Radius of the section's quarter chord in the undeformed rotor [m] (for plots and checks).
    blade : (n_sec,) int
        Blade index of each section.
    """

    body: np.ndarray
    table: np.ndarray
    radius_m: np.ndarray
    blade: np.ndarray

    @property
    def n_sections(self) -> int:
        return len(self.body)

    def body_ranges(self) -> tuple[np.ndarray, np.ndarray]:
        """The distinct bodies, in order, and the start index of each body's sections (n_b + 1)."""
        change = np.flatnonzero(np.diff(self.body)) + 1
        starts = np.concatenate([[0], change, [len(self.body)]]).astype(np.int64)
        return self.body[starts[:-1]].astype(np.int64), starts

    def new_state(self) -> np.ndarray:
        """Unsteady section states, (N_STATES, n_sec)."""
        return np.zeros((N_STATES, self.n_sections))

    def new_work(self) -> np.ndarray:
        """Scratch for the kernel, (N_WORK, n_sec)."""
        return np.zeros((N_WORK, self.n_sections))

    @property
    def columns(self) -> np.ndarray:
        """The table transposed, (N_COLUMNS, n_sec), the layout the kernel reads."""
        return np.ascontiguousarray(self.table.T)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    # np.cross costs ~0.1 ms per pair of 3-vectors; the tables are built from thousands of them
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def section_row(p_qc, e_c, e_n, chord, width, cl0, cla, cma, cd0) -> np.ndarray:
    """One row of the section table from the quarter-chord point and the chord and normal
    vectors in the body frame; the three-quarter-chord and mid-chord points follow."""
    p_qc, e_c, e_n = (np.asarray(v, dtype=float) for v in (p_qc, e_c, e_n))
    p_34 = p_qc - 0.5 * chord * e_c
    p_mid = p_qc - 0.25 * chord * e_c
    row = np.zeros(N_COLUMNS)
    for col, vec in ((E_C, e_c), (E_N, e_n), (E_S, _cross(e_c, e_n)), (A_C, _cross(p_34, e_c)),
                     (A_N, _cross(p_34, e_n)), (P_QC, p_qc), (P_34, p_34), (P_MID, p_mid)):
        row[col:col + 3] = vec
    row[CHORD], row[WIDTH] = chord, width
    row[CL0], row[CLA], row[CMA], row[CD0] = cl0, cla, cma, cd0
    return row


def kernel_params(rho: float, v_air: np.ndarray, dt: float, unsteady: bool) -> np.ndarray:
    """Parameters of the kernel: density [kg/m³], air velocity (world) [m/s], step [s], model;
    no induced inflow (``inflow.inflow_params`` adds it)."""
    p = np.zeros(N_PARAMS)
    p[P_RHO] = rho
    p[P_V_AIR:P_V_AIR + 3] = v_air
    p[P_DT] = dt
    p[P_UNSTEADY] = 1.0 if unsteady else 0.0
    return p


# --------------------------------------------------------------------------------------------
# Plain reference implementation (quasi-steady), world frame, one section at a time.

def quasi_steady_section_loads(p_qc, e_c, e_n, chord, width, polar, rho, v_air, velocity_at):
    """Quasi-steady strip-theory loads of one section, written plainly for checking the kernel.

    Parameters
    ----------
    p_qc, e_c, e_n : (3,) float
        Quarter-chord point [m], chord (to the leading edge) and normal unit vectors, world frame.
    chord, width : float
        Chord and strip width [m].
    polar : dict
        ``CL0``, ``CLa``, ``CMa``, ``CD0`` of the section.
    rho : float
        Air density [kg/m³].
    v_air : (3,) float
        Air velocity [m/s], world frame.
    velocity_at : callable
        ``velocity_at(point) -> (3,)``: velocity of a point of the section's body [m/s].

    Returns
    -------
    force : (3,) float
        Force on the section [N], acting at the quarter chord.
    moment : (3,) float
        Moment about the quarter chord [N m].
    """
    e_c = np.asarray(e_c, float) / np.linalg.norm(e_c)
    e_n = np.asarray(e_n, float) / np.linalg.norm(e_n)
    e_s = np.cross(e_c, e_n)
    p_34 = np.asarray(p_qc, float) - 0.5 * chord * e_c
    w = np.asarray(v_air, float) - velocity_at(p_34)
    w_plane = w - np.dot(w, e_s) * e_s
    speed = np.linalg.norm(w_plane)
    # angle between the oncoming flow (−W) and the chord, positive when the flow hits from below
    alpha = np.arctan2(np.dot(w_plane, e_n), np.dot(-w_plane, e_c))
    q = 0.5 * rho * speed**2
    w_hat = w_plane / speed
    cl = polar["CL0"] + polar["CLa"] * alpha
    lift = q * chord * width * cl * np.cross(w_hat, e_s)
    drag = q * chord * width * polar["CD0"] * w_hat
    moment = q * chord**2 * width * polar["CMa"] * alpha * e_s
    return lift + drag, moment
