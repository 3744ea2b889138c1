"""Quasi-steady strip theory of a rigid propeller on a tilted or turning hub, written from the
propeller data alone (no geometry, kinematics or aerodynamics of the library), for the tests.

Blade k sits at azimuth 2πk/N; its sections move along e_t = ê(ω_spin × e_r); at pitch
β = collective + twist the chord points to e_c = cos β e_t + sin β e_x and the lift side is
e_n = −sin β e_t + cos β e_x.  All sections of all blades are evaluated at once.
"""

import math

import numpy as np


def _rot(axis, angle):
    c, s = math.cos(angle), math.sin(angle)
    if axis == "y":
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def hub_loads(prop, op, collective, theta=0.0, psi=0.0, q=0.0, r=0.0, positions=3):
    """[Fx, Fy, Fz, Mx, My, Mz] on the nacelle, nacelle axes, averaged over rotor positions."""
    N, R, r0, n = prop.n_blades, prop.radius_m, prop.blade.root_radius_m, prop.blade.n_sections
    width = (R - r0) / n
    radius = r0 + width * (np.arange(n) + 0.5)
    chord = prop.blade.chord_m(radius)
    beta = collective + prop.blade.twist(radius)
    polar = prop.airfoil.coefficients(radius, R)
    sigma = -1.0 if prop.rotation == "clockwise" else 1.0
    tilt = _rot("y", theta) @ _rot("z", psi)
    e_x = np.array([1.0, 0.0, 0.0])
    omega = sigma * op.rotor_speed_rad_s * tilt @ e_x + np.array([0.0, q, r])
    total = np.zeros(6)
    for a in range(positions):
        az = 2 * math.pi * np.arange(N)[:, None] / N + 2 * math.pi * a / (N * positions)  # (N, 1)
        e_r = np.stack([np.zeros_like(az), np.cos(az), np.sin(az)], -1)                    # (N, 1, 3)
        e_t = np.cross(sigma * e_x, e_r)
        cb, sb = np.cos(beta)[None, :, None], np.sin(beta)[None, :, None]
        e_c = cb * e_t + sb * e_x                                                          # (N, n, 3)
        e_n = -sb * e_t + cb * e_x
        quarter = radius[None, :, None] * e_r - prop.blade.sweep_m * (radius / R)[None, :, None] ** 2 * e_c
        three_quarter = quarter - 0.5 * chord[None, :, None] * e_c
        quarter, three_quarter, e_c, e_n = (v @ tilt.T for v in (quarter, three_quarter, e_c, e_n))
        W = np.array([-op.airspeed_m_s, 0.0, 0.0]) - np.cross(omega, three_quarter)
        Wc, Wn = np.sum(W * e_c, -1), np.sum(W * e_n, -1)
        U = np.hypot(Wc, Wn)
        alpha = np.arctan2(Wn, -Wc)
        dyn = 0.5 * op.density_kg_m3 * U**2 * chord * width
        lift = dyn * (polar["CL0"] + polar["CLa"] * alpha)
        drag = dyn * polar["CD0"]
        lift_dir = (Wn[..., None] * e_c - Wc[..., None] * e_n) / U[..., None]
        drag_dir = (Wc[..., None] * e_c + Wn[..., None] * e_n) / U[..., None]
        force = lift[..., None] * lift_dir + drag[..., None] * drag_dir
        pitching = (dyn * chord * polar["CMa"] * alpha)[..., None] * np.cross(e_c, e_n)
        total[:3] += force.sum(axis=(0, 1))
        total[3:] += (np.cross(quarter, force) + pitching).sum(axis=(0, 1))
    total /= positions
    return np.concatenate([tilt.T @ total[:3], tilt.T @ total[3:]])


def derivatives(prop, op, collective, step=1e-5):
    """The 16 derivatives by central differences, Rodden–Rose normalization."""
    R, V = prop.radius_m, op.airspeed_m_s
    qS = 0.5 * op.density_kg_m3 * V**2 * math.pi * R**2
    rows = {"y": (1, qS), "z": (2, qS), "m": (4, 2 * R * qS), "n": (5, 2 * R * qS)}
    rate = step * V / R
    cases = {"theta": dict(theta=step), "psi": dict(psi=step), "q": dict(q=rate), "r": dict(r=rate)}
    out = {}
    for wrt, kwargs in cases.items():
        minus = {k: -v for k, v in kwargs.items()}
        d = (hub_loads(prop, op, collective, **kwargs) - hub_loads(prop, op, collective, **minus)) / (2 * step)
        for row, (i, norm) in rows.items():
            out[f"C{row}_{wrt}"] = d[i] / norm
    return out
