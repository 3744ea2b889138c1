"""Time simulation of the propeller with prescribed hub motion; hub loads in the nacelle frame.

The whole stepping loop runs inside one numba function that calls MuJoCo's ``mj_step1`` and
``mj_step2`` directly through their C addresses (the strip-theory loads are computed between the
two), so that a step costs MuJoCo's own time plus the aerodynamics, with no Python in between.

Hub motion is prescribed by overwriting the carrier joints' position and velocity before every
step with the exact trajectory and applying ``armature × acceleration`` as a joint force, so the
state at step n is the continuous trajectory sampled at t_n (no finite-difference velocities).
Hub loads come from the force and torque sensors at the hub centre; they are the wrench of the
carrier on the rotor in the spinning hub frame, rotated back by the spin angle and negated to give
the loads that the propeller exerts on the nacelle, in the (moving) nacelle frame.
"""

from __future__ import annotations

import ctypes
import glob
import math
import os
from dataclasses import dataclass
from functools import lru_cache

import mujoco
import numpy as np

from ..errors import SimulationError
from ..conventions import AERO_MODELS, is_unsteady
from . import aero
from .inflow import SteadyInflow, section_axial_forces, set_inflow
from .kernels import run_loop
from .mjmodel import CompiledModel, mujoco_warnings


@lru_cache(maxsize=1)
def mujoco_step_addresses() -> tuple[int, int]:
    """C addresses of mj_step1 and mj_step2 in the MuJoCo library that the bindings loaded."""
    folder = os.path.dirname(mujoco.__file__)
    candidates = sorted(glob.glob(os.path.join(folder, "libmujoco.so*")) +
                        glob.glob(os.path.join(folder, "libmujoco*.dylib")) +
                        glob.glob(os.path.join(folder, "mujoco.dll")))
    if not candidates:
        raise SimulationError(f"cannot find the MuJoCo shared library next to {mujoco.__file__}")
    lib = ctypes.CDLL(candidates[0])
    return (ctypes.cast(lib.mj_step1, ctypes.c_void_p).value, ctypes.cast(lib.mj_step2, ctypes.c_void_p).value)


@dataclass(frozen=True)
class Trajectory:
    """Prescribed carrier motion sampled at the time steps.

    Parameters
    ----------
    time_s : (n,) float
        Time of each step [s].
    position, velocity, acceleration : (n, 6) float
        Hub DOFs [x, y, z, φ, θ, ψ] and their first and second time derivatives [m, rad, …].
    """

    time_s: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray

    @classmethod
    def still(cls, n_steps: int, dt: float) -> "Trajectory":
        z = np.zeros((n_steps, 6))
        return cls(np.arange(n_steps) * dt, z, z.copy(), z.copy())


def koch_pulse(t: np.ndarray, start: float, width: float) -> tuple[np.ndarray, np.ndarray]:
    """Smooth 5th-order polynomial bump of unit height and the given width [s] starting at ``start``
    [s] (docs/theory.md#identification), and its time derivative."""
    tau = 2.0 * (np.asarray(t) - start) / width - 1.0
    inside = np.abs(tau) <= 1.0
    u = -np.abs(tau)  # both halves are the rising polynomial of −|τ|
    p = -4 * u**5 - 15 * u**4 - 20 * u**3 - 10 * u**2 + 1
    dp = -20 * u**4 - 60 * u**3 - 60 * u**2 - 20 * u
    sign = np.where(tau < 0.0, 1.0, -1.0)
    return np.where(inside, p, 0.0), np.where(inside, sign * dp * 2.0 / width, 0.0)


def _sampled(n_steps: int, dt: float, dof: int, motion) -> Trajectory:
    """Trajectory of one DOF from ``motion(t) -> (x, dx/dt)``: position and velocity sampled exactly,
    acceleration as the second difference of the sampled positions.  That acceleration makes the
    rigid-body inertia loads exactly −m (2 − 2 cos ωΔt)/Δt² x in the DTFT of the samples; the exact
    second derivative would alias the pulse's high-frequency content into the low band."""
    traj = Trajectory.still(n_steps, dt)
    t = traj.time_s
    x, v = motion(t)
    x_prev, _ = motion(t - dt)
    x_next, _ = motion(t + dt)
    traj.position[:, dof] = x
    traj.velocity[:, dof] = v
    traj.acceleration[:, dof] = (x_next - 2.0 * x + x_prev) / (dt * dt)
    return traj


