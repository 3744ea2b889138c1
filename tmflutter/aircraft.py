"""The generic twin-turboprop (SPEC §6.2): stick model, modes, doublet-lattice forces, and the p-k
flutter sweep with the identified propellers.

Axes of the structural and aerodynamic model: x aft, y right, z up.  The propeller's hub frame is
x forward, y right, z down, so hub motion is diag(−1, 1, −1, −1, 1, −1) times the motion of the hub
node in model axes (rotations transform like translations under this proper rotation).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

from . import dlm
from .errors import InputError
from .fem import StickModel
from .flutter import (AerodynamicLoads, FlutterSweep, FrequencyTable, ReducedFrequencyTable, finite_or_none,
                      pk_sweep)
from .identify import TransferMatrix
from .propeller import TomlTable, name_errors_by_file, read_toml

HUB_FROM_MODEL = np.diag([-1.0, 1.0, -1.0, -1.0, 1.0, -1.0])
STIFF = 1e12  # links and mount translations that are rigid in all but name [N m², N/m]


@dataclass(frozen=True)
class AircraftModel:
    """A free-flying aircraft in modal coordinates.

    Parameters
    ----------
    name : str
    frequency_hz : (n,) float
        In-vacuo frequencies [Hz] (six rigid-body modes first, ≈ 0).
    labels : tuple of str
        Mode names ("rigid 1", "sym wing bending 1", "antisym engine yaw", …).
    rigid : (n,) bool
    damping_ratio : (n,) float
        Structural damping ratio of each mode.
    k_red : (n_k,) float
    Q_gen : (n_k, n, n) complex
        Generalized aerodynamic forces per unit q∞ of the lifting surfaces.
    reference_chord_m, mach : float
    hub_names : tuple of str
    hub_shapes : (n_hubs, 6, n) float
        Mode shapes at each propeller hub in the hub frame [m, rad per unit modal coordinate].
    gyroscopic : (n, n) float
        Σ_hubs Φᵀ G Φ of the turning rotors (G: σ I_x Ω coupling of hub pitch and yaw), a skew
        matrix that the flutter equation adds to the damping: part of the structure, present with
        and without propeller aerodynamics.
    rotor_angular_momentum : float
        σ I_x Ω of each rotor [kg m²/s] (sign: the rotation sense about the hub x axis).
    parameters : str
        The parameter file the model was built from.
    """

    name: str
    frequency_hz: np.ndarray
    labels: tuple
    rigid: np.ndarray
    damping_ratio: np.ndarray
    k_red: np.ndarray
    Q_gen: np.ndarray
    reference_chord_m: float
    mach: float
    hub_names: tuple
    hub_shapes: np.ndarray
    gyroscopic: np.ndarray
    rotor_angular_momentum: float
    parameters: str = ""

    @property
    def n_modes(self) -> int:
        return len(self.frequency_hz)

    @property
    def omega_rad_s(self) -> np.ndarray:
        return 2 * math.pi * self.frequency_hz

    def surfaces(self) -> dlm.GeneralizedAerodynamics:
        return dlm.GeneralizedAerodynamics(self.k_red, self.Q_gen, self.reference_chord_m, self.mach)


# --------------------------------------------------------------------------------------------
# Building the model from its parameter file

def _vec(t: TomlTable, key: str) -> np.ndarray:
    value = t.raw(key)
    if not (isinstance(value, list) and len(value) == 3 and all(isinstance(v, (int, float)) for v in value)):
        raise InputError(f"field '{key}' in {t.where} must be a list of three numbers")
    return np.array(value, dtype=float)


def _positive(t: TomlTable, key: str) -> float:
    v = t.number(key)
    if v <= 0:
        raise InputError(f"field '{key}' in {t.where} must be positive")
    return v


@dataclass
class _Builder:
    model: StickModel = field(default_factory=StickModel)
    groups: dict = field(default_factory=dict)  # element group → list of (a, b) node pairs
    springs: list = field(default_factory=list)  # (name, a, b, 6×6)

    def node(self, name, position):
        return self.model.add_node(name, position)

    def beam(self, group, a, b, EA, GJ, EI_1, EI_2, up=(0.0, 0.0, 1.0)):
        self.model.add_beam(a, b, EA, GJ, EI_1, EI_2, up)
        self.groups.setdefault(group, []).append((a, b))


def _surface_nodes(b: _Builder, prefix: str, root: np.ndarray, tip: np.ndarray, n: int, side: float):
    """Node indices and positions of a beam from root to tip, mirrored to y < 0 for side −1."""
    names, idx = [], []
    for i, s in enumerate(np.linspace(0.0, 1.0, n)):
        p = root + s * (tip - root)
        p = np.array([p[0], side * p[1], p[2]])
        names.append(f"{prefix}{i}")
        idx.append(b.node(names[-1], p))
    return idx, names


def build_aircraft(path: str | Path, rotor: dict) -> AircraftModel:
    """Build the aircraft model from its parameter file.

    Parameters
    ----------
    path : path
        The TOML parameter file (see aircraft/generic_turboprop.toml).
    rotor : dict
        ``mass_kg``, ``polar_inertia_kg_m2``, ``diametral_inertia_kg_m2``, ``rotor_speed_rad_s`` and
        ``rotation`` of each propeller (its rigid-body part and its spin).
    """
    text = Path(path).read_text()
    data = read_toml(path)
    source = Path(path).name
    with name_errors_by_file(source):
        top = TomlTable(data, source)
        return _build(top, rotor, text)


def _build(top: TomlTable, rotor: dict, text: str) -> AircraftModel:
    a = top.table("aircraft")
    name = a.string("name")
    n_modes = a.integer("n_modes")
    mach = a.number("mach")
    c_ref = _positive(a, "reference_chord_m")
    k_red = np.array(a.raw("reduced_frequencies"), dtype=float)
    zeta = a.number("modal_damping_ratio")
    a.finish()
    if not (0.0 <= mach < 0.9):
        raise InputError("aircraft mach must lie in [0, 0.9) for the doublet lattice")
    if len(k_red) < 12 or k_red[0] != 0.0 or np.any(np.diff(k_red) <= 0) or k_red[-1] < 2.0:
        raise InputError("aircraft reduced_frequencies must start at 0, increase, hold at least 12 values and "
                         "reach at least 2")
    if not 6 < n_modes <= 200:
        raise InputError("aircraft n_modes must lie between 7 and 200")
    b = _Builder()

    # fuselage
    f = top.table("fuselage")
    xs, ms = np.array(f.raw("x_m"), float), np.array(f.raw("mass_kg"), float)
    fuselage_props = (f.number("EA_N"), f.number("GJ_N_m2"), f.number("EI_lateral_N_m2"), f.number("EI_vertical_N_m2"))
    f.finish()
    if len(xs) != len(ms) or len(xs) < 3:
        raise InputError("fuselage x_m and mass_kg must be lists of the same length (≥ 3)")
    fus = [b.node(f"fus{i}", (x, 0.0, 0.0)) for i, x in enumerate(xs)]
    for i in range(len(fus) - 1):
        EA, GJ, EIl, EIv = fuselage_props
        b.beam("fuselage", fus[i], fus[i + 1], EA, GJ, EIl, EIv)
    for node, m in zip(fus, ms):
        b.model.add_mass(node, m, inertia=m * np.diag([1.0, 1.5, 1.5]))  # radius of gyration ≈ 1 m

    def nearest_fuselage(x):
        return fus[int(np.argmin(np.abs(xs - x)))]

    surfaces = []
    # wings
    w = top.table("wing")
    root_le, tip_le = _vec(w, "root_le_m"), _vec(w, "tip_le_m")
    c_root, c_tip = _positive(w, "root_chord_m"), _positive(w, "tip_chord_m")
    ea, cg = w.number("elastic_axis_over_chord"), w.number("cg_over_chord")
    n_st = w.integer("n_stations")
    m_root, m_tip = _positive(w, "mass_root_kg_m"), _positive(w, "mass_tip_kg_m")
    j_ratio = _positive(w, "torsion_inertia_over_chord2")
    props = {k: (_positive(w, f"{k}_root_N_m2"), _positive(w, f"{k}_tip_N_m2")) for k in ("EI_bending", "EI_inplane", "GJ")}
    wing_EA = _positive(w, "EA_N")
    n_ps, n_pc = w.integer("panels_span"), w.integer("panels_chord")
    w.finish()
    wing_nodes = {}
    for side, tag in ((1.0, "R"), (-1.0, "L")):
        root_ea = root_le + np.array([ea * c_root, 0, 0])
        tip_ea = tip_le + np.array([ea * c_tip, 0, 0])
        idx, names = _surface_nodes(b, f"wing{tag}", root_ea, tip_ea, n_st, side)
        wing_nodes[tag] = (idx, names)
        s_of = np.linspace(0.0, 1.0, n_st)
        for i in range(n_st - 1):
            s = 0.5 * (s_of[i] + s_of[i + 1])
            lerp = {k: v[0] + s * (v[1] - v[0]) for k, v in props.items()}
            b.beam("wing", idx[i], idx[i + 1], wing_EA, lerp["GJ"], lerp["EI_inplane"], lerp["EI_bending"])
        span = np.linalg.norm((tip_le - root_le)[1:])
        for i, node in enumerate(idx):
            s = s_of[i]
            width = span / (n_st - 1) * (0.5 if i in (0, n_st - 1) else 1.0)
            m = (m_root + s * (m_tip - m_root)) * width
            c = c_root + s * (c_tip - c_root)
            J = m * j_ratio * c * c
            b.model.add_mass(node, m, offset=((cg - ea) * c, 0.0, 0.0),
                             inertia=np.diag([m * width * width / 12 + 1e-3 * J, J, J]))
        b.beam("link", nearest_fuselage(root_ea[0]), idx[0], STIFF, STIFF, STIFF, STIFF)
        lo, hi = (root_le, tip_le)
        surfaces.append(dlm.Surface(f"wing{tag}", tuple(lo * [1, side, 1]), tuple(hi * [1, side, 1]), c_root, c_tip,
                                    n_ps, n_pc, tuple(names)))

    # tails
    for key, vertical in (("horizontal_tail", False), ("vertical_tail", True)):
        t = top.table(key)
        root_le, tip_le = _vec(t, "root_le_m"), _vec(t, "tip_le_m")
        c_root, c_tip = _positive(t, "root_chord_m"), _positive(t, "tip_chord_m")
        n_st = t.integer("n_stations")
        m_len = _positive(t, "mass_kg_m")
        EIb, EIi, GJ = _positive(t, "EI_bending_N_m2"), _positive(t, "EI_inplane_N_m2"), _positive(t, "GJ_N_m2")
        n_ps, n_pc = t.integer("panels_span"), t.integer("panels_chord")
        t.finish()
        sides = ((1.0, ""),) if vertical else ((1.0, "R"), (-1.0, "L"))
        for side, tag in sides:
            root_ea = root_le + np.array([0.4 * c_root, 0, 0])
            tip_ea = tip_le + np.array([0.4 * c_tip, 0, 0])
            prefix = ("vt" if vertical else "ht") + tag
            idx, names = _surface_nodes(b, prefix, root_ea, tip_ea, n_st, side)
            up = (0.0, 1.0, 0.0) if vertical else (0.0, 0.0, 1.0)  # bending toward the surface normal
            for i in range(n_st - 1):
                b.beam("tail", idx[i], idx[i + 1], STIFF, GJ, EIi, EIb, up)
            length = np.linalg.norm(tip_le - root_le)
            for i, node in enumerate(idx):
                width = length / (n_st - 1) * (0.5 if i in (0, n_st - 1) else 1.0)
                m = m_len * width
                c = c_root + i / (n_st - 1) * (c_tip - c_root)
                b.model.add_mass(node, m, inertia=m * np.diag([0.06 * c * c, 0.06 * c * c, 0.06 * c * c]))
            b.beam("link", nearest_fuselage(root_ea[0]), idx[0], STIFF, STIFF, STIFF, STIFF)
            surfaces.append(dlm.Surface(prefix, tuple(root_le * [1, side, 1]), tuple(tip_le * [1, side, 1]),
                                        c_root, c_tip, n_ps, n_pc, tuple(names)))

    # engines on pitch and yaw mounts about a pivot behind the hub
    e = top.table("engine")
    y_e, hub_x, hub_z = _positive(e, "y_m"), e.number("hub_x_m"), e.number("hub_z_m")
    a_p = _positive(e, "pivot_distance_m")
    m_n, d_n = _positive(e, "nacelle_mass_kg"), e.number("nacelle_cg_behind_pivot_m")
    I_n, I_nr = _positive(e, "nacelle_pitch_inertia_kg_m2"), _positive(e, "nacelle_roll_inertia_kg_m2")
    f_pitch, f_yaw = _positive(e, "mount_pitch_frequency_hz"), _positive(e, "mount_yaw_frequency_hz")
    e.finish()
    top.finish()
    m_r, Ix, Id = rotor["mass_kg"], rotor["polar_inertia_kg_m2"], rotor["diametral_inertia_kg_m2"]
    # inertia of nacelle and propeller about the pivot: what the mount frequencies refer to
    I_pivot = I_n + m_n * d_n**2 + Id + m_r * a_p**2
    k_pitch, k_yaw = I_pivot * (2 * math.pi * f_pitch) ** 2, I_pivot * (2 * math.pi * f_yaw) ** 2
    hubs = []
    for side, tag in ((1.0, "R"), (-1.0, "L")):
        idx, names = wing_nodes[tag]
        positions = np.array([b.model.nodes[i] for i in idx])
        attach = idx[int(np.argmin(np.abs(np.abs(positions[:, 1]) - y_e)))]
        pivot = np.array([hub_x + a_p, side * y_e, hub_z])
        pylon = b.node(f"pylon{tag}", pivot)
        nacelle = b.node(f"nacelle{tag}", pivot)
        hub = b.node(f"hub{tag}", (hub_x, side * y_e, hub_z))
        b.beam("link", attach, pylon, STIFF, STIFF, STIFF, STIFF)
        spring = np.diag([STIFF, STIFF, STIFF, STIFF, k_pitch, k_yaw])
        b.model.add_spring(pylon, nacelle, spring)
        b.springs.append((f"engine {tag}", pylon, nacelle, spring))
        b.beam("link", nacelle, hub, STIFF, STIFF, STIFF, STIFF)
        b.model.add_mass(nacelle, m_n, offset=(d_n, 0.0, 0.0), inertia=np.diag([I_nr, I_n, I_n]))
        b.model.add_mass(hub, m_r, inertia=np.diag([Ix, Id, Id]))
        hubs.append((f"hub{tag}", hub))

    modes = b.model.modes(n_modes)
    labels, rigid = _label_modes(b, modes)
    positions = {nm: modes.nodes[k] for k, nm in enumerate(modes.names)}
    shapes = {nm: modes.at(k) for k, nm in enumerate(modes.names)}
    ga = dlm.generalized_aerodynamics(surfaces, positions, shapes, mach, k_red, c_ref)
    hub_shapes = np.array([HUB_FROM_MODEL @ modes.at(i) for _, i in hubs])
    damping = np.where(rigid, 0.0, zeta)
    sigma = -1.0 if rotor["rotation"] == "clockwise" else 1.0
    h = sigma * Ix * rotor["rotor_speed_rad_s"]
    return AircraftModel(name, modes.omega_rad_s / (2 * math.pi), tuple(labels), rigid, damping, k_red, ga.Q_hh,
                         c_ref, mach, tuple(n for n, _ in hubs), hub_shapes, gyroscopic_matrix(hub_shapes, h), h, text)


def gyroscopic_matrix(hub_shapes: np.ndarray, angular_momentum: float) -> np.ndarray:
    """Σ_hubs Φᵀ G Φ with G[θ, ψ] = h, G[ψ, θ] = −h (hub frame): the rotors' moments on the nacelles,
    M_θ = −h ψ̇ and M_ψ = h θ̇, moved to the left-hand side as damping."""
    G = np.zeros((6, 6))
    G[4, 5], G[5, 4] = angular_momentum, -angular_momentum
    return sum(p.T @ G @ p for p in hub_shapes)


def _label_modes(b: _Builder, modes) -> tuple[list[str], np.ndarray]:
    """Rigid-body modes, then each elastic mode named by where its strain energy sits (wing bending
    or torsion, fuselage, tails, engine mount pitch or yaw) and by symmetry about y = 0."""
    # strain energy per element, grouped
    energy_names = []
    blocks = []
    pair_group = {}
    for group, pairs in b.groups.items():
        for p in pairs:
            pair_group[p] = group
    for a, c, block in b.model._K:
        group = pair_group.get((a, c))
        if group is None:  # a spring
            energy_names.append("mount")
        else:
            energy_names.append(group)
        blocks.append((a, c, block))
    labels, rigid = [], []
    wing_R = [i for i, n in enumerate(b.model.names) if n.startswith("wingR")]
    wing_L = [i for i, n in enumerate(b.model.names) if n.startswith("wingL")]
    counts = {}
    for j, omega in enumerate(modes.omega_rad_s):
        if omega < 2 * math.pi * 0.05:
            rigid.append(True)
            labels.append(f"rigid {j + 1}")
            continue
        rigid.append(False)
        phi = modes.shapes[:, j]
        energy = {}
        for name, (a, c, block) in zip(energy_names, blocks):
            idx = np.r_[6 * a:6 * a + 6, 6 * c:6 * c + 6]
            u = phi[idx]
            e = 0.5 * u @ block @ u
            if name == "mount":
                d = u[6:] - u[:6]
                energy["engine pitch"] = energy.get("engine pitch", 0.0) + 0.5 * block[4, 4] * d[4] ** 2
                energy["engine yaw"] = energy.get("engine yaw", 0.0) + 0.5 * block[5, 5] * d[5] ** 2
            else:
                energy[name] = energy.get(name, 0.0) + e
        main = max(energy, key=energy.get)
        if main == "wing":
            # bending or torsion: the wing's rotation about its span against its vertical motion
            z = np.array([phi[6 * i + 2] for i in wing_R])
            tw = np.array([phi[6 * i + 4] for i in wing_R])
            main = "wing torsion" if np.max(np.abs(tw)) * 2.0 > np.max(np.abs(z)) else "wing bending"
        zR = np.array([phi[6 * i + 2] for i in wing_R])
        zL = np.array([phi[6 * i + 2] for i in wing_L])
        yR = np.array([phi[6 * i + 1] for i in wing_R])
        yL = np.array([phi[6 * i + 1] for i in wing_L])
        sym = np.sum(zR * zL) - np.sum(yR * yL)
        kind = "sym" if sym >= 0 else "antisym"
        key = f"{kind} {main}"
        counts[key] = counts.get(key, 0) + 1
        labels.append(f"{key} {counts[key]}")
    return labels, np.array(rigid)


# --------------------------------------------------------------------------------------------
# Flutter analysis with the propellers

def propeller_rotor(tm: TransferMatrix) -> dict:
    return {"mass_kg": float(tm.rotor_mass_kg), "polar_inertia_kg_m2": float(tm.polar_inertia_kg_m2),
            "diametral_inertia_kg_m2": float(tm.diametral_inertia_kg_m2),
            "rotor_speed_rad_s": float(tm.rotor_speed_rad_s[0]), "rotation": tm.rotation}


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
        sigma = -1.0 if tm.rotation == "clockwise" else 1.0
        h = sigma * tm.polar_inertia_kg_m2 * np.asarray(tm.rotor_speed_rad_s)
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

    def loads(self, V: float) -> "_WeightedTables":
        return _WeightedTables(self.tables, self.weights(V), self.omega_max, self.phi)



class _WeightedTables:
    """H at one airspeed from the operating points' tables, projected on the modes at the hubs."""

    def __init__(self, tables, weights, omega_max, phi):
        self.tables, self.w, self.omega_max, self.phi = tables, weights, omega_max, phi
        self.phi_t = np.swapaxes(phi, 1, 2)

    def _project(self, H):
        return sum(pt @ H @ p for pt, p in zip(self.phi_t, self.phi))

    def stiffness_part(self, omega):
        return self._project(sum(w * t.stiffness_part(omega) for w, t in zip(self.w, self.tables) if w != 0.0))

    def damping_part(self, omega):
        return self._project(sum(w * t.damping_part(omega) for w, t in zip(self.w, self.tables) if w != 0.0))


