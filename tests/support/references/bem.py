"""An independent blade-element momentum solution of a rigid propeller in axial flight, written
from the textbook equations (not from the library): per annulus, the axial induced velocity v at
which the blade elements' thrust equals the momentum thrust 4π r ρ F v (V + v) dr, Prandtl's tip
and hub loss F, no swirl, the linear polar of the propeller file.  Scalar root finding per annulus
(scipy's brentq) and a bracketing search of the collective."""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq


def strips(prop):
    """Equal-width strips from the blade root to the tip: mid radius and width [m]."""
    edges = np.linspace(prop.blade.root_radius_m, prop.radius_m, prop.blade.n_sections + 1)
    return 0.5 * (edges[1:] + edges[:-1]), np.diff(edges)


def loss(prop, r, phi):
    """Prandtl: F = (2/π) acos(exp(−B(R − r)/(2 r sin φ))) · (2/π) acos(exp(−B(r − r_h)/(2 r_h sin φ)))."""
    B, R, rh = prop.n_blades, prop.radius_m, prop.blade.root_radius_m
    s = abs(math.sin(phi))
    tip = 2.0 / math.pi * math.acos(math.exp(-B * (R - r) / (2.0 * r * s)))
    hub = 2.0 / math.pi * math.acos(math.exp(-B * (r - rh) / (2.0 * rh * s)))
    return tip * hub


def element(prop, op, collective, r, v):
    """Axial force and torque (about the shaft, opposing the rotation when positive) per unit span
    of all N blade elements at radius r with induced velocity v."""
    polar = prop.airfoil.coefficients(np.array([r]), prop.radius_m)
    cl0, cla, cd0 = (float(polar[k][0]) for k in ("CL0", "CLa", "CD0"))
    c = float(prop.blade.chord_m(np.array([r]))[0])
    pitch = collective + float(prop.blade.twist(np.array([r]))[0])
    ut, ua = op.rotor_speed_rad_s * r, op.airspeed_m_s + v
    phi = math.atan2(ua, ut)
    q = 0.5 * op.density_kg_m3 * (ut * ut + ua * ua) * c
    lift, drag = q * (cl0 + cla * (pitch - phi)), q * cd0
    n = prop.n_blades
    return n * (lift * math.cos(phi) - drag * math.sin(phi)), n * (lift * math.sin(phi) + drag * math.cos(phi)) * r


def annulus_inflow(prop, op, collective, r, losses=True):
    """The induced velocity of the annulus at radius r [m/s]."""
    V, rho = op.airspeed_m_s, op.density_kg_m3

    def residual(v):
        phi = math.atan2(V + v, op.rotor_speed_rad_s * r)
        F = loss(prop, r, phi) if losses else 1.0
        return element(prop, op, collective, r, v)[0] - 4.0 * math.pi * r * rho * F * v * (V + v)

    return brentq(residual, -0.49 * V, 2.0 * V + 50.0, xtol=1e-13, rtol=1e-14)


def rotor(prop, op, collective, losses=True):
    """Thrust [N], torque [N m] (the aerodynamic torque that opposes the rotation), the inflow per
    strip and the strips."""
    r, dr = strips(prop)
    v = np.array([annulus_inflow(prop, op, collective, ri, losses) for ri in r])
    forces = np.array([element(prop, op, collective, ri, vi) for ri, vi in zip(r, v)])
    return float(np.sum(forces[:, 0] * dr)), float(np.sum(forces[:, 1] * dr)), v, r


def collective_for(prop, op, target, which, lo, hi):
    """The collective [rad] in (lo, hi) at which thrust (``which`` 0) or shaft power Ω·torque (1)
    reaches ``target``."""
    def g(beta):
        T, Q, _, _ = rotor(prop, op, beta)
        return (T if which == 0 else op.rotor_speed_rad_s * Q) - target
    return brentq(g, lo, hi, xtol=1e-12)