def pulse_trajectory(n_steps: int, dt: float, dof: int, amplitude: float, start: float, width: float) -> Trajectory:
    """A single pulse of the given amplitude [m or rad] in one hub DOF."""
    def motion(t):
        p, dp = koch_pulse(t, start, width)
        return amplitude * p, amplitude * dp
    return _sampled(n_steps, dt, dof, motion)


def rate_ramp_trajectory(n_steps: int, dt: float, dof: int, rate: float, ramp_s: float) -> Trajectory:
    """Smooth (quintic) ramp of one DOF's rate from zero to ``rate`` over ``ramp_s`` [s], then constant."""
    def motion(t):
        s = np.clip(t / ramp_s, 0.0, 1.0)
        shape = 10 * s**3 - 15 * s**4 + 6 * s**5
        # integral of the smoothstep: ramp_s (5/2 s^4 − 3 s^5 + s^6) while ramping
        angle = np.where(t < ramp_s, ramp_s * (2.5 * s**4 - 3 * s**5 + s**6), t - 0.5 * ramp_s)
        return rate * np.where(t > 0.0, angle, 0.0), rate * shape
    return _sampled(n_steps, dt, dof, motion)


@dataclass(frozen=True)
class RunResult:
    """Hub loads of one run.

    Parameters
    ----------
    time_s : (n,) float
        Time [s].
    loads : (n, 6) float
        [Fx, Fy, Fz, Mx, My, Mz] that the propeller exerts on the nacelle, nacelle frame [N, N m].
    spin_angle_rad : (n,) float
        Rotor spin angle [rad].
    """

    time_s: np.ndarray
    loads: np.ndarray
    spin_angle_rad: np.ndarray
    inflow_m_s: np.ndarray | None = None


@dataclass(frozen=True)
class SteadyState:
    """The steadily turning propeller at rest on its hub: blade hinge angles [rad] of the static
    (deformed) equilibrium under centrifugal and aerodynamic loads, and the hub loads there.  With
    a steady induced inflow: each section's axial force [N] and their sum, the kernel's thrust."""

    blade_qpos: np.ndarray
    loads: np.ndarray
    section_axial_N: np.ndarray | None = None
    aero_thrust_N: float = math.nan


def disc_bodies(model: mujoco.MjModel, hub_body: int) -> tuple[int, int]:
    """The hub body (disc centre) and the non-spinning body whose axes are the disc's (its parent:
    the carrier, or the mount of a time-domain model)."""
    return hub_body, int(model.body_parentid[hub_body])


def _hub_loads_from_sensors(cm: CompiledModel, data: mujoco.MjData) -> np.ndarray:
    spin = data.qpos[cm.spin_qpos]
    c, s = math.cos(spin), math.sin(spin)
    out = np.empty(6)
    for base, off in ((cm.force_adr, 0), (cm.torque_adr, 3)):
        vx, vy, vz = data.sensordata[base:base + 3]
        out[off:off + 3] = -vx, -(c * vy - s * vz), -(s * vy + c * vz)
    return out


