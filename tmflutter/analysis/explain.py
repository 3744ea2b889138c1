"""Flutter-point sensitivities (docs/theory.md#why-a-flutter-point-moves): the first-order change of the pylon's ω_stab and of the
aircraft's V_F with each propeller derivative, from the eigenvalue derivative of the p-k problem.

At the critical root p = σ + iω the dynamic matrix A(p; ω, c) = p²M + p(C − Q_d(ω)) + K − Q_s(ω)
(the p-k split of the loads: Q_s = Re Q, Q_d = Im Q / ω, evaluated at ω = Im p) is singular, with
right and left null vectors v and u.  A change δc of a parameter moves the root by δp with

    uᴴ (A_p δp + A_ω Im δp + A_c δc) v = 0,      A_p = 2pM + C − Q_d(ω),  A_ω = ∂A/∂ω at fixed p,

two real equations for Re δp and Im δp (the loads follow the root's frequency, so δp is not a
complex-linear function of the perturbation).  The flutter point is where σ = 0 on its path: the
support frequency f of the pylon's diagonal (ω_stab = 2π f) or the airspeed V of the aircraft;
holding σ = 0, ∂f/∂c = −(∂σ/∂c)/(∂σ/∂f), ∂V_F/∂c = −(∂σ/∂c)/(∂σ/∂V).

A derivative C_k perturbs H as its linear fit does (``derivatives.derivatives_from_matrices``):
a displacement derivative adds q∞ S [D] C_k to one real entry of H, a rate derivative adds
iω q∞ S [D] (R/V) C_k.  For the aircraft the same ΔC_k holds at every airspeed (the dimensional
change scales with q∞ and V).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.interpolate import CubicSpline

from ..derivatives import ALL_DERIVATIVES, derivative_index, fit_derivatives
from ..errors import InputError
from ..inputs.pylon import PylonModel
from ..transfer_matrix import TransferMatrix
from ..units import HZ_TO_RAD_S
from .aircraft.flutter import AircraftProblem, aircraft_flutter
from .flutter import pk_solve
from .pylon import find_f_stab, generalized_aero, gyroscopic, hub_motion, pylon_modes

# The flutter speed is solved this tightly before it is differentiated (the pylon's vertex is
# ``find_f_stab``'s, to ``pylon.VERTEX_TOLERANCE``: the pylon command's own number).
FLUTTER_SPEED_TOLERANCE = 1e-9  # [m/s]


def derivative_shift(name: str, airspeed_m_s: float, density_kg_m3: float, radius_m: float) -> tuple[np.ndarray, np.ndarray]:
    """(S, D), each (6, 6): the change of H(iω) = S + iω D per unit change of the derivative ``name``
    at an operating point, as the linear fit H ≈ H0 + iω H1 carries it."""
    i, j, rate = derivative_index(name)
    q = 0.5 * density_kg_m3 * airspeed_m_s**2
    norm = q * math.pi * radius_m**2 * (2.0 * radius_m if i >= 3 else 1.0)
    S, D = np.zeros((6, 6)), np.zeros((6, 6))
    if rate:
        D[i, j] = norm * radius_m / airspeed_m_s
    else:
        S[i, j] = norm
    return S, D


def with_derivative_changed(tm: TransferMatrix, changes: dict, ops=None) -> TransferMatrix:
    """``tm`` with its H moved as the linear fit moves under derivative changes ``changes``
    (name → ΔC) at the operating points ``ops`` (default all)."""
    H = tm.H.copy()
    for k in range(tm.n_operating_points) if ops is None else ops:
        for name, delta in changes.items():
            S, D = derivative_shift(name, tm.airspeed_m_s[k], tm.density_kg_m3[k], tm.radius_m)
            H[k] += delta * (S[None] + 1j * tm.omega_rad_s[:, None, None] * D[None])
    return replace(tm, H=H)


ENTRY_NAMES = [f"H[{load},{dof}]" for load in ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
               for dof in ("x", "y", "z", "phi", "theta", "psi")]


def _entry_changes(project, p: complex, w: float) -> list:
    """∂A/∂(Re H_ij) and ∂A/∂(Im H_ij) at the critical frequency for every entry, (72 matrices):
    a change δh of H_ij(iω) at ω is, in the p-k split, a stiffness change Re δh and a damping change
    Im δh / ω (``project`` maps a 6 × 6 hub matrix onto the problem's coordinates)."""
    out = []
    for i in range(6):
        for j in range(6):
            E = np.zeros((6, 6))
            E[i, j] = 1.0
            P = project(E)
            out += [-P, -(p / w) * P]
    return out


def _entry_gradient(values: np.ndarray) -> dict:
    """{entry name: [∂/∂Re, ∂/∂Im]} from the 72 values in ``_entry_changes``' order."""
    return {name: [float(values[2 * k]), float(values[2 * k + 1])] for k, name in enumerate(ENTRY_NAMES)}


def _null_vectors(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Left and right null vectors (u, v) of a (nearly) singular square matrix."""
    U, _, Vh = np.linalg.svd(A)
    return U[:, -1], Vh[-1].conj()


def root_shifts(A_p: np.ndarray, A_w: np.ndarray, changes: list, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """δp of a p-k root per unit of each parameter, from ``changes`` (∂A/∂c at fixed p and ω)."""
    a, b = u.conj() @ A_p @ v, u.conj() @ A_w @ v
    J = np.array([[a.real, -a.imag + b.real], [a.imag, a.real + b.imag]])
    out = []
    for dA in changes:
        r = u.conj() @ dA @ v
        x, y = np.linalg.solve(J, [-r.real, -r.imag])
        out.append(complex(x, y))
    return np.array(out)


@dataclass(frozen=True)
class FlutterGradient:
    """The gradient of a flutter quantity with the propeller derivatives.

    Parameters
    ----------
    model : {"pylon", "aircraft"}
    quantity : str
        ``omega_stab_rad_s`` or ``V_F_m_s``.
    value : float
        The quantity itself (solved tightly).
    gradient : dict of str to float
        ∂quantity/∂C_k per unit of each derivative [rad/s or m/s].
    frequency_hz : float
        The critical root's frequency.
    airspeed_m_s : float
        Where the derivatives are taken: the operating point (pylon) or V_F (aircraft).
    root : complex
        The critical p-k root there [1/s].
    entries : dict
        ``H[load,dof]`` → [∂/∂Re H_ij, ∂/∂Im H_ij] of the quantity, H taken at the critical frequency
        (the first-order change depends on H there only) [per N/m, N/rad, N m/m or N m/rad].
    """

    model: str
    quantity: str
    value: float
    gradient: dict
    frequency_hz: float
    airspeed_m_s: float
    root: complex = complex("nan")
    entries: dict | None = None

    def linear_change(self, changes: dict) -> dict:
        """Each derivative's share Σ ∂/∂C_k ΔC_k of a change, and their sum."""
        contributions = {k: self.gradient[k] * changes[k] for k in self.gradient}
        return {"contributions": contributions, "linear_change": float(sum(contributions.values()))}


def pylon_gradient(tm: TransferMatrix, model: PylonModel, op: int = 0, names=ALL_DERIVATIVES) -> FlutterGradient:
    """∂ω_stab/∂C_k of the pylon's vertex at operating point ``op``."""
    vertex = find_f_stab(tm, model, op)
    if not math.isfinite(vertex.f_stab_hz):
        raise InputError(f"{tm.label} has no stability vertex on the pylon map: nothing to explain")
    f = vertex.f_stab_hz
    modes = pylon_modes(tm, model, np.array([f]), np.array([f]), op)
    crit = int(np.argmax(modes.result.p[0].real / np.abs(modes.result.p[0])))
    p = complex(modes.result.p[0, crit])
    # the vertex is the crossing Re p = 0 itself, where the flutter flag (Re p/|p| > 1e-9) is just off
    if modes.whirl[0, crit] is None or modes.divergent[0] or abs(p.real) > 1e-6 * abs(p):
        raise InputError(f"{tm.label}'s pylon vertex is not a whirl-flutter crossing (static divergence, or no "
                         "oscillatory root at Re p = 0): its gradient is not explained by this method")
    table = generalized_aero(tm, model.pivot_distance_m, op)
    M, G = model.inertia, gyroscopic(tm, op)

    def A(pp, w, ff):
        K = model.stiffness(ff, ff)
        C = model.damping(K) + G
        return pp * pp * M + pp * (C - table.damping_part(w)) + K - table.stiffness_part(w)

    w = abs(p.imag)
    hw, hf = 1e-6 * w, 1e-6 * f
    K = model.stiffness(f, f)
    A_p = 2 * p * M + model.damping(K) + G - table.damping_part(w)
    A_w = (A(p, w + hw, f) - A(p, w - hw, f)) / (2 * hw)
    A_f = (A(p, w, f + hf) - A(p, w, f - hf)) / (2 * hf)
    u, v = _null_vectors(A(p, w, f))
    T = hub_motion(model.pivot_distance_m)
    V, rho = float(tm.airspeed_m_s[op]), float(tm.density_kg_m3[op])
    changes = []
    for name in names:
        S, D = derivative_shift(name, V, rho, tm.radius_m)
        changes.append(-(T.T @ S @ T) - p * (T.T @ D @ T))
    entries = _entry_changes(lambda E: T.T @ E @ T, p, w)
    dp = root_shifts(A_p, A_w, [A_f] + changes + entries, u, v)
    df = -dp[1:].real / dp[0].real
    return FlutterGradient("pylon", "omega_stab_rad_s", HZ_TO_RAD_S * f,
                           {n: float(HZ_TO_RAD_S * g) for n, g in zip(names, df[:len(names)])}, w / HZ_TO_RAD_S, V, p,
                           _entry_gradient(HZ_TO_RAD_S * df[len(names):]))


def _critical_root(problem: AircraftProblem, V: float, p0: complex) -> tuple[complex, np.ndarray]:
    """The p-k root of one mode at V, from a start near it."""
    res = pk_solve(problem.M, problem.C, problem.K, problem.loads_at(V), np.array([p0]), tolerance=1e-12,
                   pick_first=False)
    return complex(res.p[0]), res.vectors[:, 0]


def aircraft_flutter_point(aircraft, tm: TransferMatrix, speed_step_m_s: float = 1.0, near=None):
    """V_F solved to ``FLUTTER_SPEED_TOLERANCE`` by regula falsi (Illinois) on the critical mode's
    Re p within a sign-changing bracket — the refined sweep's crossing, or one found around ``near``
    = (V_F, p) of a nearby solution (a slightly changed H: no sweep), inside the identified range;
    the mode's shape is checked at every step (MAC ≥ 0.9).  Returns (V_F, p at V_F, the problem)."""
    problem = AircraftProblem.build(aircraft, tm)
    if near is None:
        V = tm.airspeed_m_s
        speeds = np.arange(V.min(), V.max() + 1e-9, speed_step_m_s)
        if speeds[-1] < V.max() - 1e-9:
            speeds = np.append(speeds, V.max())
        result = aircraft_flutter(aircraft, speeds, tm, refined=True)
        if not math.isfinite(result.V_F_m_s):
            raise InputError(f"{tm.label} does not flutter on the aircraft within {speeds[0]:g}–{speeds[-1]:g} "
                             "m/s: nothing to explain")
        sweep = result.sweep
        j = sweep.labels.index(result.critical_label)
        i = min(max(int(np.searchsorted(sweep.airspeed_m_s, result.V_F_m_s)) - 1, 0), len(sweep.airspeed_m_s) - 2)
        (V0, p0), (V1, p1) = ((sweep.airspeed_m_s[k], sweep.p[k, j]) for k in (i, i + 1))
    else:
        V_near, p_near = near
        lo, hi = float(problem.coupling.V[0]), float(problem.coupling.V[-1])
        span = 0.5
        while True:  # a bracket of the crossing around the nearby solution, within the identified range
            V0, V1 = max(lo, V_near - span), min(hi, V_near + span)
            p0, p1 = (_critical_root(problem, V, p_near)[0] for V in (V0, V1))
            if p0.real * p1.real <= 0.0 or span > 8.0:
                break
            span *= 2.0
    if not p0.real * p1.real <= 0.0:
        raise InputError(f"{tm.label}: the critical mode's damping does not change sign between {V0:.6g} and "
                         f"{V1:.6g} m/s: no flutter point to explain there")
    shape = _critical_root(problem, V0, p0)[1]  # the mode followed: its shape at the bracket's start
    side = 0
    for _ in range(60):  # regula falsi (Illinois) on σ(V), the bracket kept
        if abs(V1 - V0) <= FLUTTER_SPEED_TOLERANCE:
            break
        V2 = V1 - p1.real * (V1 - V0) / (p1.real - p0.real) if p1.real != p0.real else 0.5 * (V0 + V1)
        p2, v2 = _critical_root(problem, V2, p1 if abs(V2 - V1) < abs(V2 - V0) else p0)
        mac = abs(np.vdot(shape, v2)) ** 2 / (np.vdot(shape, shape).real * np.vdot(v2, v2).real)
        if mac < 0.9:  # another mode's root (the twin's engine pitch pair lies 0.1 Hz apart)
            raise InputError(f"{tm.label}: tracking the critical mode to its flutter point lost it (MAC {mac:.2f} "
                             f"at {V2:.6g} m/s)")
        if p2.real * p1.real < 0.0:
            (V0, p0), (V1, p1) = (V1, p1), (V2, p2)
            side = 0
        else:
            V1, p1 = V2, p2
            if side == 1:
                p0 = complex(0.5 * p0.real, p0.imag)  # Illinois: halve the stale end's weight
            side = 1
        if abs(p2.real) <= 1e-14 * abs(p2):
            break
    if abs(p1.real) > 1e-6 * abs(p1):
        raise InputError(f"{tm.label}: the flutter point did not converge (Re p = {p1.real:.2e} at {V1:.6g} m/s)")
    return float(V1), complex(p1), problem


def aircraft_gradient(aircraft, tm: TransferMatrix, names=ALL_DERIVATIVES, speed_step_m_s: float = 1.0,
                      near=None) -> FlutterGradient:
    """∂V_F/∂C_k of the aircraft's flutter point, each ΔC_k the same at every airspeed (``near``:
    a known flutter point (V_F, p), e.g. a sweep's V_F with p = 2πi f_F, saves the sweep)."""
    V_F, p, problem = aircraft_flutter_point(aircraft, tm, speed_step_m_s, near)
    M, C, K = problem.M, problem.C, problem.K

    def A(pp, w, VV):
        loads = problem.loads_at(VV)
        return pp * pp * M + pp * (C - loads.damping_part(np.array(w))) + K - loads.stiffness_part(np.array(w))

    w = abs(p.imag)
    hw, hV = 1e-6 * w, 1e-5 * V_F
    loads = problem.loads_at(V_F)
    A_p = 2 * p * M + C - loads.damping_part(np.array(w))
    A_w = (A(p, w + hw, V_F) - A(p, w - hw, V_F)) / (2 * hw)
    Va, Vb = min(V_F + hV, float(problem.coupling.V[-1])), max(V_F - hV, float(problem.coupling.V[0]))
    A_V = (A(p, w, Va) - A(p, w, Vb)) / (Va - Vb)  # (one-sided at the identified range's end)
    u, v = _null_vectors(A(p, w, V_F))
    phi = aircraft.hub_shapes
    rho = problem.density_kg_m3
    changes = []
    for name in names:
        S, D = derivative_shift(name, V_F, rho, tm.radius_m)
        S_gen = sum(ph.T @ S @ ph for ph in phi)
        D_gen = sum(ph.T @ D @ ph for ph in phi)
        changes.append(-S_gen - p * D_gen)
    entries = _entry_changes(lambda E: sum(ph.T @ E @ ph for ph in phi), p, w)
    dp = root_shifts(A_p, A_w, [A_V] + changes + entries, u, v)
    dV = -dp[1:].real / dp[0].real
    return FlutterGradient("aircraft", "V_F_m_s", V_F, {n: float(g) for n, g in zip(names, dV[:len(names)])},
                           w / HZ_TO_RAD_S, V_F, p, _entry_gradient(dV[len(names):]))


def derivatives_at(tm: TransferMatrix, airspeed_m_s: float, op: int | None = None) -> dict:
    """The 16 derivatives at operating point ``op``, or at an airspeed between the identified ones
    (cubic in airspeed, as H is)."""
    d = fit_derivatives(tm)
    if op is not None:
        return {n: float(d.values[n][op]) for n in ALL_DERIVATIVES}
    order = np.argsort(tm.airspeed_m_s)
    Vs = np.asarray(tm.airspeed_m_s)[order]
    if not (Vs[0] - 1e-9 <= airspeed_m_s <= Vs[-1] + 1e-9):
        raise InputError(f"airspeed {airspeed_m_s:.4g} m/s is outside {tm.label}'s identified range "
                         f"{Vs[0]:.4g}–{Vs[-1]:.4g} m/s")
    out = {}
    for n in ALL_DERIVATIVES:
        y = np.asarray(d.values[n])[order]
        out[n] = float(CubicSpline(Vs, y)(airspeed_m_s)) if len(Vs) >= 4 else float(np.interp(airspeed_m_s, Vs, y))
    return out


def check_comparable(tm: TransferMatrix, reference: TransferMatrix, op: int | None = None) -> None:
    """Refuse a reference flown otherwise: at operating point ``op`` (the pylon) or at every one
    (the aircraft, which needs the same airspeeds) the same airspeed, rotor speed and density —
    a split of the change into the derivatives' shares compares blades, not flight conditions."""
    pairs = [(op, op)] if op is not None else None
    if pairs is None:
        if len(tm.airspeed_m_s) != len(reference.airspeed_m_s):
            raise InputError(f"{tm.label} has {len(tm.airspeed_m_s)} operating points, the reference "
                             f"{reference.label} {len(reference.airspeed_m_s)}: compare files flown alike")
        pairs = list(zip(np.argsort(tm.airspeed_m_s), np.argsort(reference.airspeed_m_s)))
    for i, j in pairs:
        for what, unit, a, b in (("airspeed", "m/s", tm.airspeed_m_s, reference.airspeed_m_s),
                                 ("rotor speed", "rad/s", tm.rotor_speed_rad_s, reference.rotor_speed_rad_s),
                                 ("density", "kg/m^3", tm.density_kg_m3, reference.density_kg_m3)):
            if not math.isclose(float(a[i]), float(b[j]), rel_tol=1e-9):
                raise InputError(f"{tm.label} is at {what} {float(a[i]):.6g} {unit}, the reference {reference.label} at "
                                 f"{float(b[j]):.6g} {unit}: compare files flown alike")


def explanation(solve, derivatives_of, tm: TransferMatrix, reference: TransferMatrix | None = None) -> dict:
    """The JSON form of ``tmflutter explain``: the file's gradient (``solve(tm)`` → FlutterGradient)
    and derivatives (``derivatives_of(tm, gradient)``); with a reference, the change split at the
    reference's flutter point: actual_change, changes (ΔC_k), contributions, linear_change, residual."""
    base = solve(reference if reference is not None else tm)
    out = {"model": base.model, "quantity": base.quantity, "file": tm.label}
    if reference is None:
        out.update(value=base.value, frequency_hz=base.frequency_hz, airspeed_m_s=base.airspeed_m_s,
                   gradient=base.gradient, derivatives=derivatives_of(tm, base), h_gradient=base.entries)
        return out
    mine = solve(tm)
    changes = {n: derivatives_of(tm, base)[n] - c for n, c in derivatives_of(reference, base).items()}
    split = base.linear_change(changes)
    actual = mine.value - base.value
    out.update(value=mine.value, frequency_hz=mine.frequency_hz, airspeed_m_s=base.airspeed_m_s,
               reference=reference.label, reference_value=base.value, gradient=base.gradient,
               derivatives=derivatives_of(tm, base), actual_change=actual, changes=changes,
               contributions=split["contributions"], linear_change=split["linear_change"],
               residual=actual - split["linear_change"], h_gradient=base.entries)
    return out


def explain_pylon(tm: TransferMatrix, model: PylonModel, reference: TransferMatrix | None = None, op: int = 0) -> dict:
    """``tmflutter explain --model pylon``: ω_stab's gradient with the derivatives at operating point
    ``op``, or — with a reference flown alike — the change against it split into their shares."""
    for t in (tm, reference):
        if t is not None and not 0 <= op < t.n_operating_points:
            raise InputError(f"--op {op} is out of range: {t.label} holds {t.n_operating_points} operating points")
    if reference is not None:
        check_comparable(tm, reference, op)
    return explanation(lambda t: pylon_gradient(t, model, op), lambda t, g: derivatives_at(t, g.airspeed_m_s, op),
                       tm, reference)


def explain_aircraft(tm: TransferMatrix, aircraft, reference: TransferMatrix | None = None) -> dict:
    """``tmflutter explain --model aircraft``: V_F's gradient with the derivatives at the flutter
    speed, or the change against a reference flown at the same airspeeds split into their shares."""
    if reference is not None:
        check_comparable(tm, reference)
    return explanation(lambda t: aircraft_gradient(aircraft, t), lambda t, g: derivatives_at(t, g.airspeed_m_s),
                       tm, reference)


def explanation_lines(out: dict, what: str, reference_name: str | None = None) -> list[str]:
    """The human form of an explanation: the value, then the gradient (largest share first) or the
    change and the eight largest shares."""
    symbol, unit = ("ω_stab", "rad/s") if out["model"] == "pylon" else ("V_F", "m/s")
    lines = [f"{out['file']} on {what}: {symbol} = {out['value']:.6g} {unit} (critical root "
             f"{out['frequency_hz']:.4g} Hz, derivatives at {out['airspeed_m_s']:.5g} m/s)"]
    if "reference" not in out:
        lines.append(f"{'derivative':<11}{'C':>14}{'∂/∂C [' + unit + ']':>18}")
        for n, g in sorted(out["gradient"].items(), key=lambda kv: -abs(kv[1] * out["derivatives"][kv[0]])):
            lines.append(f"{n:<11}{out['derivatives'][n]:14.6g}{g:18.6g}")
        return lines
    lines.append(f"against {reference_name or out['reference']} ({symbol} = {out['reference_value']:.6g} {unit}): "
                 f"Δ{symbol} = {out['actual_change']:+.6g} {unit}, linear {out['linear_change']:+.6g}, residual "
                 f"{out['residual']:+.3g}")
    lines.append(f"{'derivative':<11}{'ΔC':>14}{'share [' + unit + ']':>16}")
    for n, c in sorted(out["contributions"].items(), key=lambda kv: -abs(kv[1]))[:8]:
        lines.append(f"{n:<11}{out['changes'][n]:14.6g}{c:16.6g}")
    return lines
