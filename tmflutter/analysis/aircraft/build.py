"""The aircraft model from its parameter file (docs/models.md#the-generic-twin-turboprop): a stick model of fuselage, wings, tails
and engine nacelles on pitch and yaw mounts, its normal modes with labels, the doublet-lattice
forces of the lifting surfaces, the hub mode shapes and the rotors' gyroscopic coupling.

Each component is added by its own function from its own table of the file; axes of the model:
x aft, y right, z up (``aircraft_model.HUB_FROM_MODEL`` turns hub-node motion into the hub frame).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...aircraft_model import HUB_FROM_MODEL, AircraftModel
from ...conventions import angular_momentum
from ...errors import InputError
from ...inputs.toml import TomlTable, name_errors_by_file
from ...io.files import read_text, read_toml
from ...io.shipped import locate
from . import dlm
from .fem import StickModel

STIFF = 1e12  # links and mount translations that are rigid in all but name [N m², N/m]


# Physical ranges of the parameter file: beyond them no aircraft (the largest has a 117 m span and
# root bending stiffness of order 1e11 N m²; a model aircraft weighs a kilogram).
EXTENT_M = 500.0                      # coordinates of the structure
LENGTH_M = (1e-3, 100.0)              # chords, distances
STIFFNESS = (1e-3, 1e13)              # EA [N], EI and GJ [N m²]
MASS_KG = (1e-6, 1e6)                 # lumped masses
MASS_PER_LENGTH_KG_M = (1e-6, 1e5)
INERTIA_KG_M2 = (1e-9, 1e8)
MOUNT_FREQUENCY_HZ = (0.1, 200.0)


def _vec(t: TomlTable, key: str) -> np.ndarray:
    value = t.numbers(key)
    if len(value) != 3 or max(abs(v) for v in value) > EXTENT_M:
        raise InputError(f"field '{key}' in {t.where} must be a list of three coordinates within ±{EXTENT_M:g} m")
    return np.array(value, dtype=float)


def _ranged(t: TomlTable, key: str, limits: tuple[float, float], unit: str) -> float:
    v = t.number(key)
    if not limits[0] <= v <= limits[1]:
        raise InputError(f"field '{key}' in {t.where} must lie in [{limits[0]:g}, {limits[1]:g}] {unit}, got {v:g}")
    return v


def _count(t: TomlTable, key: str, lo: int, hi: int) -> int:
    v = t.integer(key)
    if not lo <= v <= hi:
        raise InputError(f"field '{key}' in {t.where} must be an integer from {lo} to {hi}, got {v}")
    return v


def _bounded(t: TomlTable, key: str, lo: float, hi: float) -> float:
    v = t.number(key)
    if not lo <= v <= hi:
        raise InputError(f"field '{key}' in {t.where} must lie in [{lo:g}, {hi:g}], got {v:g}")
    return v


@dataclass
class _Builder:
    """The stick model being assembled, the element group of each beam (for the mode labels), the
    lifting surfaces and the hub nodes."""

    model: StickModel = field(default_factory=StickModel)
    groups: dict = field(default_factory=dict)  # element group → list of (a, b) node pairs
    surfaces: list = field(default_factory=list)  # dlm.Surface
    hubs: list = field(default_factory=list)  # (hub name, node)
    clamped: list = field(default_factory=list)  # nodes held at all six DOFs (a semi-span wing's root)

    def node(self, name, position):
        return self.model.add_node(name, position)

    def beam(self, group, a, b, EA, GJ, EI_1, EI_2, up=(0.0, 0.0, 1.0)):
        self.model.add_beam(a, b, EA, GJ, EI_1, EI_2, up)
        self.groups.setdefault(group, []).append((a, b))

    def rigid_link(self, a, b):
        self.beam("link", a, b, STIFF, STIFF, STIFF, STIFF)

    def surface_nodes(self, prefix: str, root: np.ndarray, tip: np.ndarray, n: int, side: float):
        """Node indices and names of a beam from root to tip, mirrored to y < 0 for side −1."""
        names, idx = [], []
        for i, s in enumerate(np.linspace(0.0, 1.0, n)):
            p = root + s * (tip - root)
            p = np.array([p[0], side * p[1], p[2]])
            names.append(f"{prefix}{i}")
            idx.append(self.node(names[-1], p))
        return idx, names


AIRCRAFT_KINDS = ("free", "semispan")


@dataclass(frozen=True)
class _AircraftTable:
    """The ``[aircraft]`` table: name, number of modes, Mach number, reference chord [m], reduced
    frequencies of the doublet lattice, the modal damping ratio, the kind (``free``: a free-flying
    aircraft with fuselage, two wings and tails, six rigid-body modes; ``semispan``: one wing clamped
    at its root, no rigid-body mode) and the propeller whose rotor its hubs carry by default."""

    name: str
    n_modes: int
    mach: float
    reference_chord_m: float
    k_red: np.ndarray
    modal_damping_ratio: float
    kind: str = "free"
    propeller: str = "g5"

    @classmethod
    def from_table(cls, a: TomlTable) -> "_AircraftTable":
        out = cls(a.string("name"), a.integer("n_modes"), a.number("mach"), _ranged(a, "reference_chord_m", LENGTH_M, "m"),
                  np.array(a.numbers("reduced_frequencies"), dtype=float), _bounded(a, "modal_damping_ratio", 0.0, 0.3),
                  a.string("kind", "free"), a.string("propeller", "g5"))
        a.finish()
        if out.kind not in AIRCRAFT_KINDS:
            raise InputError(f"aircraft kind must be one of {', '.join(repr(k) for k in AIRCRAFT_KINDS)}, got {out.kind!r}")
        k_red = out.k_red
        if not (0.0 <= out.mach < 0.9):
            raise InputError("aircraft mach must lie in [0, 0.9) for the doublet lattice")
        if len(k_red) < 12 or k_red[0] != 0.0 or np.any(np.diff(k_red) <= 0) or k_red[-1] < 2.0:
            raise InputError("aircraft reduced_frequencies must start at 0, increase, hold at least 12 values and "
                             "reach at least 2")
        lowest = 7 if out.kind == "free" else 1
        if not lowest <= out.n_modes <= 200:
            raise InputError(f"aircraft n_modes must lie between {lowest} and 200")
        return out


def aircraft_propeller(path: str | Path) -> str:
    """The propeller that a parameter file's hubs carry unless told otherwise (``[aircraft]
    propeller``, default g5)."""
    data = read_toml(locate(path, "aircraft parameters"))
    name = data.get("aircraft", {}).get("propeller", "g5") if isinstance(data.get("aircraft"), dict) else "g5"
    return name if isinstance(name, str) else "g5"


def build_aircraft(path: str | Path, rotor: dict, nacelle_stiffness_scale: float = 1.0) -> AircraftModel:
    """Build the aircraft model from its parameter file.

    Parameters
    ----------
    path : path or str
        The TOML parameter file (aircraft/generic_turboprop.toml, aircraft/wingtip_semispan.toml),
        or a shipped one by name.
    rotor : dict
        ``mass_kg``, ``polar_inertia_kg_m2``, ``diametral_inertia_kg_m2``, ``rotor_speed_rad_s`` and
        ``rotation`` of each propeller (its rigid-body part and its spin).
    nacelle_stiffness_scale : float
        Factor on both engine mount springs (weakened mounts), > 0.
    """
    if not (math.isfinite(nacelle_stiffness_scale) and 0.0 < nacelle_stiffness_scale <= 100.0):
        raise InputError(f"nacelle stiffness scale must lie in (0, 100], got {nacelle_stiffness_scale:g}")
    b, aircraft, text = _structure(path, rotor, nacelle_stiffness_scale)
    return _assemble(b, aircraft, rotor, text)


def structural_modes(path: str | Path, rotor: dict, nacelle_stiffness_scale: float = 1.0) -> tuple[list, np.ndarray]:
    """The labels and frequencies [Hz] of the structure's modes without air (no doublet lattice):
    what a calibration of the parameter file iterates on."""
    b, aircraft, _ = _structure(path, rotor, nacelle_stiffness_scale)
    modes = b.model.modes(aircraft.n_modes, clamped=b.clamped)
    labels, _ = _label_modes(b, modes) if aircraft.kind == "free" else _label_semispan_modes(b, modes)
    return labels, modes.omega_rad_s / (2 * math.pi)


def semispan_wing_alone(path: str | Path):
    """The wing of a semi-span parameter file without its engine: its modes (clamped root) and
    generalized aerodynamics — the bare wing that the p-k solver is cross-checked on."""
    b, aircraft, _ = _structure(path, None, 1.0, engine=False)
    if aircraft.kind != "semispan":
        raise InputError(f"{aircraft.name} is not a semi-span model")
    modes = b.model.modes(aircraft.n_modes, clamped=b.clamped)
    positions = {nm: modes.nodes[k] for k, nm in enumerate(modes.names)}
    shapes = {nm: modes.at(k) for k, nm in enumerate(modes.names)}
    return modes, dlm.generalized_aerodynamics(b.surfaces, positions, shapes, aircraft.mach, aircraft.k_red,
                                               aircraft.reference_chord_m, xz_symmetry=True), aircraft


def _structure(path, rotor: dict | None, nacelle_stiffness_scale: float, engine: bool = True):
    """The stick model of a parameter file (its builder), its [aircraft] table and its text;
    ``engine=False`` leaves the engines off."""
    path = locate(path, "aircraft parameters")
    text = read_text(path)
    data = read_toml(path)
    source = path.name
    with name_errors_by_file(source):
        top = TomlTable(data, source)
        aircraft = _AircraftTable.from_table(top.table("aircraft"))
        b = _Builder()
        if aircraft.kind == "free":
            fuselage = _add_fuselage(b, top.table("fuselage"))
            wing_nodes = _add_wings(b, top.table("wing"), fuselage)
            for key, vertical in (("horizontal_tail", False), ("vertical_tail", True)):
                _add_tail(b, top.table(key), vertical, fuselage)
        else:  # one wing, clamped at its root
            wing_nodes = _add_wings(b, top.table("wing"), None)
        engine_table = top.table("engine")
        top.finish()
        if engine:
            _add_engines(b, engine_table, rotor, wing_nodes, nacelle_stiffness_scale)
    return b, aircraft, text


class _Fuselage:
    """The fuselage's nodes along x: the root of every other component hangs on the nearest one."""

    def __init__(self, x_m: np.ndarray, nodes: list[int]):
        self.x_m, self.nodes = x_m, nodes

    def nearest(self, x: float) -> int:
        return self.nodes[int(np.argmin(np.abs(self.x_m - x)))]


