"""Flap modes of an articulated or gimballed rotor in the MuJoCo model (docs/hubs.md#hub-types), in vacuum.

The hub is held and turns at a constant speed; the flapping joints (blade 0's flap hinge, or the
gimbal's two axes) are linearized about their static equilibrium under centrifugal load, with the
other blades' joints held there: ẋ = A x with x = (q, q̇) and A from central differences of
MuJoCo's accelerations.  The rotating flap frequency ω_β = |λ| gives ν_β = ω_β/Ω and the damping
ratio ζ_β = −Re λ/|λ| (for a damper alone, C_β/(2 I_β ω_β)).  The rotor's whirl modes in the
fixed frame follow from the multiblade transformation (N ≥ 3 blades): at (ν_β ± 1)Ω, the
regressing and the progressing flap mode.  A gimbal's joints are its blades' flap hinges held to
the disc's tilt (``mjmodel``): all of them are linearized together and the lowest root is the tilt.

``flap_properties`` reads the flap inertia I_β about the hinge axis and the first mass moment S_β
from MuJoCo's model of the same rotor, for the frequency formula of docs/hubs.md#flap-frequency-and-damping and for turning a
frequency ratio and a damping ratio into a spring and a damper (the flap study).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import mujoco
import numpy as np

from ..errors import InputError
from ..inputs.propeller import Propeller
from ..inputs.settings import IdentificationSettings
from .mjmodel import CompiledModel, build_model, flap_axis, mujoco_warnings
from .simulate import steady_state

FLAP_KINDS = ("flap", "gimbal")


@dataclass(frozen=True)
class FlapModes:
    """The flap modes of a flapping rotor at one rotor speed, in vacuum.

    Parameters
    ----------
    hub : {"articulated", "gimbal"}
    rotor_speed_rad_s : float
    frequency_hz : float
        Rotating flap frequency ω_β/2π [Hz] (a gimbal: the mean of its two rotating roots).
    frequency_ratio : float
        ν_β = ω_β/Ω [-] (NaN when the rotor does not turn).
    damping_ratio : float
        ζ_β [-].
    fixed_frame_hz : dict
        The whirl modes in the fixed frame: ``regressing`` and ``progressing`` [Hz].
    coning_rad : float
        Equilibrium flap angle of the blades (articulated) about which the modes are taken [rad].
    """

    hub: str
    rotor_speed_rad_s: float
    frequency_hz: float
    frequency_ratio: float
    damping_ratio: float
    fixed_frame_hz: dict
    coning_rad: float

    def to_dict(self) -> dict:
        ratio = self.frequency_ratio if math.isfinite(self.frequency_ratio) else None
        return {"hub": self.hub, "frequency_hz": self.frequency_hz, "frequency_ratio": ratio,
                "damping_ratio": self.damping_ratio, "coning_deg": math.degrees(self.coning_rad),
                "fixed_frame": [{"label": k, "frequency_hz": v} for k, v in self.fixed_frame_hz.items()]}


def _check_flapping(prop: Propeller) -> None:
    if not prop.hub.flapping:
        raise InputError(f"the {prop.name} propeller has a rigid hub: it has no flap modes "
                         "(set [hub] type = \"articulated\" or \"gimbal\")")


def _state_matrix(cm: CompiledModel, rotor_speed_rad_s: float, spin_sign: float, equilibrium: np.ndarray,
                  joints: np.ndarray) -> np.ndarray:
    model = cm.model
    data = mujoco.MjData(model)
    dofs, qpos = cm.blade_dof[joints], cm.blade_qpos[joints]
    n = len(joints)

    def acceleration(dq, dv):
        data.qpos[:] = model.qpos0
        data.qpos[cm.blade_qpos] = equilibrium
        data.qpos[qpos] += dq
        data.qvel[:] = 0.0
        data.qvel[cm.spin_dof] = spin_sign * rotor_speed_rad_s
        data.qvel[dofs] = dv
        mujoco.mj_forward(model, data)
        return data.qacc[dofs].copy()

    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    hq, hv = 1e-6, 1e-4
    zero = np.zeros(n)
    with mujoco_warnings():
        for j in range(n):
            e = np.zeros(n)
            e[j] = 1.0
            A[n:, j] = (acceleration(hq * e, zero) - acceleration(-hq * e, zero)) / (2 * hq)
            A[n:, n + j] = (acceleration(zero, hv * e) - acceleration(zero, -hv * e)) / (2 * hv)
    return A


def _oscillatory(values: np.ndarray) -> list[complex]:
    return sorted((v for v in values if v.imag > 1e-9 * abs(v)), key=abs)


def flap_modes(prop: Propeller, settings: IdentificationSettings, rotor_speed_rad_s: float,
               collective_rad: float = 0.0, blades: str = "rigid") -> FlapModes:
    """The flap modes of the propeller's articulated or gimballed hub at a rotor speed [rad/s]."""
    _check_flapping(prop)
    cm = build_model(prop, collective_rad, blades, settings)
    eq = steady_state(cm, rotor_speed_rad_s, prop.spin_sign, 0.0, 0.0, "quasi-steady")  # in vacuum
    kinds = np.array(cm.blade_kind)
    # an articulated blade flaps on its own; a gimbal's blades only together (the lowest root is
    # the disc's tilt, the held multiblade modes sit at the constraints' high frequencies)
    joints = np.flatnonzero((kinds == "flap") & ((cm.blade_of == 0) | (prop.hub.type == "gimbal")))
    A = _state_matrix(cm, rotor_speed_rad_s, prop.spin_sign, eq.blade_qpos, joints)
    roots = _oscillatory(np.linalg.eigvals(A))
    if not roots:
        raise InputError(f"the {prop.name} rotor has no oscillatory flap mode at {rotor_speed_rad_s:.4g} rad/s "
                         "(a damper above critical, or no spring on a rotor at rest)")
    omega_beta, zeta = abs(roots[0]), -roots[0].real / abs(roots[0])
    Omega = rotor_speed_rad_s
    damped = omega_beta * math.sqrt(max(1.0 - zeta * zeta, 0.0))
    fixed_hz = {"regressing": abs(damped - Omega) / (2 * math.pi), "progressing": (damped + Omega) / (2 * math.pi)}
    coning = float(eq.blade_qpos[joints[0]]) + prop.hub.precone_rad * (prop.hub.type == "articulated")
    return FlapModes(prop.hub.type, Omega, omega_beta / (2 * math.pi), omega_beta / Omega if Omega > 0 else math.nan,
                     zeta, fixed_hz, coning)


