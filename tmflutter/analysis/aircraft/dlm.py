"""Doublet-lattice aerodynamics of lifting surfaces (DLR's panelaero) and their generalized forces.

Axes of the aerodynamic model: x aft (along the free stream), y right, z up — panelaero's and
Nastran's.  A surface is a trapezoid split into panels; panelaero gives Q_jj(k) that maps the
normalwash w_j/U at each panel's three-quarter-chord point j to the pressure coefficient Δc_p, with
k = ω/U [1/m] (not the reduced frequency k_red = ω c_ref/(2U)).  The panel motion comes from the
structure by a beam spline (each aerodynamic point follows the beam axis rigidly, interpolated
between the two nearest nodes), and

    Q_hh(k_red) = Φ_lhᵀ Nᵀ A Q_jj [D_1 + i k_red/(c_ref/2) D_2],

with D_1 the normalwash of the panel rotations (θ_y: +1 in z, θ_z: −1 in y) and D_2 = −N·Φ_jh that
of their translations; the generalized aerodynamic force is q∞ Q_hh q.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...aircraft_model import GeneralizedAerodynamics
from ...errors import InputError


@dataclass(frozen=True)
class Surface:
    """A trapezoidal lifting surface.

    Parameters
    ----------
    name : str
    root_le, tip_le : (3,) float
        Leading-edge points of the root and tip chords [m].
    root_chord, tip_chord : float
        Chords along x [m].
    n_span, n_chord : int
        Panels along the span and the chord.
    beam : tuple of str
        The structural nodes, root to tip, the surface's aerodynamic points follow.
    """

    name: str
    root_le: tuple
    tip_le: tuple
    root_chord: float
    tip_chord: float
    n_span: int
    n_chord: int
    beam: tuple


def aerogrid(surfaces: list[Surface]) -> dict:
    """panelaero's panel description of the surfaces, with the surface each panel belongs to."""
    keys = ("offset_l", "offset_k", "offset_j", "offset_P1", "offset_P3", "N", "A", "l")
    out = {k: [] for k in keys}
    owner = []
    for s_index, s in enumerate(surfaces):
        r, t = np.asarray(s.root_le, float), np.asarray(s.tip_le, float)
        ex = np.array([1.0, 0.0, 0.0])
        for i in range(s.n_span):
            eta0, eta1 = i / s.n_span, (i + 1) / s.n_span
            le0, le1 = r + eta0 * (t - r), r + eta1 * (t - r)
            c0 = s.root_chord + eta0 * (s.tip_chord - s.root_chord)
            c1 = s.root_chord + eta1 * (s.tip_chord - s.root_chord)
            for j in range(s.n_chord):
                x0, x1 = j / s.n_chord, (j + 1) / s.n_chord
                p1, p2 = le0 + x0 * c0 * ex, le0 + x1 * c0 * ex
                p4, p3 = le1 + x0 * c1 * ex, le1 + x1 * c1 * ex
                l1, l2, b1 = p2 - p1, p3 - p4, p4 - p1
                lm, bm = 0.5 * (l1 + l2), 0.5 * (b1 + (p3 - p2))
                normal = np.cross(l1, b1)
                out["N"].append(normal / np.linalg.norm(normal))
                out["A"].append(np.linalg.norm(np.cross(lm, bm)))
                out["l"].append(lm[0])
                out["offset_l"].append(p1 + 0.25 * lm + 0.5 * b1)
                out["offset_k"].append(p1 + 0.50 * lm + 0.5 * b1)
                out["offset_j"].append(p1 + 0.75 * lm + 0.5 * b1)
                out["offset_P1"].append(p1 + 0.25 * l1)
                out["offset_P3"].append(p4 + 0.25 * l2)
                owner.append(s_index)
    grid = {k: np.array(v) for k, v in out.items()}
    grid["n"] = len(owner)
    grid["surface"] = np.array(owner)
    return grid