def steady_state(cm: CompiledModel, rotor_speed_rad_s: float, spin_sign: float, airspeed_m_s: float,
                 density_kg_m3: float, aero_model: str, blade_qpos: np.ndarray | None = None,
                 tolerance_rad: float = 1e-11, max_iterations: int = 12,
                 inflow_m_s: np.ndarray | None = None) -> SteadyState:
    """Static equilibrium of the blade hinges in the turning rotor (Newton's method on the hinge
    accelerations at zero hinge velocity, finite-difference Jacobian) and the hub loads there;
    ``inflow_m_s`` adds a steady induced velocity per section (along the shaft).

    For rigid blades there is nothing to solve and this is the steady hub load.  Raises
    ``SimulationError`` if the equilibrium does not converge (e.g. a blade that diverges statically).
    """
    model = cm.model
    data = mujoco.MjData(model)
    data.qvel[cm.spin_dof] = spin_sign * rotor_speed_rad_s
    sections = cm.sections
    bodies, starts = sections.body_ranges()
    state, work = sections.new_state(), sections.new_work()
    params = aero.kernel_params(density_kg_m3, np.array([-airspeed_m_s, 0.0, 0.0]), cm.timestep_s,
                                is_unsteady(aero_model))
    if inflow_m_s is not None:
        set_inflow(params, state, inflow_m_s, cm.radius_m, density_kg_m3, airspeed_m_s,
                   *disc_bodies(model, cm.hub_body))
    root = int(model.body_rootid[cm.hub_body])

    def hinge_acceleration(q):
        data.qpos[cm.blade_qpos] = q
        mujoco.mj_forward(model, data)
        if density_kg_m3 > 0.0:
            args = (data.xpos, data.xmat, data.cvel, data.subtree_com, root, bodies, starts, cm.section_columns,
                    state, work, params)
            aero.init_aero_state(*args)  # the states' steady values in this flow
            aero.apply_aero_loads(data.xpos, data.xmat, data.xipos, data.cvel, data.subtree_com, root, bodies,
                                  starts, cm.section_columns, state, work, params, data.xfrc_applied)
            mujoco.mj_forward(model, data)
        return data.qacc[cm.blade_dof].copy()

    q = np.zeros(len(cm.blade_qpos)) if blade_qpos is None else np.array(blade_qpos, dtype=float)

    def jacobian(q, residual):
        step = 1e-7
        out = np.empty((len(q), len(q)))
        for j in range(len(q)):
            dq = q.copy()
            dq[j] += step
            out[:, j] = (hinge_acceleration(dq) - residual) / step
        return out

    with mujoco_warnings():
        residual = hinge_acceleration(q)
        delta = np.zeros_like(q)
        for _ in range(max_iterations if len(q) else 0):
            delta = np.linalg.solve(jacobian(q, residual), -residual)
            q += delta
            residual = hinge_acceleration(q)
            if not np.all(np.isfinite(q)) or np.max(np.abs(q)) > 0.5:
                raise SimulationError("the blades have no static equilibrium near the undeformed state "
                                      "(a hinge would turn beyond 0.5 rad): static divergence")
            # converged when the correction is at the rounding level of the hinge angles
            if np.max(np.abs(delta)) <= tolerance_rad * max(1.0, 1e3 * np.max(np.abs(q))):
                break
        else:
            if len(q):
                raise SimulationError("the static blade equilibrium did not converge "
                                      f"(last hinge correction {np.max(np.abs(delta)):.3g} rad)")
    loads = _hub_loads_from_sensors(cm, data)
    if inflow_m_s is None or density_kg_m3 == 0.0:
        return SteadyState(q, loads)
    return SteadyState(q, loads, section_axial_forces(cm.section_columns, work), float(params[aero.P_THRUST]))


def steady_angles(cm: CompiledModel, rotor_speed_rad_s: float, spin_sign: float, airspeed_m_s: float,
                  blade_qpos: np.ndarray, inflow_m_s: np.ndarray | None = None) -> np.ndarray:
    """Each section's angle of attack [rad] in the steadily turning rotor at the hinge angles
    ``blade_qpos`` (and a steady induced inflow per section)."""
    model = cm.model
    data = mujoco.MjData(model)
    data.qvel[cm.spin_dof] = spin_sign * rotor_speed_rad_s
    if len(cm.blade_qpos):
        data.qpos[cm.blade_qpos] = blade_qpos
    sections = cm.sections
    bodies, starts = sections.body_ranges()
    state, work = sections.new_state(), sections.new_work()
    params = aero.kernel_params(1.0, np.array([-airspeed_m_s, 0.0, 0.0]), cm.timestep_s, False)
    if inflow_m_s is not None:
        set_inflow(params, state, inflow_m_s, cm.radius_m, 1.0, airspeed_m_s, *disc_bodies(model, cm.hub_body))
    with mujoco_warnings():
        mujoco.mj_forward(model, data)
    aero.init_aero_state(data.xpos, data.xmat, data.cvel, data.subtree_com, int(model.body_rootid[cm.hub_body]),
                         bodies, starts, cm.section_columns, state, work, params)
    return state[aero.ALPHA_PREV].copy()


