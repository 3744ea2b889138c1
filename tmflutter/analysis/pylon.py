"""The simplified 2-DOF pylon model (docs/theory.md#the-simplified-pylon-model): stability map over the support frequencies, ω_stab.

A rigid nacelle pitches (θ) and yaws (ψ) on springs about a pivot a behind the rotor plane.  The
hub then moves by x_hub = T q with q = [θ, ψ]:

    z_hub = −a θ,   y_hub = +a ψ,   θ_hub = θ,   ψ_hub = ψ,

and the propeller's hub loads act on the pivot through Tᵀ (M_θ = My − a Fz, M_ψ = Mz + a Fy), so
the generalized aerodynamic matrix is Q(iω) = Tᵀ H(iω) T.  The rotor's angular momentum
h = I_x σΩ e_x adds the gyroscopic moments M_θ = −σ I_x Ω ψ̇, M_ψ = +σ I_x Ω θ̇ (σ = −1 for a
clockwise rotor).  The equation [p² I + p (C + G) + K − Q] q = 0 is solved by ``flutter.pk_solve``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from ..conventions import angular_momentum, finite_or_none, spin_sign, whirl_sense
from ..errors import InputError
from ..inputs.pylon import PylonModel
from ..transfer_matrix import TransferMatrix
from ..units import HZ_TO_RAD_S
from .flutter import FrequencyTable, PKResult, pk_solve, quadratic_eigenvalues


def hub_motion(pivot_distance_m: float) -> np.ndarray:
    """T (6, 2): hub motion [x, y, z, φ, θ, ψ] per unit pivot rotation [θ, ψ]."""
    a = pivot_distance_m
    T = np.zeros((6, 2))
    T[2, 0], T[4, 0] = -a, 1.0
    T[1, 1], T[5, 1] = a, 1.0
    return T


def generalized_aero(tm: TransferMatrix, pivot_distance_m: float, op: int = 0) -> FrequencyTable:
    """Q(iω) = Tᵀ H(iω) T on the base frequencies of the file, (n_freq, 2, 2) [N m/rad]."""
    T = hub_motion(pivot_distance_m)
    return FrequencyTable(tm.omega_rad_s, np.einsum("ia,fij,jb->fab", T, tm.H[op], T))


def gyroscopic(tm: TransferMatrix, op: int = 0) -> np.ndarray:
    """G (2, 2) with the rotor's gyroscopic moments −G q̇ on the left-hand side: M_θ = −σ I_x Ω ψ̇,
    M_ψ = σ I_x Ω θ̇."""
    h = angular_momentum(tm.rotation, tm.polar_inertia_kg_m2, tm.rotor_speed_rad_s[op])
    return np.array([[0.0, h], [-h, 0.0]])


# A root counts as static (real) below this |Im p|/|p|, and as unstable above this Re p/|p|: the
# rounding of an undamped system leaves Re p ≈ 1e-38 that must not read as flutter.
STATIC_TOLERANCE = 1e-9
UNSTABLE_TOLERANCE = 1e-9
# ω_stab is solved to this relative tolerance in f, once for every user: the map, the studies and
# explain's gradient (which differentiates the crossing) call the same ``find_f_stab``.
VERTEX_TOLERANCE = 1e-10


def whirl_direction(p: np.ndarray, vectors: np.ndarray, rotation: str) -> np.ndarray:
    """'forward', 'backward' or None (a static root) per root p (..., m) and mode shape [θ, ψ]
    (..., 2, m): the sense in which the hub circles in the y–z plane (y = aψ, z = −aθ), compared
    with the rotor's."""
    out = whirl_sense(vectors[..., 0, :], vectors[..., 1, :], spin_sign(rotation))
    out[np.abs(p.imag) <= STATIC_TOLERANCE * np.abs(p)] = None
    return out


def vacuum_whirl_frequencies(model: PylonModel, tm: TransferMatrix, K: np.ndarray, op: int = 0) -> np.ndarray:
    """Undamped whirl frequencies [rad/s] (..., 2) of the gyroscopic pylon without air, backward then
    forward: I_θ I_ψ ω⁴ − (I_θ K_ψ + I_ψ K_θ + h²) ω² + K_θ K_ψ = 0 with h = I_x Ω."""
    i1, i2 = model.pitch_inertia_kg_m2, model.yaw_inertia_kg_m2
    h = tm.polar_inertia_kg_m2 * tm.rotor_speed_rad_s[op]
    k1, k2 = K[..., 0, 0], K[..., 1, 1]
    b = i1 * k2 + i2 * k1 + h * h
    root = np.sqrt(np.maximum(b * b - 4 * i1 * i2 * k1 * k2, 0.0))
    return np.sqrt(np.stack([(b - root) / (2 * i1 * i2), (b + root) / (2 * i1 * i2)], axis=-1))