def _add_fuselage(b: _Builder, f: TomlTable) -> _Fuselage:
    xs, ms = np.array(f.numbers("x_m"), float), np.array(f.numbers("mass_kg"), float)
    EA, GJ, EIl, EIv = (_ranged(f, name, STIFFNESS, unit) for name, unit in
                        (("EA_N", "N"), ("GJ_N_m2", "N m^2"), ("EI_lateral_N_m2", "N m^2"), ("EI_vertical_N_m2", "N m^2")))
    f.finish()
    if len(xs) != len(ms) or len(xs) < 3:
        raise InputError("fuselage x_m and mass_kg must be lists of the same length (≥ 3)")
    if np.any(np.diff(xs) <= 0.0) or np.max(np.abs(xs)) > EXTENT_M:
        raise InputError(f"fuselage x_m must increase strictly (stations from nose to tail) within ±{EXTENT_M:g} m")
    if np.any(ms < MASS_KG[0]) or np.any(ms > MASS_KG[1]):
        raise InputError(f"fuselage mass_kg must lie in [{MASS_KG[0]:g}, {MASS_KG[1]:g}] kg at every station")
    fus = [b.node(f"fus{i}", (x, 0.0, 0.0)) for i, x in enumerate(xs)]
    for i in range(len(fus) - 1):
        b.beam("fuselage", fus[i], fus[i + 1], EA, GJ, EIl, EIv)
    for node, m in zip(fus, ms):
        b.model.add_mass(node, m, inertia=m * np.diag([1.0, 1.5, 1.5]))  # radius of gyration ≈ 1 m
    return _Fuselage(xs, fus)


