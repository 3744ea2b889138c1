"""Windmilling trim: the collective pitch at which the mean shaft torque vanishes."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import TrimError
from ..inputs.case import Case
from ..inputs.propeller import OperatingPoint, Propeller
from ..units import DEG_TO_RAD, rad_s_to_rpm
from .mjmodel import build_model
from .simulate import SteadyState, steady_state


@dataclass(frozen=True)
class TrimResult:
    """A converged windmilling trim.

    Parameters
    ----------
    collective_rad : float
        Collective pitch [rad] (blade pitch at radius r is collective + twist(r)).
    thrust_N, torque_Nm : float
        Mean hub loads Fx [N] and Mx [N m] on the nacelle at the trim.
    torque_per_degree_Nm : float
        d(torque)/d(collective) per degree [N m], the scale of the tolerance.
    evaluations : int
        Number of torque evaluations.
    blade_qpos : (n_hinges,) float
        Blade hinge angles of the deformed equilibrium at the trim [rad] (empty for rigid blades).
    """

    collective_rad: float
    thrust_N: float
    torque_Nm: float
    torque_per_degree_Nm: float
    evaluations: int
    blade_qpos: np.ndarray = field(default_factory=lambda: np.zeros(0))


def steady_hub_loads(case: Case, collective_rad: float) -> SteadyState:
    """The steady state of the case's propeller at a collective [rad]: blade equilibrium and hub
    loads [Fx, Fy, Fz, Mx, My, Mz] on the nacelle."""
    prop, op = case.propeller, case.operating_point
    cm = build_model(prop, collective_rad, case.blades, case.settings)
    return steady_state(cm, op.rotor_speed_rad_s, prop.spin_sign, op.airspeed_m_s, op.density_kg_m3, case.aero_model)


def initial_collective(prop: Propeller, op: OperatingPoint) -> float:
    """Collective that puts the 75 % radius section at zero geometric angle of attack [rad]."""
    r = 0.75 * prop.radius_m
    return math.atan2(op.airspeed_m_s, op.rotor_speed_rad_s * r) - float(prop.blade.twist(r))


def trim_windmilling(case: Case) -> TrimResult:
    """Find the collective of zero mean shaft torque by a safeguarded secant iteration.

    The torque must reach ``settings.trim.tolerance`` times the torque that one degree of
    collective makes.  Raises ``TrimError`` if the root lies outside the collective window or the
    iteration does not converge.
    """
    prop, op = case.propeller, case.operating_point
    ts = case.settings.trim
    lo_bound, hi_bound = ts.collective_min_rad, ts.collective_max_rad
    window = f"[{lo_bound / DEG_TO_RAD:.3g}, {hi_bound / DEG_TO_RAD:.3g}] deg"
    where = f"at V = {op.airspeed_m_s:.4g} m/s, {rad_s_to_rpm(op.rotor_speed_rad_s):.5g} rpm"
    history: list[tuple[float, float, float]] = []  # (collective, torque, thrust)
    equilibria: dict[float, np.ndarray] = {}
    below: tuple[float, float] | None = None  # a point with negative torque
    above: tuple[float, float] | None = None  # a point with positive torque

    def evaluate(beta):
        nonlocal below, above
        steady = steady_hub_loads(case, beta)
        loads = steady.loads
        equilibria[beta] = steady.blade_qpos
        q = float(loads[3])
        if not math.isfinite(q):
            raise TrimError(f"windmilling trim did not converge: non-finite torque at collective "
                            f"{beta / DEG_TO_RAD:.4g} deg {where}")
        history.append((beta, q, float(loads[0])))
        if q < 0.0:
            below = (beta, q)
        elif q > 0.0:
            above = (beta, q)
        return q

    b0 = min(max(initial_collective(prop, op), lo_bound), hi_bound)
    b1 = b0 + DEG_TO_RAD if b0 + DEG_TO_RAD <= hi_bound else b0 - DEG_TO_RAD
    q0, q1 = evaluate(b0), evaluate(b1)
    per_degree = abs(q1 - q0) / abs(b1 - b0) * DEG_TO_RAD
    if per_degree == 0.0:
        raise TrimError(f"windmilling trim did not converge: the shaft torque does not change with collective {where}")
    tolerance = ts.tolerance * per_degree
    for iteration in range(ts.max_iterations + 1):
        (ba, qa, _), (bb, qb, thrust) = history[-2], history[-1]
        if abs(qb) <= tolerance:
            return TrimResult(bb, thrust, qb, per_degree, len(history), equilibria[bb])
        if iteration == ts.max_iterations:
            break
        new = bb - qb * (bb - ba) / (qb - qa) if qb != qa else math.nan
        if below is not None and above is not None:
            lo, hi = sorted((below[0], above[0]))
            if not (lo < new < hi):  # regula falsi between the bracketing points
                new = below[0] - below[1] * (above[0] - below[0]) / (above[1] - below[1])
        elif not (lo_bound <= new <= hi_bound):
            edge = lo_bound if not new > lo_bound else hi_bound
            if edge in (h[0] for h in history) or math.copysign(1.0, evaluate(edge)) == math.copysign(1.0, qb):
                raise TrimError(f"windmilling trim did not converge: zero torque needs a collective outside "
                                f"the window {window} {where}")
            continue
        evaluate(new)
    beta, q, _ = history[-1]
    raise TrimError(f"windmilling trim did not converge in {ts.max_iterations} iterations {where} "
                    f"(torque {q:.4g} N m at {beta / DEG_TO_RAD:.6g} deg, tolerance {tolerance:.3g} N m)")