def hub_whirl(model: AircraftModel, vector: np.ndarray) -> list[str | None]:
    """Whirl direction of a mode shape at each hub: the sense in which the hub's axis circles
    (hub pitch θ, yaw ψ), against the rotor's; None where the hub does not move."""
    spin = np.sign(model.rotor_angular_momentum)
    out = []
    for phi in model.hub_shapes:
        x = phi @ vector
        theta, psi = x[4], x[5]
        amplitude = abs(theta) + abs(psi)
        sense = np.sign(np.imag(psi * np.conj(-theta)))
        if amplitude < 1e-9 * max(np.abs(vector).max(), 1e-300) or sense == 0:
            out.append(None)
        else:
            out.append("forward" if sense == spin else "backward")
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

    def to_dict(self) -> dict:
        out = {"V_F_m_s": finite_or_none(self.V_F_m_s),
               "flutter_frequency_hz": finite_or_none(self.flutter_frequency_hz),
               "label": self.critical_label, "propeller": self.propeller,
               "critical_whirl": list(self.critical_whirl), "modes": []}
        if math.isfinite(self.V_F_m_s):
            i = int(np.argmin(np.abs(self.sweep.airspeed_m_s - self.V_F_m_s)))
            for j, label in enumerate(self.sweep.labels):
                out["modes"].append({"label": label, "frequency_hz": float(self.sweep.frequency_hz[i, j]),
                                     "damping_ratio": float(self.sweep.damping_ratio[i, j]), "whirl": None})
        return out

    def plot(self, axes=None):
        from .plots import plot_vg
        return plot_vg(self, axes=axes)