def _add_wings(b: _Builder, w: TomlTable, fuselage: _Fuselage | None) -> dict:
    """Both wings on their elastic axis, with distributed mass and torsion inertia, on the
    fuselage; without one (a semi-span model) the right wing alone, clamped at its root.  Returns
    the node indices and names of each side ("R", "L")."""
    root_le, tip_le = _vec(w, "root_le_m"), _vec(w, "tip_le_m")
    c_root, c_tip = _ranged(w, "root_chord_m", LENGTH_M, "m"), _ranged(w, "tip_chord_m", LENGTH_M, "m")
    ea, cg = _bounded(w, "elastic_axis_over_chord", 0.0, 1.0), _bounded(w, "cg_over_chord", 0.0, 1.0)
    n_st = _count(w, "n_stations", 2, 200)
    m_root = _ranged(w, "mass_root_kg_m", MASS_PER_LENGTH_KG_M, "kg/m")
    m_tip = _ranged(w, "mass_tip_kg_m", MASS_PER_LENGTH_KG_M, "kg/m")
    j_ratio = _bounded(w, "torsion_inertia_over_chord2", 1e-6, 1.0)
    props = {k: (_ranged(w, f"{k}_root_N_m2", STIFFNESS, "N m^2"), _ranged(w, f"{k}_tip_N_m2", STIFFNESS, "N m^2"))
             for k in ("EI_bending", "EI_inplane", "GJ")}
    wing_EA = _ranged(w, "EA_N", STIFFNESS, "N")
    n_ps, n_pc = _count(w, "panels_span", 1, 500), _count(w, "panels_chord", 1, 100)
    w.finish()
    if not (root_le[1] >= 0.0 and tip_le[1] > root_le[1] + LENGTH_M[0]):
        raise InputError("the wing's root_le_m and tip_le_m must describe the right wing: 0 ≤ y_root < y_tip")
    wing_nodes = {}
    for side, tag in ((1.0, "R"), (-1.0, "L")) if fuselage is not None else ((1.0, "R"),):
        root_ea = root_le + np.array([ea * c_root, 0, 0])
        tip_ea = tip_le + np.array([ea * c_tip, 0, 0])
        idx, names = b.surface_nodes(f"wing{tag}", root_ea, tip_ea, n_st, side)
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
        if fuselage is not None:
            b.rigid_link(fuselage.nearest(root_ea[0]), idx[0])
        else:
            b.clamped.append(idx[0])
        b.surfaces.append(dlm.Surface(f"wing{tag}", tuple(root_le * [1, side, 1]), tuple(tip_le * [1, side, 1]),
                                      c_root, c_tip, n_ps, n_pc, tuple(names)))
    return wing_nodes