@dataclass(frozen=True)
class PylonModes:
    """p-k roots of the pylon at one or many support points.

    Parameters
    ----------
    result : PKResult
        Roots (..., 2) and shapes of the two tracked modes.
    whirl : (..., 2) object
        'forward', 'backward' or None (static root).
    static_roots : (..., 4) complex
        All roots of the problem at ω = 0, where the p-k equation holds for real roots exactly.
    """

    result: PKResult
    whirl: np.ndarray
    static_roots: np.ndarray

    def _unstable_roots(self):
        p = self.result.p
        return p.real > UNSTABLE_TOLERANCE * np.abs(p)

    @property
    def flutter(self) -> np.ndarray:
        """An oscillatory root in the right half plane, (...,) bool."""
        p = self.result.p
        oscillatory = np.abs(p.imag) > STATIC_TOLERANCE * np.abs(p)
        return np.any(self._unstable_roots() & oscillatory, axis=-1)

    @property
    def divergent(self) -> np.ndarray:
        """Static divergence: a positive real root, (...,) bool."""
        s = self.static_roots
        real = np.abs(s.imag) <= STATIC_TOLERANCE * np.abs(s)
        static = np.any(real & (s.real > UNSTABLE_TOLERANCE * np.abs(s)), axis=-1)
        p = self.result.p
        tracked = np.any(self._unstable_roots() & (np.abs(p.imag) <= STATIC_TOLERANCE * np.abs(p)), axis=-1)
        return static | tracked

    @property
    def unstable(self) -> np.ndarray:
        return self.flutter | self.divergent

    def to_dict(self, index=()) -> dict:
        r = self.result
        modes = []
        for j in range(r.p.shape[-1]):
            p = complex(r.p[index + (j,)])
            kind = self.whirl[index + (j,)]
            modes.append({"frequency_hz": abs(p.imag) / HZ_TO_RAD_S, "damping_ratio": -p.real / abs(p) if p else 0.0,
                          "whirl": kind, "label": f"{kind} whirl" if kind else "static",
                          "p": [p.real, p.imag], "converged": bool(r.converged[index + (j,)])})
        return {"modes": sorted(modes, key=lambda m: m["frequency_hz"]),
                "static_divergence": bool(self.divergent[index])}


def pylon_modes(tm: TransferMatrix, model: PylonModel, f_pitch_hz, f_yaw_hz, op: int = 0,
                aero: bool = True) -> PylonModes:
    """Whirl modes at support frequencies (arrays broadcast against each other) [Hz]."""
    K = model.stiffness(f_pitch_hz, f_yaw_hz)
    M = np.broadcast_to(model.inertia, K.shape)
    C = model.damping(K) + gyroscopic(tm, op)
    start = 1j * vacuum_whirl_frequencies(model, tm, K, op)
    table = generalized_aero(tm, model.pivot_distance_m, op) if aero else None
    result = pk_solve(M, C, K, table, start)
    if table is not None:
        zero = np.zeros(K.shape[:-2])
        static, _ = quadratic_eigenvalues(M, C - table.damping_part(zero), K - table.stiffness_part(zero))
    else:
        static, _ = quadratic_eigenvalues(M, C, K)
    return PylonModes(result, whirl_direction(result.p, result.vectors, tm.rotation), static)


@dataclass(frozen=True)
class StabilityVertex:
    """ω_stab/2π: the largest unstable f on the diagonal f_pitch = f_yaw [Hz] — where the critical
    root's Re p crosses zero, or the divergence boundary (``find_f_stab``); NaN if none in the map's
    range — with the whirl direction and frequency [Hz] of the critical mode there."""

    f_stab_hz: float
    critical_whirl: str | None
    critical_frequency_hz: float

    @property
    def omega_stab_rad_s(self) -> float:
        return HZ_TO_RAD_S * self.f_stab_hz


