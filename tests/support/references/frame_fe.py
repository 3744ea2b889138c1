"""A 3-D Euler–Bernoulli frame of straight two-node elements along a curved centreline, clamped at
its first node: the independent reference for the geometrically swept blade (its bending–torsion
coupling comes from the geometry alone).  Textbook element matrices (12 DOF: u, v, w, θx, θy, θz at
each node; consistent mass, the torsional inertia of the section included), assembled in global
axes x (span), y (chordwise, in the rotor plane), z (out of plane)."""

import numpy as np
import scipy.linalg


def _bending(EI: float, L: float, sign: float) -> np.ndarray:
    """(d1, θ1, d2, θ2) stiffness; ``sign`` −1 for the plane where θ = −dd/dx."""
    s = sign
    return EI / L**3 * np.array([[12, 6 * L * s, -12, 6 * L * s], [6 * L * s, 4 * L**2, -6 * L * s, 2 * L**2],
                                 [-12, -6 * L * s, 12, -6 * L * s], [6 * L * s, 2 * L**2, -6 * L * s, 4 * L**2]])


def _bending_mass(m: float, L: float, sign: float) -> np.ndarray:
    s = sign
    return m * L / 420 * np.array([[156, 22 * L * s, 54, -13 * L * s], [22 * L * s, 4 * L**2, 13 * L * s, -3 * L**2],
                                   [54, 13 * L * s, 156, -22 * L * s], [-13 * L * s, -3 * L**2, -22 * L * s, 4 * L**2]])


def _place(target: np.ndarray, block: np.ndarray, dofs) -> None:
    target[np.ix_(dofs, dofs)] += block


def element_matrices(L: float, EA: float, GJ: float, EI_y: float, EI_z: float, m: float, polar: float):
    """Local 12 × 12 stiffness and mass: axial, torsion, bending in x–y (about z, EI_z) and in x–z
    (about y, EI_y); ``m`` mass and ``polar`` torsional inertia per length."""
    K, M = np.zeros((12, 12)), np.zeros((12, 12))
    bar = np.array([[1.0, -1.0], [-1.0, 1.0]])
    lumped = np.array([[2.0, 1.0], [1.0, 2.0]]) / 6.0
    _place(K, EA / L * bar, [0, 6])
    _place(M, m * L * lumped, [0, 6])
    _place(K, GJ / L * bar, [3, 9])
    _place(M, polar * L * lumped, [3, 9])
    _place(K, _bending(EI_z, L, 1.0), [1, 5, 7, 11])
    _place(M, _bending_mass(m, L, 1.0), [1, 5, 7, 11])
    _place(K, _bending(EI_y, L, -1.0), [2, 4, 8, 10])
    _place(M, _bending_mass(m, L, -1.0), [2, 4, 8, 10])
    return K, M


def frame_frequencies_hz(points: np.ndarray, EI_oop, EI_ip, GJ, mass, polar, n_modes: int = 6) -> np.ndarray:
    """Lowest natural frequencies [Hz] of the frame through ``points`` (n, 3), clamped at the first.

    Properties are callables of the radius x [m] taken at each element's midpoint; ``mass`` is per
    metre of radius (the element's mass m Δx, spread over its length), EI_oop bends out of plane
    (about the element's in-plane normal), EI_ip in plane.
    """
    n = len(points)
    K, M = np.zeros((6 * n, 6 * n)), np.zeros((6 * n, 6 * n))
    for e in range(n - 1):
        a, b = points[e], points[e + 1]
        d = b - a
        L = float(np.linalg.norm(d))
        ex = d / L
        ez = np.array([0.0, 0.0, 1.0])
        ez = ez - ex * (ez @ ex)
        ez /= np.linalg.norm(ez)
        ey = np.cross(ez, ex)
        R = np.vstack([ex, ey, ez])
        T = scipy.linalg.block_diag(R, R, R, R)
        x = 0.5 * (a[0] + b[0])
        dx = b[0] - a[0]
        EA = 100.0 * float(EI_ip(x)) / L**2  # inextensible next to bending, and K still well conditioned
        k, m = element_matrices(L, EA, float(GJ(x)), float(EI_oop(x)), float(EI_ip(x)), float(mass(x)) * dx / L,
                                float(polar(x)) * dx / L)
        dofs = list(range(6 * e, 6 * e + 12))
        _place(K, T.T @ k @ T, dofs)
        _place(M, T.T @ m @ T, dofs)
    free = slice(6, None)
    w2 = scipy.linalg.eigh(K[free, free], M[free, free], eigvals_only=True, subset_by_index=[0, n_modes - 1])
    return np.sqrt(np.maximum(w2, 0.0)) / (2 * np.pi)