def _add_tail(b: _Builder, t: TomlTable, vertical: bool, fuselage: _Fuselage) -> None:
    """A horizontal tail (both sides) or the vertical tail, on an axis at 40 % of the chord."""
    root_le, tip_le = _vec(t, "root_le_m"), _vec(t, "tip_le_m")
    c_root, c_tip = _ranged(t, "root_chord_m", LENGTH_M, "m"), _ranged(t, "tip_chord_m", LENGTH_M, "m")
    n_st = _count(t, "n_stations", 2, 200)
    m_len = _ranged(t, "mass_kg_m", MASS_PER_LENGTH_KG_M, "kg/m")
    EIb, EIi, GJ = (_ranged(t, name, STIFFNESS, "N m^2") for name in ("EI_bending_N_m2", "EI_inplane_N_m2", "GJ_N_m2"))
    n_ps, n_pc = _count(t, "panels_span", 1, 500), _count(t, "panels_chord", 1, 100)
    t.finish()
    axis = 2 if vertical else 1  # the span runs up the fin, outboard on the tailplane
    if not (root_le[axis] >= 0.0 and tip_le[axis] >= root_le[axis] + LENGTH_M[0]):
        direction = "above" if vertical else "outboard of"
        raise InputError(f"{t.where}: tip_le_m must lie {direction} root_le_m (a surface with span, the right "
                         "half of a tailplane)")
    sides = ((1.0, ""),) if vertical else ((1.0, "R"), (-1.0, "L"))
    for side, tag in sides:
        root_ea = root_le + np.array([0.4 * c_root, 0, 0])
        tip_ea = tip_le + np.array([0.4 * c_tip, 0, 0])
        prefix = ("vt" if vertical else "ht") + tag
        idx, names = b.surface_nodes(prefix, root_ea, tip_ea, n_st, side)
        up = (0.0, 1.0, 0.0) if vertical else (0.0, 0.0, 1.0)  # bending toward the surface normal
        for i in range(n_st - 1):
            b.beam("tail", idx[i], idx[i + 1], STIFF, GJ, EIi, EIb, up)
        length = np.linalg.norm(tip_le - root_le)
        for i, node in enumerate(idx):
            width = length / (n_st - 1) * (0.5 if i in (0, n_st - 1) else 1.0)
            m = m_len * width
            c = c_root + i / (n_st - 1) * (c_tip - c_root)
            b.model.add_mass(node, m, inertia=m * np.diag([0.06 * c * c, 0.06 * c * c, 0.06 * c * c]))
        b.rigid_link(fuselage.nearest(root_ea[0]), idx[0])
        b.surfaces.append(dlm.Surface(prefix, tuple(root_le * [1, side, 1]), tuple(tip_le * [1, side, 1]),
                                      c_root, c_tip, n_ps, n_pc, tuple(names)))