@dataclass(frozen=True)
class StabilityMap:
    """Stability over the support-frequency plane.

    Parameters
    ----------
    f_pitch_hz, f_yaw_hz : (n,) float
    damping_ratio : (n_yaw, n_pitch) float
        Least damping ratio of the two whirl modes.
    flutter, divergence : (n_yaw, n_pitch) bool
    vertex : StabilityVertex
    label : str
        Name of the transfer-matrix configuration and operating point.
    """

    f_pitch_hz: np.ndarray
    f_yaw_hz: np.ndarray
    damping_ratio: np.ndarray
    flutter: np.ndarray
    divergence: np.ndarray
    vertex: StabilityVertex
    label: str = ""

    @property
    def f_stab_hz(self) -> float:
        return self.vertex.f_stab_hz

    @property
    def omega_stab_rad_s(self) -> float:
        return self.vertex.omega_stab_rad_s

    @property
    def critical_whirl(self) -> str | None:
        return self.vertex.critical_whirl

    @property
    def critical_frequency_hz(self) -> float:
        return self.vertex.critical_frequency_hz

    def to_dict(self) -> dict:
        return {"omega_stab_rad_s": finite_or_none(self.omega_stab_rad_s),
                "f_stab_hz": finite_or_none(self.f_stab_hz), "critical_whirl": self.critical_whirl,
                "critical_frequency_hz": finite_or_none(self.critical_frequency_hz),
                "map": {"f_min_hz": float(self.f_pitch_hz[0]), "f_max_hz": float(self.f_pitch_hz[-1]),
                        "n_points": len(self.f_pitch_hz),
                        "unstable_fraction": float(np.mean(self.flutter | self.divergence)),
                        "divergence_fraction": float(np.mean(self.divergence))}}

    def plot(self, ax=None, overlay=()):
        from ..present.plots import plot_stability_map
        return plot_stability_map(self, ax=ax, overlay=overlay)


def _critical_growth(modes: PylonModes) -> np.ndarray:
    """Re p/|p| of the least damped oscillatory tracked root, (...,): positive while it flutters
    (−∞ where no tracked root is oscillatory)."""
    p = modes.result.p
    oscillatory = np.abs(p.imag) > STATIC_TOLERANCE * np.abs(p)
    growth = p.real / np.maximum(np.abs(p), np.finfo(float).tiny)
    return np.max(np.where(oscillatory, growth, -np.inf), axis=-1)


def find_f_stab(tm: TransferMatrix, model: PylonModel, op: int = 0) -> StabilityVertex:
    """ω_stab/2π: the largest unstable f on the diagonal f_pitch = f_yaw [Hz], solved to
    ``VERTEX_TOLERANCE``, with the critical mode's whirl and frequency there.

    A scan at twice the map's resolution brackets the last unstable point.  Where the instability
    there is whirl flutter, the vertex is the zero of the critical root's Re p/|p| between that point
    and the next scan point where it is negative (Brent's method: ~6 p-k solves where bisection
    takes ~30).  The unstable flag, which needs Re p/|p| > ``UNSTABLE_TOLERANCE`` to read past
    rounding, switches a little below that zero (~5e-8 relative for G5).  Where the instability is
    static divergence — a real root through p = 0, across which Re p/|p| jumps from −1 to +1 rather
    than crossing zero — the flag itself is bisected; so it is, too, if divergence turns up inside a
    flutter bracket.

    Returns NaN when the whole diagonal is stable; raises ``InputError`` when the top of the map is
    still unstable."""
    grid = model.grid
    f = np.linspace(grid.f_min_hz, grid.f_max_hz, 2 * grid.n_points)
    scan = pylon_modes(tm, model, f, f, op)
    unstable = scan.unstable
    if not np.any(unstable):
        return StabilityVertex(math.nan, None, math.nan)
    top = int(np.flatnonzero(unstable)[-1])
    if top == len(f) - 1:
        raise InputError(f"{tm.label} is still unstable at the top of "
                         f"the pylon map ({grid.f_max_hz:g} Hz): raise f_max_hz in the [map] table")
    solved = {}

    def modes_at(x: float) -> PylonModes:
        if x not in solved:
            solved[x] = pylon_modes(tm, model, np.array([x]), np.array([x]), op)
        return solved[x]

    diverged = []

    def critical_growth(x: float) -> float:
        modes = modes_at(x)
        diverged.append(bool(modes.divergent[0]))
        return float(_critical_growth(modes)[0])

    damped = np.flatnonzero(_critical_growth(scan)[top + 1:] < 0.0)  # above top all are flagged stable
    f_stab = None
    if scan.flutter[top] and not scan.divergent[top] and damped.size:
        lo, hi = float(f[top]), float(f[top + 1 + damped[0]])
        # the ends as the root finder sees them: fluttering below, damped above, neither diverging
        if critical_growth(lo) > 0.0 > critical_growth(hi) and modes_at(lo).flutter[0] and not any(diverged):
            root = brentq(critical_growth, lo, hi, xtol=VERTEX_TOLERANCE * lo)
            if not any(diverged):
                f_stab = root
    if f_stab is None:  # bisection on the unstable flag
        lo, hi = float(f[top]), float(f[top + 1])
        while hi - lo > VERTEX_TOLERANCE * lo:
            mid = 0.5 * (lo + hi)
            if modes_at(mid).unstable[0]:
                lo = mid
            else:
                hi = mid
        f_stab = lo
    modes = modes_at(f_stab)
    critical = int(np.argmax(modes.result.p[0].real / np.abs(modes.result.p[0])))
    return StabilityVertex(float(f_stab), modes.whirl[0, critical], float(modes.result.frequency_hz[0, critical]))


