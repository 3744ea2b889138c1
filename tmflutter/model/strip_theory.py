"""Direct evaluation of quasi-steady strip theory on a tilted or rotating hub, without MuJoCo:
the steady hub loads and the 16 quasi-steady derivatives by central differences — the closed-form
check of the identification."""

from __future__ import annotations

import math

import numpy as np

from ..derivatives import derivatives_from_matrices
from ..inputs.propeller import OperatingPoint, Propeller
from .aero import quasi_steady_section_loads
from .mjmodel import blade_frame, blade_strips, section_vectors

def _rotation(axis: int, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    R = np.eye(3)
    R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
    return R


def quasi_steady_hub_loads(prop: Propeller, op: OperatingPoint, collective_rad: float, tilt=(0.0, 0.0),
                           rate=(0.0, 0.0), azimuths: int = 4) -> np.ndarray:
    """Steady hub loads [Fx, Fy, Fz, Mx, My, Mz] in the nacelle frame of the quasi-steady strip
    theory, for a hub tilted by (θ, ψ) [rad] and turning at pitch and yaw rates (q, r) [rad/s],
    averaged over ``azimuths`` rotor positions across one blade passage."""
    R_hub = _rotation(1, tilt[0]) @ _rotation(2, tilt[1])
    omega_hub = np.array([0.0, rate[0], rate[1]])
    spin_axis = R_hub @ np.array([1.0, 0.0, 0.0])
    omega = omega_hub + prop.spin_sign * op.rotor_speed_rad_s * spin_axis
    strips = blade_strips(prop)
    e_c_l, e_n_l = section_vectors(prop.spin_sign, strips["twist"])
    offset = prop.blade.sweep_m * (strips["r"] / prop.radius_m) ** 2
    v_air = np.array([-op.airspeed_m_s, 0.0, 0.0])
    total = np.zeros(6)
    for a in range(azimuths):
        psi0 = 2.0 * math.pi / prop.n_blades * a / azimuths
        R_spin = _rotation(0, prop.spin_sign * psi0)
        for k in range(prop.n_blades):
            frame = R_hub @ R_spin @ blade_frame(prop, k, collective_rad)
            root = frame[:, 0] * prop.blade.root_radius_m
            for i, r in enumerate(strips["r"]):
                local = np.array([r - prop.blade.root_radius_m, 0.0, 0.0]) - offset[i] * e_c_l[i]
                p_qc = root + frame @ local
                polar = {key: strips[key][i] for key in ("CL0", "CLa", "CMa", "CD0")}
                force, moment = quasi_steady_section_loads(
                    p_qc, frame @ e_c_l[i], frame @ e_n_l[i], strips["chord"][i], strips["width"][i], polar,
                    op.density_kg_m3, v_air, lambda p: np.cross(omega, p))
                total[:3] += force
                total[3:] += np.cross(p_qc, force) + moment
    total /= azimuths
    return np.concatenate([R_hub.T @ total[:3], R_hub.T @ total[3:]])


def strip_theory_derivatives(prop: Propeller, op: OperatingPoint, collective_rad: float,
                             step_rad: float = 1e-4) -> dict:
    """The 16 quasi-steady derivatives by central differences of ``quasi_steady_hub_loads``:
    tilt for θ, ψ and steady rotation for q, r.  dict of name to float."""
    rate_step = step_rad * op.airspeed_m_s / prop.radius_m
    H0 = np.zeros((1, 6, 6))
    H1 = np.zeros((1, 6, 6))
    for axis, col in ((0, 4), (1, 5)):
        tilt = np.zeros(2)
        tilt[axis] = step_rad
        H0[0, :, col] = (quasi_steady_hub_loads(prop, op, collective_rad, tilt=tilt)
                         - quasi_steady_hub_loads(prop, op, collective_rad, tilt=-tilt)) / (2 * step_rad)
        rate = np.zeros(2)
        rate[axis] = rate_step
        H1[0, :, col] = (quasi_steady_hub_loads(prop, op, collective_rad, rate=rate)
                         - quasi_steady_hub_loads(prop, op, collective_rad, rate=-rate)) / (2 * rate_step)
    values = derivatives_from_matrices(H0, H1, op.airspeed_m_s, op.density_kg_m3, prop.radius_m)
    return {k: float(v[0]) for k, v in values.items()}
