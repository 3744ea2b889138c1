"""p-k flutter sweep of an aircraft in modal coordinates with the identified propellers on its hubs
(docs/theory.md#the-transfer-matrix-method, docs/models.md#the-generic-twin-turboprop): [p² M + p (D + G) + K] q = q∞ Q_gen(k) q + Σ_hubs Φ_hubᵀ H(iω, V) Φ_hub q."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from ...aircraft_model import AircraftModel
from ...conventions import DAMPING_CONVENTIONS, angular_momentum, finite_or_none, nastran_g, whirl_sense
from ...errors import InputError
from ...transfer_matrix import TransferMatrix
from ...limits import AIRSPEED_M_S, DOUBLET_LATTICE_MACH
from ...units import SEA_LEVEL_DENSITY_KG_M3, SEA_LEVEL_SPEED_OF_SOUND_M_S
from ..flutter import AerodynamicLoads, FlutterSweep, FrequencyTable, ReducedFrequencyTable, pk_sweep, pk_sweep_refined


class PropellerCoupling:
    """Σ_hubs Φ_hubᵀ H(iω, V) Φ_hub of the identified propeller (aerodynamic only: the rotors'
    inertia and gyroscopics are in the aircraft model).  H is cubic in airspeed between the identified operating points (a cubic
    spline is linear in its data: the generalized tables of the operating points are built once and
    combined with the spline's weights at V)."""

    def __init__(self, model: AircraftModel, tm: TransferMatrix, allow_extrapolation: bool = False):
        if tm.n_operating_points < 2:
            raise InputError("coupling the aircraft needs a transfer matrix at two or more airspeeds")
        order = np.argsort(tm.airspeed_m_s)
        self.V = np.asarray(tm.airspeed_m_s)[order]
        if np.any(np.diff(self.V) <= 0):
            raise InputError("the transfer-matrix file holds the same airspeed twice")
        phi = model.hub_shapes  # (n_hubs, 6, n)
        # H splined per operating point at the hub (6 × 6); projected on the modes after evaluation
        tables = [FrequencyTable(tm.omega_rad_s, tm.H[k]) for k in order]
        self.tables = tables
        self.omega_max = tables[0].omega_max
        n_op = len(self.V)
        self._weights = CubicSpline(self.V, np.eye(n_op), axis=0) if n_op >= 4 else None
        self.allow = allow_extrapolation
        h = angular_momentum(tm.rotation, tm.polar_inertia_kg_m2, np.asarray(tm.rotor_speed_rad_s))
        if np.any(np.abs(h - model.rotor_angular_momentum) > 0.02 * abs(model.rotor_angular_momentum)):
            raise InputError(f"the propeller's rotor (σ I_x Ω = {h[0]:.5g} kg m²/s) is not the one the aircraft model "
                             f"was built with ({model.rotor_angular_momentum:.5g}): rebuild the model for this propeller")
        self.phi = phi

    def check(self, V: float) -> None:
        if not self.allow and not (self.V[0] - 1e-9 <= V <= self.V[-1] + 1e-9):
            raise InputError(f"airspeed {V:.4g} m/s is outside the identified range {self.V[0]:.4g}–{self.V[-1]:.4g} "
                             "m/s of the transfer matrix (allow extrapolation explicitly to go on)")

    def weights(self, V: float) -> np.ndarray:
        self.check(V)
        if self._weights is not None:
            return self._weights(V)
        return np.array([np.interp(V, self.V, row) for row in np.eye(len(self.V))])  # too few points: linear

    def loads(self, V: float) -> "_ProjectedTable":
        return _ProjectedTable(FrequencyTable.combination(self.tables, self.weights(V)), self.phi)



class _ProjectedTable:
    """H at one airspeed (one table in ω), projected on the modes at the hubs when evaluated."""

    def __init__(self, table: FrequencyTable, phi):
        self.table, self.omega_max, self.phi = table, table.omega_max, phi
        self.phi_t = np.swapaxes(phi, 1, 2)

    def _project(self, H):
        return sum(pt @ H @ p for pt, p in zip(self.phi_t, self.phi))

    def stiffness_part(self, omega):
        return self._project(self.table.stiffness_part(omega))

    def damping_part(self, omega):
        return self._project(self.table.damping_part(omega))


def hub_whirl(model: AircraftModel, vector: np.ndarray) -> list[str | None]:
    """Whirl direction of a mode shape at each hub: the sense in which the hub's axis circles
    (hub pitch θ, yaw ψ), against the rotor's; None where the hub does not move."""
    spin = model.spin_sign
    out = []
    for phi in model.hub_shapes:
        x = phi @ vector
        theta, psi = x[4], x[5]
        still = abs(theta) + abs(psi) < 1e-9 * max(np.abs(vector).max(), 1e-300)
        out.append(None if still else whirl_sense(theta, psi, spin)[()])
    return out


@dataclass(frozen=True)
class AircraftFlutter:
    """A p-k sweep of the aircraft: the sweep of its elastic modes and the flutter point, with the
    whirl direction of the critical mode at each hub."""

    sweep: FlutterSweep
    V_F_m_s: float
    flutter_frequency_hz: float
    critical_label: str | None
    propeller: str | None
    critical_whirl: tuple = ()

    def to_dict(self, damping: str = "zeta") -> dict:
        """The flutter point and, at it, every mode's frequency and damping — ``damping`` "zeta"
        (−Re p/|p|, positive stable) or Nastran's "g" (2 Re p/Im p, positive unstable), named in
        ``damping_convention``."""
        if damping not in DAMPING_CONVENTIONS:
            raise InputError(f"damping convention must be one of {', '.join(DAMPING_CONVENTIONS)}")
        out = {"V_F_m_s": finite_or_none(self.V_F_m_s), "unstable_at_start": self.sweep.unstable_at_start(),
               "damping_convention": DAMPING_CONVENTIONS[damping],
               "flutter_frequency_hz": finite_or_none(self.flutter_frequency_hz),
               "label": self.critical_label, "propeller": self.propeller,
               "critical_whirl": list(self.critical_whirl), "modes": []}
        if math.isfinite(self.V_F_m_s):
            i = int(np.argmin(np.abs(self.sweep.airspeed_m_s - self.V_F_m_s)))
            for j, label in enumerate(self.sweep.labels):
                p = self.sweep.p[i, j]
                value = float(self.sweep.damping_ratio[i, j]) if damping == "zeta" else float(nastran_g(p))
                out["modes"].append({"label": label, "frequency_hz": float(self.sweep.frequency_hz[i, j]),
                                     "damping_ratio": float(self.sweep.damping_ratio[i, j]), "damping": value,
                                     "whirl": None})
        return out

    def plot(self, axes=None, damping: str = "zeta", colours: dict | None = None):
        """V-g and V-f (``present.plots.plot_vg``); ``colours``: label → colour shared with other
        sweeps drawn beside this one (``present.plots.vg_colours``)."""
        from ...present.plots import plot_vg
        return plot_vg(self, axes=axes, damping=damping, colours=colours)

    def warnings(self, model: AircraftModel) -> list[str]:
        """What a reader of the sweep must know: modes that share a root (the tracking lost one),
        evaluations beyond the tabulated reduced frequencies (``start_warning``: modes unstable
        from the start)."""
        out = [f"modes '{a}' and '{b}' share one root at {f_hz:.4g} Hz in the sweep (the tracking lost one of them: "
               "its own root is not analysed)" for a, b, f_hz in self.sweep.shared_roots()]
        clamped = int(self.sweep.clamped.sum())
        if clamped:
            out.append(f"{clamped} evaluations above the highest tabulated reduced frequency {model.k_red[-1]:g} held "
                       "its value (the highest modes at the lowest speeds)")
        return out

    def start_warning(self) -> str | None:
        """The modes unstable already at the lowest airspeed of the sweep (their flutter speed lies at or
        below it), or None."""
        early = self.sweep.unstable_at_start()
        if not early:
            return None
        return (f"{', '.join(early)} already unstable at the lowest airspeed {self.sweep.airspeed_m_s[0]:g} m/s: "
                "its flutter speed lies at or below it (start the sweep lower)")

    def summary(self, model: AircraftModel) -> str:
        """One line: the flutter point with its mode and whirl, or the range without flutter."""
        who = f"{model.name} with {self.propeller or 'no propellers'}"
        if not math.isfinite(self.V_F_m_s):
            V = self.sweep.airspeed_m_s
            return f"{who}: no flutter onset between {V[0]:g} and {V[-1]:g} m/s"
        whirl = ", ".join(f"{hub} {w or 'still'}" for hub, w in zip(model.hub_names, self.critical_whirl))
        return (f"{who}: V_F = {self.V_F_m_s:.2f} m/s, {self.flutter_frequency_hz:.3f} Hz, critical mode: "
                f"{self.critical_label} (whirl: {whirl})")


@dataclass(frozen=True)
class AircraftProblem:
    """The aircraft's p-k problem: unit modal mass, damping (structural and gyroscopic) and
    stiffness, the generalized loads at an airspeed, the in-vacuo starts of the elastic modes."""

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    D: np.ndarray
    coupling: "PropellerCoupling | None"
    surfaces: ReducedFrequencyTable
    density_kg_m3: float
    p_start: np.ndarray
    labels: list

    @classmethod
    def build(cls, model: AircraftModel, tm: TransferMatrix | None = None, density_kg_m3: float | None = None,
              allow_extrapolation: bool = False) -> "AircraftProblem":
        if density_kg_m3 is None:
            density_kg_m3 = float(tm.density_kg_m3[0]) if tm is not None else SEA_LEVEL_DENSITY_KG_M3
        coupling = PropellerCoupling(model, tm, allow_extrapolation) if tm is not None else None
        elastic = ~np.asarray(model.rigid)
        omega = model.omega_rad_s
        K = np.diag(np.where(elastic, omega**2, 0.0))
        D = model.structural_damping
        return cls(np.eye(model.n_modes), D + model.gyroscopic, K, D, coupling, ReducedFrequencyTable(model.surfaces()),
                   float(density_kg_m3), 1j * omega[elastic], [lab for lab, e in zip(model.labels, elastic) if e])

    def loads_at(self, V: float) -> AerodynamicLoads:
        return AerodynamicLoads(self.surfaces, self.density_kg_m3, V, self.coupling.loads(V) if self.coupling else None)


def check_sweep_speeds(speeds: np.ndarray, tm: TransferMatrix | None = None) -> None:
    """Refuse a sweep beyond the airspeed limits, or beyond the Mach number the aerodynamics hold at:
    the doublet lattice's subsonic limit, below the strip theory's (``--allow-extrapolation``
    extrapolates H in airspeed only, never past these) — at the lowest speed of sound the transfer
    matrix was identified at (sea level without one)."""
    speeds = np.asarray(speeds, dtype=float)
    lo, hi = AIRSPEED_M_S
    outside = speeds[~((speeds >= lo) & (speeds <= hi))]
    if outside.size:
        raise InputError(f"the sweep reaches {outside[0]:g} m/s: its airspeeds must lie in [{lo:g}, {hi:g}] m/s")
    a = SEA_LEVEL_SPEED_OF_SOUND_M_S
    recorded = getattr(tm, "speed_of_sound_m_s", None) if tm is not None else None
    if recorded is not None and np.all(np.isfinite(recorded)):
        a = float(np.min(recorded))
    mach = float(np.max(speeds)) / a
    if mach >= DOUBLET_LATTICE_MACH:
        raise InputError(f"the sweep reaches Mach {mach:.3g} ({np.max(speeds):g} m/s at a speed of sound of {a:.4g} "
                         f"m/s): at or beyond {DOUBLET_LATTICE_MACH:g}, where the aerodynamics have no transonic model")


def aircraft_flutter(model: AircraftModel, speeds: np.ndarray, tm: TransferMatrix | None = None,
                     density_kg_m3: float | None = None, allow_extrapolation: bool = False,
                     refined: bool = False, keep: np.ndarray | None = None) -> AircraftFlutter:
    """p-k sweep of the aircraft's elastic modes over ``speeds`` [m/s], with the identified
    propellers on both hubs (or without, ``tm=None``); the flutter speed is the lowest zero crossing
    of an elastic mode's damping.  ``refined``: solved at every fifth speed and, at every speed, only
    where a damping may cross zero (``pk_sweep_refined``; the speeds in ``keep`` always), the same
    flutter point; the sweep then holds the speeds solved."""
    speeds = np.asarray(speeds, dtype=float)
    problem = AircraftProblem.build(model, tm, density_kg_m3, allow_extrapolation)
    if problem.coupling is not None:
        for V in (speeds[0], speeds[-1]):
            problem.coupling.check(V)
    M, C, K, D, loads_at = problem.M, problem.C, problem.K, problem.D, problem.loads_at
    if refined:
        sweep = pk_sweep_refined(M, C, K, loads_at, speeds, problem.p_start, labels=problem.labels,
                                 C_start=D, keep=keep)
    else:
        sweep = pk_sweep(M, C, K, loads_at, speeds, problem.p_start, labels=problem.labels, C_start=D)
    V_F, f_F, j = sweep.flutter_point()
    whirl = ()
    if j is not None:
        i = int(np.argmin(np.abs(sweep.airspeed_m_s - V_F)))
        whirl = tuple(hub_whirl(model, sweep.vectors[i, :, j]))
    return AircraftFlutter(sweep, V_F, f_F, sweep.labels[j] if j is not None else None,
                           tm.label if tm is not None else None,
                           whirl)
