"""Trim of an operating point (docs/models.md#g5-the-reference-propeller, docs/operating-points.md): the collective pitch at which the mean shaft torque
vanishes (windmilling), a given collective, or the collective of a given thrust or shaft power —
with induced inflow, at the blade-element momentum solution of each collective."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import SimulationError, TrimError
from ..inputs.case import Case
from ..conventions import has_inflow, shaft_power
from ..inputs.propeller import OperatingPoint, Propeller
from ..units import DEG_TO_RAD, rad_s_to_rpm
from .inflow import Annuli, SteadyInflow, momentum_inflow, solve_steady_inflow
from .kernels import WIDTH
from .mjmodel import build_model
from .simulate import SteadyState, steady_angles, steady_state


@dataclass(frozen=True)
class TrimResult:
    """A converged trim (docs/operating-points.md).

    Parameters
    ----------
    collective_rad : float
        Collective pitch [rad] (blade pitch at radius r is collective + twist(r)).
    thrust_N, torque_Nm : float
        Mean hub loads Fx [N] and Mx [N m] on the nacelle at the trim.
    torque_per_degree_Nm : float
        d(torque)/d(collective) per degree [N m], the scale of the windmilling tolerance.
    evaluations : int
        Number of steady-state evaluations.
    blade_qpos : (n_hinges,) float
        Blade hinge angles of the deformed equilibrium at the trim [rad] (empty for rigid blades).
    inflow : SteadyInflow or None
        The steady induced inflow (``unsteady-inflow``), else None.
    kind : str
        The trim kind; ``target`` its SI target (None for windmilling).
    """

    collective_rad: float
    thrust_N: float
    torque_Nm: float
    torque_per_degree_Nm: float
    evaluations: int
    blade_qpos: np.ndarray = field(default_factory=lambda: np.zeros(0))
    inflow: SteadyInflow | None = None
    kind: str = "windmilling"
    target: float | None = None


@dataclass(frozen=True)
class Steady:
    """The steady state of a case at one collective: the hinge equilibrium, hub loads and (with
    induced inflow) the converged momentum inflow."""

    state: SteadyState
    inflow: SteadyInflow | None

    @property
    def loads(self) -> np.ndarray:
        return self.state.loads


def _annuli(case: Case, cm, losses: bool = True) -> Annuli:
    prop, op = case.propeller, case.operating_point
    sections = cm.sections
    return Annuli(radius_m=sections.radius_m, width_m=sections.table[:, WIDTH], n_blades=prop.n_blades,
                  rotor_radius_m=prop.radius_m, hub_radius_m=prop.blade.root_radius_m,
                  airspeed_m_s=op.airspeed_m_s, rotor_speed_rad_s=op.rotor_speed_rad_s,
                  density_kg_m3=op.density_kg_m3, losses=losses)


def steady_hub_loads(case: Case, collective_rad: float, inflow_start: np.ndarray | None = None,
                     losses: bool = True) -> Steady:
    """The steady state of the case's propeller at a collective [rad]: blade equilibrium and hub
    loads [Fx, Fy, Fz, Mx, My, Mz] on the nacelle; with induced inflow, at the blade-element
    momentum inflow (``inflow_start``: a first guess per section [m/s]; ``losses=False`` drops
    Prandtl's factors, for the actuator-disc check)."""
    prop, op = case.propeller, case.operating_point
    cm = build_model(prop, collective_rad, case.blades, case.settings)

    def solve(inflow=None, qpos=None):
        return steady_state(cm, op.rotor_speed_rad_s, prop.spin_sign, op.airspeed_m_s, op.density_kg_m3,
                            case.aero_model, blade_qpos=qpos, inflow_m_s=inflow)

    if not has_inflow(case.aero_model):
        return Steady(solve(), None)
    last = {}

    def axial(v):
        last["state"] = solve(v, last["state"].blade_qpos if "state" in last else None)
        return last["state"].section_axial_N

    v = solve_steady_inflow(axial, _annuli(case, cm, losses), inflow_start)
    state = solve(v, last["state"].blade_qpos)
    area = math.pi * prop.radius_m ** 2
    mean = momentum_inflow(state.aero_thrust_N, op.airspeed_m_s, op.density_kg_m3, area)
    return Steady(state, SteadyInflow(v, state.aero_thrust_N, mean))


def initial_collective(prop: Propeller, op: OperatingPoint) -> float:
    """Collective that puts the 75 % radius section at zero geometric angle of attack [rad]."""
    r = 0.75 * prop.radius_m
    return math.atan2(op.airspeed_m_s, op.rotor_speed_rad_s * r) - float(prop.blade.twist(r))


def _residual(case: Case):
    """The trim's residual g(loads) that vanishes at the target, its name, unit and scale-free
    target magnitude (None: relative to the slope, windmilling)."""
    prop, op = case.propeller, case.operating_point
    if op.trim == "windmilling":
        return (lambda loads: float(loads[3])), "shaft torque", "N m", None
    if op.trim == "thrust":
        return (lambda loads: float(loads[0]) - op.trim_target), "thrust", "N", abs(op.trim_target)
    omega = op.rotor_speed_rad_s
    return ((lambda loads: float(shaft_power(loads[3], omega, prop.spin_sign)) - op.trim_target), "shaft power", "W",
            abs(op.trim_target))


def trim_rotor(case: Case, losses: bool = True) -> TrimResult:
    """Trim the case's propeller as its operating point says (docs/operating-points.md); see ``_trim``.  A powered
    trim whose target lies beyond what the rotor makes before a section stalls (the linear polar's
    ``alpha_limit_deg``) is refused with that limit named."""
    op = case.operating_point
    try:
        result = _trim(case, losses)
    except TrimError:
        if op.trim in ("thrust", "power"):
            _refuse_beyond_stall(case, losses)
        raise
    if op.trim != "windmilling":
        try:
            _check_stall(case, result)
        except TrimError:
            if op.trim in ("thrust", "power"):
                _refuse_beyond_stall(case, losses)
            raise
    return result


def _max_alpha(case: Case, beta: float, losses: bool) -> tuple[float, float]:
    """The largest |angle of attack| of the sections at collective ``beta`` [rad] and the trim
    residual there; (inf, nan) where the steady state has no solution."""
    try:
        steady = steady_hub_loads(case, beta, losses=losses)
    except (TrimError, SimulationError):
        return math.inf, math.nan
    trim = TrimResult(beta, float(steady.loads[0]), float(steady.loads[3]), math.nan, 1, steady.state.blade_qpos,
                      steady.inflow)
    alpha, _ = section_angles_of_attack(case, trim)
    return float(np.max(np.abs(alpha))), _residual(case)[0](steady.loads)


def _refuse_beyond_stall(case: Case, losses: bool) -> None:
    """Raise the stall line if a thrust or power target lies beyond what the rotor makes up to the
    collective at which its first section reaches the polar's limit; return otherwise."""
    prop, op = case.propeller, case.operating_point
    ts = case.settings.trim
    limit = prop.airfoil.alpha_limit_rad
    _, quantity, unit, _ = _residual(case)
    b0 = min(max(initial_collective(prop, op), ts.collective_min_rad), ts.collective_max_rad)
    a0, g0 = _max_alpha(case, b0, losses)
    a1, g1 = _max_alpha(case, b0 + 0.5 * DEG_TO_RAD, losses)
    if not (a0 <= limit and math.isfinite(g0) and math.isfinite(g1)) or g0 == 0.0 or g1 == g0:
        return
    direction = -math.copysign(1.0, g0) * math.copysign(1.0, g1 - g0)
    ok, beyond = b0, None
    beta = b0
    edge = ts.collective_max_rad if direction > 0 else ts.collective_min_rad
    while beyond is None:
        if beta == edge:
            return  # the window ends first: its own message stands
        beta += direction * 2.0 * DEG_TO_RAD
        beta = min(beta, edge) if direction > 0 else max(beta, edge)
        a, g = _max_alpha(case, beta, losses)
        if a > limit:
            beyond = beta
        else:
            ok = beta
            if math.copysign(1.0, g) != math.copysign(1.0, g0):
                return  # the target lies within the polar's reach
    for _ in range(12):  # bisection to 0.0005 deg
        mid = 0.5 * (ok + beyond)
        a, g = _max_alpha(case, mid, losses)
        if a > limit:
            beyond = mid
        else:
            ok = mid
    a, g = _max_alpha(case, ok, losses)
    if not math.isfinite(g) or math.copysign(1.0, g) != math.copysign(1.0, g0):
        return
    reach = g + op.trim_target
    raise TrimError(f"{op.trim} trim {op.trim_label}: beyond the rotor's reach within the linear polar — the "
                    f"{'most' if direction > 0 else 'least'} {quantity} it makes before a section reaches the airfoil's "
                    f"alpha_limit_deg = {np.degrees(limit):.3g} deg (stall) is {reach:.5g} {unit} (collective "
                    f"{ok / DEG_TO_RAD:.4g} deg) at V = {op.airspeed_m_s:.4g} m/s, "
                    f"{rad_s_to_rpm(op.rotor_speed_rad_s):.5g} rpm")


def _trim(case: Case, losses: bool = True) -> TrimResult:
    """Trim the case's propeller as its operating point says (docs/operating-points.md): windmilling (zero mean
    shaft torque), a given collective, or the collective of a given thrust or shaft power, by a
    safeguarded secant iteration in the collective window.

    Windmilling: the torque must reach ``settings.trim.tolerance`` times the torque that one degree
    of collective makes; thrust and power: their target to ``tolerance`` relative (of the slope per
    degree for a zero target).  A powered trim whose sections need angles of attack beyond the
    linear polar's limit is refused.  Raises ``TrimError`` if the target lies outside the
    collective window or the iteration does not converge.
    """
    prop, op = case.propeller, case.operating_point
    ts = case.settings.trim
    lo_bound, hi_bound = ts.collective_min_rad, ts.collective_max_rad
    window = f"[{lo_bound / DEG_TO_RAD:.3g}, {hi_bound / DEG_TO_RAD:.3g}] deg"
    where = f"at V = {op.airspeed_m_s:.4g} m/s, {rad_s_to_rpm(op.rotor_speed_rad_s):.5g} rpm"
    what = f"{op.trim} trim" if op.trim != "collective" else "collective trim"
    per_degree_torque = math.nan
    if op.trim == "collective":
        steady = steady_hub_loads(case, op.trim_target, losses=losses)
        return TrimResult(op.trim_target, float(steady.loads[0]), float(steady.loads[3]), per_degree_torque, 1,
                          steady.state.blade_qpos, steady.inflow, op.trim, op.trim_target)
    g_of, quantity, unit, target_scale = _residual(case)
    target_text = "" if target_scale is None else f" of {op.trim_target:.6g} {unit}"
    history: list[tuple[float, float]] = []  # (collective, residual)
    steadies: dict[float, Steady] = {}
    below: tuple[float, float] | None = None  # a point with negative residual
    above: tuple[float, float] | None = None  # a point with positive residual

    def evaluate(beta):
        nonlocal below, above
        start = None
        if steadies and has_inflow(case.aero_model):  # warm start from the nearest collective's inflow
            start = steadies[min(steadies, key=lambda b: abs(b - beta))].inflow.velocity_m_s
        steady = steady_hub_loads(case, beta, start, losses)
        steadies[beta] = steady
        g = g_of(steady.loads)
        if not math.isfinite(g):
            raise TrimError(f"{what} did not converge: non-finite {quantity} at collective "
                            f"{beta / DEG_TO_RAD:.4g} deg {where}")
        history.append((beta, g))
        if g < 0.0:
            below = (beta, g)
        elif g > 0.0:
            above = (beta, g)
        return g

    b0 = min(max(initial_collective(prop, op), lo_bound), hi_bound)
    b1 = b0 + DEG_TO_RAD if b0 + DEG_TO_RAD <= hi_bound else b0 - DEG_TO_RAD
    g0, g1 = evaluate(b0), evaluate(b1)
    per_degree = abs(g1 - g0) / abs(b1 - b0) * DEG_TO_RAD
    if per_degree == 0.0:
        raise TrimError(f"{what} did not converge: the {quantity} does not change with collective {where}")
    # thrust and power to the tolerance relative to their target; a target near zero (below a
    # thousandth of what one degree changes) relative to that change instead, above rounding
    tolerance = ts.tolerance * (per_degree if target_scale is None else max(target_scale, 1e-3 * per_degree))
    for iteration in range(ts.max_iterations + 1):
        (ba, ga), (bb, gb) = history[-2], history[-1]
        if abs(gb) <= tolerance:
            steady = steadies[bb]
            loads = steady.loads
            torque_slope = per_degree if op.trim == "windmilling" else math.nan
            return TrimResult(bb, float(loads[0]), float(loads[3]), torque_slope, len(history),
                              steady.state.blade_qpos, steady.inflow, op.trim, op.trim_target)
        if iteration == ts.max_iterations:
            break
        new = bb - gb * (bb - ba) / (gb - ga) if gb != ga else math.nan
        if below is not None and above is not None:
            lo, hi = sorted((below[0], above[0]))
            if not (lo < new < hi):  # regula falsi between the bracketing points
                new = below[0] - below[1] * (above[0] - below[0]) / (above[1] - below[1])
        elif not (lo_bound <= new <= hi_bound):
            edge = lo_bound if not new > lo_bound else hi_bound
            if edge in (h[0] for h in history) or math.copysign(1.0, evaluate(edge)) == math.copysign(1.0, gb):
                reach = f"{quantity}{target_text}" if target_scale is not None else f"zero {quantity}"
                raise TrimError(f"{what} did not converge: {reach} needs a collective outside the window {window} "
                                f"{where}")
            continue
        evaluate(new)
    beta, g = history[-1]
    raise TrimError(f"{what} did not converge in {ts.max_iterations} iterations {where} "
                    f"({quantity} off by {g:.4g} {unit} at {beta / DEG_TO_RAD:.6g} deg, tolerance {tolerance:.3g} {unit})")


def section_angles_of_attack(case: Case, trim: TrimResult) -> tuple[np.ndarray, np.ndarray]:
    """The sections' steady angles of attack at a trim [rad] and their radii [m] (kernel order)."""
    prop, op = case.propeller, case.operating_point
    cm = build_model(prop, trim.collective_rad, case.blades, case.settings)
    inflow = trim.inflow.velocity_m_s if trim.inflow is not None else None
    alpha = steady_angles(cm, op.rotor_speed_rad_s, prop.spin_sign, op.airspeed_m_s, trim.blade_qpos, inflow)
    return alpha, cm.sections.radius_m


def _check_stall(case: Case, trim: TrimResult) -> None:
    """Refuse a powered trim that needs angles of attack beyond the linear polar's limit."""
    limit = case.propeller.airfoil.alpha_limit_rad
    alpha, radius = section_angles_of_attack(case, trim)
    worst = int(np.argmax(np.abs(alpha)))
    if abs(alpha[worst]) > limit:
        op = case.operating_point
        raise TrimError(f"{op.trim} trim {op.trim_label}: the rotor cannot reach it within the linear polar — "
                        f"the section at r = {radius[worst]:.3g} m needs an angle of attack of {np.degrees(alpha[worst]):.3g} "
                        f"deg, beyond the airfoil's alpha_limit_deg = {np.degrees(limit):.3g} deg (stall) at "
                        f"V = {op.airspeed_m_s:.4g} m/s, {rad_s_to_rpm(op.rotor_speed_rad_s):.5g} rpm")


def rotor_properties(prop: Propeller, settings) -> dict:
    """The rigid-body part and the spin of a propeller, as an aircraft's hubs carry it: ``mass_kg``,
    ``polar_inertia_kg_m2``, ``diametral_inertia_kg_m2`` (from MuJoCo's mass matrix at the
    windmilling collective of its reference point, whatever trim that point asks for),
    ``rotor_speed_rad_s`` and ``rotation``."""
    windmilling = replace(prop.reference, trim="windmilling", trim_target=None)
    trim = trim_rotor(Case(prop, windmilling, "rigid", "quasi-steady", settings))
    cm = build_model(prop, trim.collective_rad, "rigid", settings)
    mass, diametral = cm.rotor_mass_properties()
    return {"mass_kg": mass, "polar_inertia_kg_m2": cm.polar_inertia_kg_m2, "diametral_inertia_kg_m2": diametral,
            "rotor_speed_rad_s": prop.reference.rotor_speed_rad_s, "rotation": prop.rotation}
