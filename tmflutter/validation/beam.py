"""Finite-element beam of a cantilevered blade: the independent reference for the MuJoCo blade.

Euler–Bernoulli bending with cubic Hermite elements and consistent mass, optionally stiffened by
the centrifugal tension T(r) = Ω² ∫_r^R m ρ dρ of a blade turning at Ω (geometric stiffness
∫ T w'² dr; in-plane bending also softens by −Ω² m w²), and St-Venant torsion with linear
elements.  Properties vary along the span and are integrated by Gauss quadrature.  Used to choose
G5's stiffness distributions and to check the lumped MuJoCo blade in the tests.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
import scipy.linalg

Profile = Callable[[np.ndarray], np.ndarray]


def _gauss(n: int = 6):
    return np.polynomial.legendre.leggauss(n)


def _hermite(xi: np.ndarray, h: float):
    """Cubic Hermite shape functions and their first and second derivatives in r, on ξ ∈ [0, 1]."""
    N = np.stack([1 - 3 * xi**2 + 2 * xi**3, h * (xi - 2 * xi**2 + xi**3), 3 * xi**2 - 2 * xi**3, h * (-xi**2 + xi**3)])
    dN = np.stack([-6 * xi + 6 * xi**2, h * (1 - 4 * xi + 3 * xi**2), 6 * xi - 6 * xi**2, h * (-2 * xi + 3 * xi**2)]) / h
    ddN = np.stack([-6 + 12 * xi, h * (-4 + 6 * xi), 6 - 12 * xi, h * (-2 + 6 * xi)]) / h**2
    return N, dN, ddN


def bending_frequencies_hz(r_root: float, r_tip: float, EI: Profile, mass: Profile, n_modes: int = 3,
                           rotor_speed_rad_s: float = 0.0, in_plane: bool = False, n_elements: int = 60) -> np.ndarray:
    """Natural frequencies [Hz] of a blade clamped at ``r_root`` (radius [m]) and free at ``r_tip``.

    Parameters
    ----------
    EI : callable
        Bending stiffness EI(r) [N m²].
    mass : callable
        Mass per length m(r) [kg/m].
    rotor_speed_rad_s : float
        Rotor speed Ω [rad/s] for centrifugal stiffening (the blade root sits at radius r_root).
    in_plane : bool
        In-plane (lag) bending: adds the centrifugal softening −Ω² ∫ m w² dr.
    """
    edges = np.linspace(r_root, r_tip, n_elements + 1)
    n_dof = 2 * (n_elements + 1)
    K = np.zeros((n_dof, n_dof))
    M = np.zeros((n_dof, n_dof))
    xg, wg = _gauss()
    omega2 = rotor_speed_rad_s**2
    # centrifugal tension T(r) = Ω² ∫_r^tip m ρ dρ, tabulated finely and interpolated
    r_fine = np.linspace(r_root, r_tip, 4001)
    q = mass(r_fine) * r_fine
    tension_fine = omega2 * np.concatenate([[0.0], np.cumsum(0.5 * (q[1:] + q[:-1]) * np.diff(r_fine))])
    tension_fine = tension_fine[-1] - tension_fine
    for e in range(n_elements):
        a, b = edges[e], edges[e + 1]
        h = b - a
        xi = 0.5 * (xg + 1.0)
        r = a + h * xi
        w = 0.5 * wg * h
        N, dN, ddN = _hermite(xi, h)
        ke = (ddN * (EI(r) * w)) @ ddN.T + (dN * (np.interp(r, r_fine, tension_fine) * w)) @ dN.T
        me = (N * (mass(r) * w)) @ N.T
        if in_plane:
            ke -= omega2 * me
        idx = slice(2 * e, 2 * e + 4)
        K[idx, idx] += ke
        M[idx, idx] += me
    free = slice(2, n_dof)  # clamp deflection and slope at the root
    w2 = scipy.linalg.eigh(K[free, free], M[free, free], eigvals_only=True, subset_by_index=[0, n_modes - 1])
    return np.sqrt(np.maximum(w2, 0.0)) / (2 * np.pi)


def torsion_frequencies_hz(r_root: float, r_tip: float, GJ: Profile, polar_mass: Profile, n_modes: int = 2,
                           n_elements: int = 120) -> np.ndarray:
    """Torsion frequencies [Hz] of a blade clamped at ``r_root``: GJ(r) [N m²], polar mass moment per
    length I_p(r) = m k² [kg m]."""
    edges = np.linspace(r_root, r_tip, n_elements + 1)
    n_dof = n_elements + 1
    K = np.zeros((n_dof, n_dof))
    M = np.zeros((n_dof, n_dof))
    xg, wg = _gauss()
    for e in range(n_elements):
        a, b = edges[e], edges[e + 1]
        h = b - a
        xi = 0.5 * (xg + 1.0)
        r = a + h * xi
        w = 0.5 * wg * h
        N = np.stack([1 - xi, xi])
        dN = np.stack([-np.ones_like(xi), np.ones_like(xi)]) / h
        K[e:e + 2, e:e + 2] += (dN * (GJ(r) * w)) @ dN.T
        M[e:e + 2, e:e + 2] += (N * (polar_mass(r) * w)) @ N.T
    w2 = scipy.linalg.eigh(K[1:, 1:], M[1:, 1:], eigvals_only=True, subset_by_index=[0, n_modes - 1])
    return np.sqrt(w2) / (2 * np.pi)