@dataclass(frozen=True)
class FlapProperties:
    """Mass properties of the flapping part about its axis, from MuJoCo's model.

    Parameters
    ----------
    inertia_kg_m2 : float
        I_β: one blade about its flap hinge (articulated), or the rotor disc about a gimbal axis,
        N/2 blades' [kg m²].
    first_moment_kg_m : float
        S_β: one blade's mass times the distance of its centre of mass from the hinge axis (0 for
        a gimbal: it enters ω_β only with e) [kg m].
    hinge_radius_m : float
        e [m] (0 for a gimbal).
    """

    inertia_kg_m2: float
    first_moment_kg_m: float
    hinge_radius_m: float

    def frequency_squared(self, rotor_speed_rad_s: float, spring: float, coning_rad: float = 0.0) -> float:
        """ω_β² of docs/hubs.md#flap-frequency-and-damping: Ω² (cos 2β0 + (e S_β/I_β) cos β0) + K_β/I_β [rad²/s²]."""
        Omega2 = rotor_speed_rad_s ** 2
        return (Omega2 * (math.cos(2 * coning_rad) + self.hinge_radius_m * self.first_moment_kg_m
                          / self.inertia_kg_m2 * math.cos(coning_rad)) + spring / self.inertia_kg_m2)

    def spring_for(self, frequency_ratio: float, rotor_speed_rad_s: float) -> float:
        """The flap spring K_β [N m/rad] that puts ν_β at ``frequency_ratio`` (no coning); refused
        below the ratio without a spring."""
        lowest = math.sqrt(self.frequency_squared(rotor_speed_rad_s, 0.0))
        K = self.inertia_kg_m2 * (frequency_ratio ** 2 * rotor_speed_rad_s ** 2 - lowest ** 2)
        if K < -1e-9 * self.inertia_kg_m2 * rotor_speed_rad_s ** 2:
            raise InputError(f"a flap frequency ratio of {frequency_ratio:g} is below the rotor's lowest without a "
                             f"spring ({lowest / rotor_speed_rad_s:.4g})")
        return max(K, 0.0)

    def damper_for(self, damping_ratio: float, frequency_ratio: float, rotor_speed_rad_s: float) -> float:
        """The flap damper C_β = 2 ζ_β I_β ω_β [N m s/rad]."""
        return 2.0 * damping_ratio * self.inertia_kg_m2 * frequency_ratio * rotor_speed_rad_s


def flap_properties(prop: Propeller, settings: IdentificationSettings | None = None,
                    collective_rad: float = 0.0) -> FlapProperties:
    """I_β and S_β of the propeller's flapping part, read from MuJoCo's rigid-blade model at zero
    flap: the joint-space inertia of the flap or gimbal DOF, and the centre of mass of blade 0's
    flapping body relative to its hinge."""
    _check_flapping(prop)
    # about the flap axis itself: the hinge unskewed (δ3 turns the joint's axis, not the blade's flap)
    unskewed = replace(prop, hub=replace(prop.hub, delta3_rad=0.0))
    cm = build_model(unskewed, collective_rad, "rigid", settings or IdentificationSettings())
    model, data = cm.model, mujoco.MjData(cm.model)
    with mujoco_warnings():
        mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    kinds = np.array(cm.blade_kind)
    joint = np.flatnonzero((kinds == "flap") & (cm.blade_of == 0))[0]
    dof = cm.blade_dof[joint]
    hinge = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "blade0_hinge")
    # the first moment about the hinge axis: mass times the COM's distance from the axis line
    axis = data.xmat[hinge].reshape(3, 3) @ flap_axis(unskewed)
    arm = data.subtree_com[hinge] - data.xpos[hinge]
    arm -= np.dot(arm, axis) * axis
    inertia = float(full[dof, dof] - model.dof_armature[dof])
    moment = float(model.body_subtreemass[hinge] * np.linalg.norm(arm))
    if prop.hub.type == "gimbal":  # per gimbal axis: the disc's tilt inertia, N/2 blades' flap inertia
        return FlapProperties(0.5 * prop.n_blades * inertia, 0.0, 0.0)
    return FlapProperties(inertia, moment, float(prop.hub.hinge_radius_m))