def qjj(grid: dict, mach: float, k_red: np.ndarray, c_ref: float, xz_symmetry: bool = False) -> np.ndarray:
    """Q_jj at the reduced frequencies k_red = ω c_ref/(2U): (n_k, n, n) complex.  ``xz_symmetry``
    mirrors the panels about y = 0 (a half model: the root is a plane of symmetry, as for a wing
    mounted on a wall or a symmetric aircraft in symmetric motion)."""
    import logging

    from panelaero import DLM
    panel = {k: v for k, v in grid.items() if k != "surface"}
    k = np.asarray(k_red, dtype=float) / (0.5 * c_ref)  # panelaero's k = ω/U
    # panelaero warns of "flipped panels" for the mirror images it makes itself: not ours to fix
    logging.disable(logging.WARNING)
    try:
        return DLM.calc_Qjjs(panel, np.array([mach]), k, xz_symmetry=xz_symmetry)[0]
    finally:
        logging.disable(logging.NOTSET)


def beam_spline(points: np.ndarray, node_positions: np.ndarray, node_shapes: list[np.ndarray]) -> np.ndarray:
    """6-DOF motion (n_points, 6, n_modes) of points attached rigidly to a beam through the given
    nodes (root to tip): the nodes' motion is interpolated linearly along the beam axis at each
    point's projection, then carried to the point by the rigid offset (u_P = u + θ × r)."""
    X = np.asarray(node_positions, float)
    seg = np.diff(X, axis=0)
    out = np.zeros((len(points), 6, node_shapes[0].shape[1]))
    for p_index, P in enumerate(points):
        # nearest segment by projection
        best = None
        for i, d in enumerate(seg):
            s = np.clip(np.dot(P - X[i], d) / np.dot(d, d), 0.0, 1.0)
            dist = np.linalg.norm(P - (X[i] + s * d))
            if best is None or dist < best[0] - 1e-12:
                best = (dist, i, s)
        _, i, s = best
        base = X[i] + s * seg[i]
        phi = (1 - s) * node_shapes[i] + s * node_shapes[i + 1]
        r = P - base
        out[p_index, :3] = phi[:3] + np.cross(phi[3:].T, r).T
        out[p_index, 3:] = phi[3:]
    return out


def generalized_aerodynamics(surfaces: list[Surface], node_positions: dict, node_shapes: dict, mach: float,
                             k_red: np.ndarray, c_ref: float, grid: dict | None = None,
                             Q_jj: np.ndarray | None = None, xz_symmetry: bool = False) -> GeneralizedAerodynamics:
    """Q_hh(k_red) of the surfaces for the modes ``node_shapes`` (name → (6, n_modes))."""
    k_red = np.asarray(k_red, float)
    if k_red[0] != 0.0 or np.any(np.diff(k_red) <= 0):
        raise InputError("the reduced frequencies must start at 0 and increase")
    grid = aerogrid(surfaces) if grid is None else grid
    Q_jj = qjj(grid, mach, k_red, c_ref, xz_symmetry) if Q_jj is None else Q_jj
    n = grid["n"]
    n_modes = next(iter(node_shapes.values())).shape[1]
    phi_j = np.zeros((n, 6, n_modes))
    phi_l = np.zeros((n, 6, n_modes))
    for s_index, s in enumerate(surfaces):
        mine = grid["surface"] == s_index
        X = np.array([node_positions[b] for b in s.beam])
        shapes = [node_shapes[b] for b in s.beam]
        phi_j[mine] = beam_spline(grid["offset_j"][mine], X, shapes)
        phi_l[mine] = beam_spline(grid["offset_l"][mine], X, shapes)
    N = grid["N"]
    # normalwash per mode: rotations (θ_y → +z, θ_z → −y) and translations (−N·u)
    rot = np.stack([np.zeros((n, n_modes)), -phi_j[:, 5], phi_j[:, 4]], axis=1)
    D1 = np.einsum("pc,pcm->pm", N, rot)
    D2 = -np.einsum("pc,pcm->pm", N, phi_j[:, :3])
    force = np.einsum("pc,pcm->pm", N, phi_l[:, :3]) * grid["A"][:, None]  # Φ_lhᵀ Nᵀ A
    Q_hh = np.array([force.T @ Qk @ (D1 + 1j * k / (0.5 * c_ref) * D2) for Qk, k in zip(Q_jj, k_red)])
    return GeneralizedAerodynamics(k_red, Q_hh, c_ref, mach)