def _add_engines(b: _Builder, e: TomlTable, rotor: dict, wing_nodes: dict, stiffness_scale: float = 1.0) -> None:
    """An engine on each wing: a nacelle on pitch and yaw mount springs about a pivot behind the
    hub, the rotor's rigid-body inertia at the hub.  The mount frequencies refer to the inertia of
    nacelle and rotor about the pivot; ``stiffness_scale`` multiplies both springs."""
    y_e, hub_x, hub_z = (_bounded(e, name, -EXTENT_M, EXTENT_M) for name in ("y_m", "hub_x_m", "hub_z_m"))
    a_p = _ranged(e, "pivot_distance_m", LENGTH_M, "m")
    m_n = _ranged(e, "nacelle_mass_kg", MASS_KG, "kg")
    d_n = _bounded(e, "nacelle_cg_behind_pivot_m", -LENGTH_M[1], LENGTH_M[1])
    I_n = _ranged(e, "nacelle_pitch_inertia_kg_m2", INERTIA_KG_M2, "kg m^2")
    I_nr = _ranged(e, "nacelle_roll_inertia_kg_m2", INERTIA_KG_M2, "kg m^2")
    f_pitch = _ranged(e, "mount_pitch_frequency_hz", MOUNT_FREQUENCY_HZ, "Hz")
    f_yaw = _ranged(e, "mount_yaw_frequency_hz", MOUNT_FREQUENCY_HZ, "Hz")
    e.finish()
    m_r, Ix, Id = rotor["mass_kg"], rotor["polar_inertia_kg_m2"], rotor["diametral_inertia_kg_m2"]
    I_pivot = I_n + m_n * d_n**2 + Id + m_r * a_p**2
    k_pitch, k_yaw = (stiffness_scale * I_pivot * (2 * math.pi * f) ** 2 for f in (f_pitch, f_yaw))
    span = [abs(b.model.nodes[i][1]) for i in wing_nodes["R"][0]]
    if not min(span) <= y_e <= max(span):
        raise InputError(f"engine y_m ({y_e:g} m) must lie on the wing, between y = {min(span):g} and {max(span):g} m")
    for side, tag in ((1.0, "R"), (-1.0, "L")):
        if tag not in wing_nodes:
            continue
        idx, _ = wing_nodes[tag]
        positions = np.array([b.model.nodes[i] for i in idx])
        attach = idx[int(np.argmin(np.abs(np.abs(positions[:, 1]) - y_e)))]
        pivot = np.array([hub_x + a_p, side * y_e, hub_z])
        pylon = b.node(f"pylon{tag}", pivot)
        nacelle = b.node(f"nacelle{tag}", pivot)
        hub = b.node(f"hub{tag}", (hub_x, side * y_e, hub_z))
        b.rigid_link(attach, pylon)
        b.model.add_spring(pylon, nacelle, np.diag([STIFF, STIFF, STIFF, STIFF, k_pitch, k_yaw]))
        b.rigid_link(nacelle, hub)
        b.model.add_mass(nacelle, m_n, offset=(d_n, 0.0, 0.0), inertia=np.diag([I_nr, I_n, I_n]))
        b.model.add_mass(hub, m_r, inertia=np.diag([Ix, Id, Id]))
        b.hubs.append((f"hub{tag}" if len(wing_nodes) > 1 else "hub", hub))