def aircraft_flutter(model: AircraftModel, speeds: np.ndarray, tm: TransferMatrix | None = None,
                     density_kg_m3: float | None = None, allow_extrapolation: bool = False) -> AircraftFlutter:
    """p-k sweep of the aircraft's elastic modes over ``speeds`` [m/s], with the identified
    propellers on both hubs (or without, ``tm=None``); the flutter speed is the lowest zero crossing
    of an elastic mode's damping."""
    speeds = np.asarray(speeds, dtype=float)
    if density_kg_m3 is None:
        density_kg_m3 = float(tm.density_kg_m3[0]) if tm is not None else 1.225
    coupling = PropellerCoupling(model, tm, allow_extrapolation) if tm is not None else None
    if coupling is not None:
        for V in (speeds[0], speeds[-1]):
            coupling.check(V)
    elastic = ~np.asarray(model.rigid)
    omega = model.omega_rad_s
    n = model.n_modes
    M = np.eye(n)
    K = np.diag(np.where(elastic, omega**2, 0.0))
    D = np.diag(2 * model.damping_ratio * omega)
    surfaces = ReducedFrequencyTable(model.surfaces())

    def loads_at(V):
        return AerodynamicLoads(surfaces, density_kg_m3, V, coupling.loads(V) if coupling else None)

    sweep = pk_sweep(M, D + model.gyroscopic, K, loads_at, speeds, 1j * omega[elastic],
                     labels=[lab for lab, e in zip(model.labels, elastic) if e], C_start=D)
    V_F, f_F, j = sweep.flutter_point()
    whirl = ()
    if j is not None:
        i = int(np.argmin(np.abs(speeds - V_F)))
        whirl = tuple(hub_whirl(model, sweep.vectors[i, :, j]))
    return AircraftFlutter(sweep, V_F, f_F, sweep.labels[j] if j is not None else None,
                           f"{tm.propeller}/{tm.variant}/{tm.blades}/{tm.aero_model}" if tm is not None else None,
                           whirl)