def simulate(cm: CompiledModel, traj: Trajectory, rotor_speed_rad_s: float, spin_sign: float,
             airspeed_m_s: float, density_kg_m3: float, aero_model: str, initial_spin_rad: float = 0.0,
             what: str = "simulation", blade_qpos: np.ndarray | None = None,
             inflow: SteadyInflow | None = None, inflow_frozen: bool = False,
             initial_inflow_m_s: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> RunResult:
    """Run the propeller with the prescribed hub motion and return the hub loads.

    ``inflow`` adds the induced inflow: the steady velocities and, about them, the Pitt–Peters
    states (starting at ``initial_inflow_m_s``: v_0, v_y, v_z; held there if ``inflow_frozen``);
    the run then also returns the states per step.

    Raises
    ------
    SimulationError
        If MuJoCo flagged a bad acceleration (it resets a diverging simulation silently), the loads
        are not finite, or the rotor speed was not held.
    """
    if aero_model not in AERO_MODELS:
        raise SimulationError(f"unknown aerodynamic model {aero_model!r}")
    model = cm.model
    data = mujoco.MjData(model)
    omega = spin_sign * rotor_speed_rad_s
    if blade_qpos is not None:
        data.qpos[cm.blade_qpos] = blade_qpos  # start from the static equilibrium
    n = len(traj.time_s)
    loads = np.empty((n, 6))
    spin = np.empty(n)
    sections = cm.sections
    bodies, starts = sections.body_ranges()
    state = sections.new_state()
    dt = model.opt.timestep
    aero_on = density_kg_m3 > 0.0
    params = aero.kernel_params(density_kg_m3, np.array([-airspeed_m_s, 0.0, 0.0]), dt, is_unsteady(aero_model))
    if inflow is not None and aero_on:
        set_inflow(params, state, inflow.velocity_m_s, cm.radius_m, density_kg_m3, airspeed_m_s,
                   *disc_bodies(model, cm.hub_body), inflow.thrust_N, inflow.mean_m_s, inflow_frozen)
        params[aero.P_V0:aero.P_V0 + 3] = initial_inflow_m_s
    states = np.zeros((n, 3))
    step1, step2 = mujoco_step_addresses()
    with mujoco_warnings() as messages:
        run_loop(step1, step2, model._address, data._address, n, data.qpos, data.qvel, data.qfrc_applied,
                 cm.carrier_qpos, cm.carrier_dof, np.ascontiguousarray(traj.position),
                 np.ascontiguousarray(traj.velocity), np.ascontiguousarray(traj.acceleration),
                 float(model.dof_armature[cm.carrier_dof[0]]), cm.spin_qpos, cm.spin_dof, initial_spin_rad, omega,
                 dt, data.sensordata, cm.force_adr, cm.torque_adr, data.xpos, data.xmat, data.xipos, data.cvel,
                 data.subtree_com, int(model.body_rootid[cm.hub_body]), bodies, starts, cm.section_columns, state,
                 sections.new_work(), params, data.xfrc_applied, aero_on, loads, spin, states)
    check_run(data, loads, omega, cm.spin_dof, what, messages)
    return RunResult(traj.time_s.copy(), loads, spin, states if inflow is not None else None)


def check_run(data: mujoco.MjData, loads: np.ndarray, omega: float, spin_dof: int, what: str,
              messages: list[str] = ()) -> None:
    """Raise if a run diverged: MuJoCo's warning counters, non-finite loads, a rotor speed not held."""
    for warning, text in ((mujoco.mjtWarning.mjWARN_BADQACC, "bad (diverging) accelerations"),
                          (mujoco.mjtWarning.mjWARN_BADQVEL, "bad (diverging) velocities"),
                          (mujoco.mjtWarning.mjWARN_BADQPOS, "bad (diverging) positions")):
        count = data.warning[warning].number
        if count > 0:
            detail = f" ({messages[0].rstrip('.')})" if messages else ""
            raise SimulationError(f"{what} diverged: MuJoCo reported {text} {count} time(s){detail} and reset "
                                  "the state")
    if not np.all(np.isfinite(loads)):
        first = int(np.flatnonzero(~np.all(np.isfinite(loads), axis=1))[0])
        raise SimulationError(f"{what} diverged: non-finite hub loads from step {first}")
    if not abs(data.qvel[spin_dof] - omega) <= 1e-3 * max(abs(omega), 1.0):
        raise SimulationError(f"{what}: the rotor speed was not held at {abs(omega):.6g} rad/s")