def _assemble(b: _Builder, aircraft: _AircraftTable, rotor: dict, text: str) -> AircraftModel:
    """Modes and labels of the assembled structure, Q_gen of its surfaces, the hub shapes and the
    rotors' gyroscopic coupling."""
    modes = b.model.modes(aircraft.n_modes, clamped=b.clamped)
    labels, rigid = _label_modes(b, modes) if aircraft.kind == "free" else _label_semispan_modes(b, modes)
    expected = 6 if aircraft.kind == "free" else 0
    if int(np.sum(rigid)) != expected:
        raise InputError(f"the aircraft has {int(np.sum(rigid))} rigid-body modes, not {expected} (below 0.05 Hz): a "
                         "part is too heavy or too soft against the rest — check the masses, stiffnesses and mount "
                         "frequencies")
    positions = {nm: modes.nodes[k] for k, nm in enumerate(modes.names)}
    shapes = {nm: modes.at(k) for k, nm in enumerate(modes.names)}
    # a semi-span wing's root is a plane of symmetry (the fuselage side or a wall)
    ga = dlm.generalized_aerodynamics(b.surfaces, positions, shapes, aircraft.mach, aircraft.k_red,
                                      aircraft.reference_chord_m, xz_symmetry=aircraft.kind == "semispan")
    if not np.all(np.isfinite(ga.Q_hh)):
        raise InputError("the doublet lattice gives non-finite forces for these surfaces: check their geometry")
    hub_shapes = np.array([HUB_FROM_MODEL @ modes.at(i) for _, i in b.hubs])
    damping = np.where(rigid, 0.0, aircraft.modal_damping_ratio)
    h = angular_momentum(rotor["rotation"], rotor["polar_inertia_kg_m2"], rotor["rotor_speed_rad_s"])
    return AircraftModel(aircraft.name, modes.omega_rad_s / (2 * math.pi), tuple(labels), rigid, damping,
                         aircraft.k_red, ga.Q_hh, aircraft.reference_chord_m, aircraft.mach,
                         tuple(n for n, _ in b.hubs), hub_shapes, gyroscopic_matrix(hub_shapes, h), h, text)


def gyroscopic_matrix(hub_shapes: np.ndarray, angular_momentum: float) -> np.ndarray:
    """Σ_hubs Φᵀ G Φ with G[θ, ψ] = h, G[ψ, θ] = −h (hub frame): the rotors' moments on the nacelles,
    M_θ = −h ψ̇ and M_ψ = h θ̇, moved to the left-hand side as damping."""
    G = np.zeros((6, 6))
    G[4, 5], G[5, 4] = angular_momentum, -angular_momentum
    return sum(p.T @ G @ p for p in hub_shapes)


# Global DOFs of a wing node (model axes x aft, y along the span, z up) by the deformation they
# carry in a wing along y: out-of-plane bending (z, θx), in-plane bending (x, θz), torsion (θy).
_WING_DEFORMATION = {"out-of-plane": (2, 3), "in-plane": (0, 5), "torsion": (4,)}


def _label_semispan_modes(b: _Builder, modes) -> tuple[list[str], np.ndarray]:
    """The modes of a clamped semi-span wing with its tip engine, each named by where its strain
    energy sits — the wing's out-of-plane or in-plane bending or its torsion (split by the global
    DOFs of a wing along y), the engine mount's pitch or yaw spring — and numbered per name."""
    group_of = {pair: group for group, pairs in b.groups.items() for pair in pairs}
    labels, counts = [], {}
    for j in range(len(modes.omega_rad_s)):
        phi = modes.shapes[:, j]
        energy = {}
        for a, c, block in b.model.stiffness_blocks:
            idx = np.r_[6 * a:6 * a + 6, 6 * c:6 * c + 6]
            u = phi[idx]
            group = group_of.get((a, c))
            if group == "wing":
                for name, dofs in _WING_DEFORMATION.items():
                    sel = list(dofs) + [6 + d for d in dofs]
                    energy[f"wing {name}"] = energy.get(f"wing {name}", 0.0) + 0.5 * u[sel] @ block[np.ix_(sel, sel)] @ u[sel]
            elif group is None:  # a mount spring
                d = u[6:] - u[:6]
                energy["engine pitch"] = energy.get("engine pitch", 0.0) + 0.5 * block[4, 4] * d[4] ** 2
                energy["engine yaw"] = energy.get("engine yaw", 0.0) + 0.5 * block[5, 5] * d[5] ** 2
        main = max(energy, key=energy.get)
        counts[main] = counts.get(main, 0) + 1
        labels.append(f"{main} {counts[main]}")
    return labels, np.zeros(len(modes.omega_rad_s), dtype=bool)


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
    for a, c, block in b.model.stiffness_blocks:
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