def stability_map(tm: TransferMatrix, model: PylonModel, op: int = 0) -> StabilityMap:
    """The stability map on the model's grid (vectorized) and its vertex ω_stab."""
    f = model.grid.frequencies_hz
    fp, fy = np.meshgrid(f, f)  # rows: yaw, columns: pitch
    modes = pylon_modes(tm, model, fp, fy, op)
    label = f"{tm.label} at {tm.airspeed_m_s[op]:.4g} m/s"
    return StabilityMap(f, f, np.min(modes.result.damping_ratio, axis=-1), modes.flutter, modes.divergent,
                        find_f_stab(tm, model, op), label)


def relative_change(value: float, reference: float) -> float:
    """(value − reference)/reference: Δω_stab (docs/theory.md#the-simplified-pylon-model, positive meaning less stable) and, in the
    sensitivity study, the change of a derivative (positive: larger magnitude, same sign); NaN
    where either is missing or the reference is zero."""
    if not (math.isfinite(value) and math.isfinite(reference)) or reference == 0.0:
        return math.nan
    return (value - reference) / reference


def pylon_point(tm: TransferMatrix, model: PylonModel, f_pitch_hz: float, f_yaw_hz: float, op: int = 0) -> dict:
    """``tmflutter pylon --at``: the whirl modes at one support point (the mode list of
    docs/conventions.md#mode-lists-in-json), refused where the p-k iteration did not converge."""
    modes = pylon_modes(tm, model, np.array([f_pitch_hz]), np.array([f_yaw_hz]), op)
    out = modes.to_dict((0,))
    out.update({"f_pitch_hz": f_pitch_hz, "f_yaw_hz": f_yaw_hz, "airspeed_m_s": float(tm.airspeed_m_s[op])})
    if not all(m["converged"] for m in out["modes"]):
        raise InputError(f"the p-k iteration did not converge at f_pitch = {f_pitch_hz:g} Hz, f_yaw = {f_yaw_hz:g} Hz")
    return out


def point_lines(out: dict, tm: TransferMatrix, op: int = 0) -> list[str]:
    """The human form of ``pylon_point``."""
    lines = [f"{tm.label} at {tm.airspeed_m_s[op]:.4g} m/s on the pylon at f_pitch = {out['f_pitch_hz']:g} Hz, "
             f"f_yaw = {out['f_yaw_hz']:g} Hz" + (" — STATIC DIVERGENCE" if out["static_divergence"] else "")]
    lines += [f"  {m['label']:15s} {m['frequency_hz']:9.4f} Hz   damping ratio {m['damping_ratio']:+.5f}"
              for m in out["modes"]]
    return lines


def map_result(tm: TransferMatrix, model: PylonModel, op: int = 0, reference: TransferMatrix | None = None,
               name: str = "the file", reference_name: str = "the reference") -> tuple[StabilityMap, dict, list[str]]:
    """``tmflutter pylon``: the stability map with its vertex, its JSON form (with Δω_stab against a
    reference's vertex) and the warnings a reader needs (no vertex in the map's range)."""
    smap = stability_map(tm, model, op)
    out = dict(smap.to_dict(), airspeed_m_s=float(tm.airspeed_m_s[op]))
    warnings = []
    if not math.isfinite(smap.f_stab_hz):
        warnings.append(f"{name} is stable on the whole diagonal {model.grid.f_min_hz:g}–{model.grid.f_max_hz:g} Hz "
                        "(ω_stab below the map's range, or none)")
    if reference is not None:
        ref = find_f_stab(reference, model, op)
        out["reference_omega_stab_rad_s"] = finite_or_none(ref.omega_stab_rad_s)
        out["d_omega_stab"] = finite_or_none(relative_change(smap.omega_stab_rad_s, ref.omega_stab_rad_s))
        if out["d_omega_stab"] is None:
            warnings.append(f"no Δω_stab: a vertex lies outside the map's range ({reference_name} or {name})")
    return smap, out, warnings


def map_lines(smap: StabilityMap, out: dict, reference_name: str = "the reference") -> list[str]:
    """The human form of ``map_result``."""
    lines = []
    if math.isfinite(smap.f_stab_hz):
        lines.append(f"{smap.label}: ω_stab = {smap.omega_stab_rad_s:.4f} rad/s (f_stab = {smap.f_stab_hz:.4f} Hz), "
                     f"critical mode: {smap.critical_whirl} whirl at {smap.critical_frequency_hz:.3f} Hz")
    if out.get("d_omega_stab") is not None:
        lines.append(f"Δω_stab against {reference_name}: {100 * out['d_omega_stab']:+.3f} %")
    return lines
