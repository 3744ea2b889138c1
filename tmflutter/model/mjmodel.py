"""MuJoCo model of an isolated propeller on a hub carrier with prescribed 6-DOF motion.

World frame = hub (nacelle) frame at rest: x forward, y right, z down; no gravity, no contacts.

    world
    └── carrier      nearly massless; slide x, y, z then hinge x, y, z, each with a huge armature
        └── hub      rigid hub; spin hinge about x with a huge armature (constant rotor speed)
            ├── site hub_center + force and torque sensors (wrench of the carrier on the rotor)
            └── blade0 … blade{N-1}

Blade frame (before the collective): X along the span (radial), Y = e_x × X, Z = e_x (along the
rotor axis, forward).  The collective turns the blade frame about X so that the leading edge
moves toward +x; sections inside it carry only their twist.  Prescribing the carrier through
joint armature follows ../shared/FIELD-NOTES.md: it reproduces commanded motion far better than a
weld or position actuators.
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

import mujoco
import numpy as np

from ..errors import InputError
from ..inputs.case import check_blade_model
from ..inputs.propeller import Propeller
from ..inputs.settings import IdentificationSettings
from . import aero

CARRIER_JOINTS = ("carrier_x", "carrier_y", "carrier_z", "carrier_phi", "carrier_theta", "carrier_psi")
_CARRIER_AXES = ("1 0 0", "0 1 0", "0 0 1", "1 0 0", "0 1 0", "0 0 1")
_CARRIER_TYPES = ("slide", "slide", "slide", "hinge", "hinge", "hinge")


@dataclass(frozen=True)
class BodyInertia:
    """Rigid-body inertia in a body frame: mass [kg], COM [m], full inertia about the COM [kg m²]."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray


def _gauss(a: float, b: float, n: int = 8) -> tuple[np.ndarray, np.ndarray]:
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (b - a) * x + 0.5 * (a + b), 0.5 * (b - a) * w


def blade_strips(prop: Propeller) -> dict[str, np.ndarray]:
    """Radial strips of one blade: mid radius r [m], width [m], chord [m], twist [rad], polar."""
    b = prop.blade
    edges = np.linspace(b.root_radius_m, prop.radius_m, b.n_sections + 1)
    r = 0.5 * (edges[1:] + edges[:-1])
    out = {"r": r, "width": np.diff(edges), "chord": b.chord_m(r), "twist": b.twist(r)}
    out.update(prop.airfoil.coefficients(r, prop.radius_m))
    return out


def section_vectors(spin_sign: float, twist: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Chord and normal unit vectors in the (pitched) blade frame for a local twist [rad]."""
    c, s = np.cos(twist), np.sin(twist)
    zero = np.zeros_like(twist)
    e_c = np.stack([zero, spin_sign * c, s], axis=-1)
    e_n = np.stack([zero, -spin_sign * s, c], axis=-1)
    return e_c, e_n


# A section's mass spreads along its chord (radius of gyration k about the quarter chord) and, by a
# tenth of that, across its thickness: a flat plate would sit on the edge of the triangle
# inequality of rigid-body inertia, which MuJoCo rejects.
THICKNESS_GYRATION_RATIO = 0.1


def section_gyration_m(prop: Propeller, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Radii of gyration of the section mass about the quarter chord, along the chord and across
    it [m]."""
    k = prop.blade.torsion_radius_of_gyration_over_chord * prop.blade.chord_m(r)
    return k, THICKNESS_GYRATION_RATIO * k


def blade_segment_inertia(prop: Propeller, r_start: float, r_end: float) -> BodyInertia:
    """Inertia of the blade between two radii in a blade frame with origin on the pitch axis at
    ``r_start``: the mass line on the quarter-chord axis plus each section's spread along and
    across its chord."""
    r, w = _gauss(r_start, r_end, 16)
    m = prop.blade.mass_per_length_kg_m(r) * w
    mass = float(m.sum())
    x = r - r_start
    xc = float((m * x).sum() / mass)
    e_c, e_n = section_vectors(prop.spin_sign, prop.blade.twist(r))
    k_chord, k_thick = section_gyration_m(prop, r)
    inertia = np.zeros((3, 3))
    for mi, xi, kc, kt, ec, en in zip(m, x, k_chord, k_thick, e_c, e_n):
        d = np.array([xi - xc, 0.0, 0.0])
        inertia += mi * (np.dot(d, d) * np.eye(3) - np.outer(d, d))
        inertia += mi * (kc**2 * (np.eye(3) - np.outer(ec, ec)) + kt**2 * (np.eye(3) - np.outer(en, en)))
    return BodyInertia(mass, np.array([xc, 0.0, 0.0]), inertia)


# Blade hinges of each elastic segment, at its root, in the (pitched) blade frame: out-of-plane
# bending turns about Y (the tip moves along the rotor axis Z), in-plane bending about Z, torsion
# about the span X.
BLADE_HINGES = (("oop", "0 1 0"), ("ip", "0 0 1"), ("tor", "1 0 0"))


def hinge_stiffness(prop: Propeller, edges: np.ndarray) -> dict[str, np.ndarray]:
    """Spring stiffness [N m/rad] of the hinges at the segment roots ``edges[:-1]``.

    A hinge stands for the beam between the midpoints of its two neighbouring segments, k = EI/Δ with
    Δ the mean of their lengths, and half the first segment at the clamped root.  Against the
    Euler–Bernoulli cantilever this lumped chain of 10 equal segments is 0.46 %, 1.6 % and 2.6 % low
    on the first three bending frequencies (a full segment at the root would be 9 % low).
    """
    el = prop.blade.elastic
    length = np.diff(edges)
    span = np.empty_like(length)
    span[0] = 0.5 * length[0]
    span[1:] = 0.5 * (length[1:] + length[:-1])
    r = edges[:-1]
    return {"oop": el.EI_oop_N_m2(r) / span, "ip": el.EI_ip_N_m2(r) / span, "tor": el.GJ_N_m2(r) / span}


def _rot_x(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def blade_frame(prop: Propeller, k: int, collective_rad: float) -> np.ndarray:
    """Orientation of blade ``k`` in the hub frame (columns: span X, Y, Z), collective applied."""
    psi = 2.0 * math.pi * k / prop.n_blades
    e_r = np.array([0.0, math.cos(psi), math.sin(psi)])
    e_x = np.array([1.0, 0.0, 0.0])
    azimuth = np.column_stack([e_r, np.cross(e_x, e_r), e_x])
    return azimuth @ _rot_x(prop.spin_sign * collective_rad)


def _fmt(v) -> str:
    return " ".join(f"{float(x):.17g}" for x in np.ravel(v))


def _inertial_xml(bi: BodyInertia, indent: str) -> str:
    I = bi.inertia
    full = [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]
    return f'{indent}<inertial pos="{_fmt(bi.com)}" mass="{bi.mass:.17g}" fullinertia="{_fmt(full)}"/>\n'


@dataclass(frozen=True)
class ModelDescription:
    """A generated propeller model: its MJCF text and its aerodynamic sections by body name."""

    mjcf: str
    section_bodies: tuple[str, ...]
    section_table: np.ndarray
    section_radius_m: np.ndarray
    section_blade: np.ndarray
    collective_rad: float
    blades: str


def describe_model(prop: Propeller, collective_rad: float, blades: str = "rigid",
                   settings: IdentificationSettings | None = None) -> ModelDescription:
    """Build the MJCF text of the propeller at a given collective pitch [rad]."""
    settings = settings or IdentificationSettings()
    check_blade_model(prop, blades)
    elastic = prop.blade.elastic if blades == "elastic" else None
    dt = settings.timestep_for(blades)
    if elastic is not None and dt > 2.0 * elastic.damping_time_s * (1 + 1e-9):
        raise InputError(f"elastic time step {dt:g} s exceeds twice the blade damping time "
                         f"{elastic.damping_time_s:g} s: the blade hinge springs would go unstable")
    arm = settings.carrier_armature
    strips = blade_strips(prop)
    e_c, e_n = section_vectors(prop.spin_sign, strips["twist"])
    r_root, radius = prop.blade.root_radius_m, prop.radius_m
    offset = prop.blade.sweep_m * (strips["r"] / radius) ** 2

    hub = prop.hub
    lines = [
        f'<mujoco model={quoteattr(f"{prop.name}-{prop.variant}-{blades}")}>\n',
        '  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>\n',
        # implicitfast integrates the elastic hinges' damping implicitly (what makes β·k damping stable)
        f'  <option timestep="{dt:.17g}" gravity="0 0 0" '
        f'integrator="{"implicitfast" if elastic is not None else "Euler"}">\n',
        '    <flag contact="disable"/>\n',
        '  </option>\n',
        '  <visual><global offwidth="1280" offheight="960"/></visual>\n',
        '  <worldbody>\n',
        '    <light pos="6 0 -6" dir="-1 0 1"/>\n',
        '    <body name="carrier">\n',
        '      <inertial pos="0 0 0" mass="1e-3" diaginertia="1e-4 1e-4 1e-4"/>\n',
    ]
    for name, jtype, axis in zip(CARRIER_JOINTS, _CARRIER_TYPES, _CARRIER_AXES):
        lines.append(f'      <joint name="{name}" type="{jtype}" axis="{axis}" armature="{arm:.17g}"/>\n')
    lines += [
        '      <body name="hub">\n',
        f'        <inertial pos="0 0 0" mass="{hub.mass_kg:.17g}" diaginertia="'
        f'{hub.polar_inertia_kg_m2:.17g} {hub.diametral_inertia_kg_m2:.17g} {hub.diametral_inertia_kg_m2:.17g}"/>\n',
        f'        <joint name="spin" type="hinge" axis="1 0 0" armature="{arm:.17g}"/>\n',
        '        <site name="hub_center" pos="0 0 0"/>\n',
        f'        <geom type="cylinder" fromto="-0.15 0 0 0.25 0 0" size="{r_root * 0.9:.4g}" '
        'contype="0" conaffinity="0" rgba="0.6 0.6 0.65 1"/>\n',
    ]
    rows, bodies, radii, blade_index = [], [], [], []
    n_seg = elastic.n_segments if elastic is not None else 1
    edges = np.linspace(r_root, radius, n_seg + 1)
    inertias = [blade_segment_inertia(prop, a, b) for a, b in zip(edges[:-1], edges[1:])]
    springs = hinge_stiffness(prop, edges) if elastic is not None else None
    mid_chord = float(prop.blade.chord_m(0.5 * (r_root + radius)))
    for k in range(prop.n_blades):
        frame = blade_frame(prop, k, collective_rad)
        pos = frame[:, 0] * r_root
        indent = "        "
        for i in range(n_seg):
            name = f"blade{k}" if elastic is None else f"blade{k}_seg{i}"
            where = (f'pos="{_fmt(pos)}" xyaxes="{_fmt(frame[:, 0])} {_fmt(frame[:, 1])}"' if i == 0
                     else f'pos="{edges[i] - edges[i - 1]:.17g} 0 0"')
            lines.append(f'{indent}<body name="{name}" {where}>\n')
            lines.append(_inertial_xml(inertias[i], indent + "  "))
            if elastic is not None:
                for kind, axis in BLADE_HINGES:
                    stiffness = springs[kind][i]
                    lines.append(f'{indent}  <joint name="blade{k}_{kind}{i}" type="hinge" axis="{axis}" '
                                 f'stiffness="{stiffness:.17g}" damping="{elastic.damping_time_s * stiffness:.17g}"/>\n')
            length = edges[i + 1] - edges[i]
            lines.append(f'{indent}  <geom type="box" pos="{0.5 * length:.6g} 0 0" size="{0.5 * length:.6g} '
                         f'{0.5 * mid_chord:.6g} 0.01" contype="0" conaffinity="0" rgba="0.55 0.35 0.2 1"/>\n')
            indent += "  "
            for j in np.flatnonzero((strips["r"] >= edges[i]) & (strips["r"] < edges[i + 1] + 1e-12 * (i == n_seg - 1))):
                local = np.array([strips["r"][j] - edges[i], 0.0, 0.0]) - offset[j] * e_c[j]
                polar = (strips["chord"][j], strips["width"][j], strips["CL0"][j], strips["CLa"][j],
                         strips["CMa"][j], strips["CD0"][j])
                if elastic is None:
                    # rigid blades are welded to the hub: their sections ride on the hub body, in the
                    # hub frame, so that the kernel sums one long run of sections (much faster)
                    rows.append(aero.section_row(pos + frame @ local, frame @ e_c[j], frame @ e_n[j], *polar))
                    bodies.append("hub")
                else:
                    rows.append(aero.section_row(local, e_c[j], e_n[j], *polar))
                    bodies.append(name)
                radii.append(strips["r"][j])
                blade_index.append(k)
        for i in range(n_seg):
            indent = indent[:-2]
            lines.append(f"{indent}</body>\n")
    lines += [
        '      </body>\n',
        '    </body>\n',
        '  </worldbody>\n',
        '  <sensor>\n',
        '    <force name="hub_force" site="hub_center"/>\n',
        '    <torque name="hub_torque" site="hub_center"/>\n',
        '  </sensor>\n',
        '</mujoco>\n',
    ]
    return ModelDescription(
        mjcf="".join(lines), section_bodies=tuple(bodies), section_table=np.array(rows),
        section_radius_m=np.array(radii), section_blade=np.array(blade_index), collective_rad=collective_rad,
        blades=blades)


@contextmanager
def mujoco_warnings():
    """Collect MuJoCo's warnings during a run instead of letting it print them on stdout (which
    belongs to ``--json``); the run's checks report them."""
    messages: list[str] = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(messages.append)
    try:
        yield messages
    finally:
        mujoco.set_mju_user_warning(previous)



def compile_mjcf(mjcf: str) -> mujoco.MjModel:
    """MuJoCo's model of an MJCF text; its complaint (several lines) as one ``InputError`` line."""
    with mujoco_warnings():
        try:
            return mujoco.MjModel.from_xml_string(mjcf)
        except ValueError as exc:
            raise InputError(f"MuJoCo refuses the propeller model: {' '.join(str(exc).split())}") from None


@dataclass
class CompiledModel:
    """A compiled propeller model with the indices the simulation loop needs."""

    description: ModelDescription
    model: mujoco.MjModel
    sections: aero.SectionTable
    carrier_qpos: np.ndarray
    carrier_dof: np.ndarray
    spin_qpos: int
    spin_dof: int
    hub_body: int
    force_adr: int
    torque_adr: int
    section_columns: np.ndarray
    blade_qpos: np.ndarray
    blade_dof: np.ndarray
    blade_kind: tuple[str, ...]
    blade_of: np.ndarray

    @property
    def timestep_s(self) -> float:
        return float(self.model.opt.timestep)

    def mass_matrix(self) -> np.ndarray:
        """MuJoCo's joint-space mass matrix at the initial state, armature included, (nv, nv)."""
        data = mujoco.MjData(self.model)
        with mujoco_warnings():
            mujoco.mj_forward(self.model, data)
        full = np.zeros((self.model.nv, self.model.nv))
        mujoco.mj_fullM(self.model, data, full)
        return full

    @property
    def polar_inertia_kg_m2(self) -> float:
        """Polar inertia of the rotor about the shaft [kg m²], from MuJoCo's mass matrix."""
        return float(self.mass_matrix()[self.spin_dof, self.spin_dof] - self.model.dof_armature[self.spin_dof])

    def rotor_mass_properties(self) -> tuple[float, float]:
        """Mass [kg] and diametral inertia about the hub centre [kg m²] of the rotor (hub + blades),
        read from MuJoCo's mass matrix: the carrier's y-slide and θ-hinge diagonal minus armature."""
        full = self.mass_matrix()
        arm = self.model.dof_armature
        carrier = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, "carrier")
        dy, dth = self.carrier_dof[1], self.carrier_dof[4]
        return (float(full[dy, dy] - arm[dy] - self.model.body_mass[carrier]),
                float(full[dth, dth] - arm[dth] - self.model.body_inertia[carrier][1]))


def compile_model(desc: ModelDescription) -> CompiledModel:
    model = compile_mjcf(desc.mjcf)

    def jid(name):
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)

    carrier = [jid(n) for n in CARRIER_JOINTS]
    spin = jid("spin")
    body_ids = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n) for n in desc.section_bodies],
                        dtype=np.int64)
    sections = aero.SectionTable(body=body_ids, table=np.ascontiguousarray(desc.section_table),
                                 radius_m=desc.section_radius_m, blade=desc.section_blade)
    hinges = [j for j in range(model.njnt) if model.joint(j).name.startswith("blade")]
    kinds = tuple(model.joint(j).name.split("_", 1)[1].rstrip("0123456789") for j in hinges)
    fs = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, "hub_force")
    ts = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, "hub_torque")
    return CompiledModel(
        description=desc, model=model, sections=sections,
        carrier_qpos=np.array([model.jnt_qposadr[j] for j in carrier], dtype=np.int64),
        carrier_dof=np.array([model.jnt_dofadr[j] for j in carrier], dtype=np.int64),
        spin_qpos=int(model.jnt_qposadr[spin]), spin_dof=int(model.jnt_dofadr[spin]),
        hub_body=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "hub"),
        force_adr=int(model.sensor_adr[fs]), torque_adr=int(model.sensor_adr[ts]),
        section_columns=sections.columns,
        blade_qpos=np.array([model.jnt_qposadr[j] for j in hinges], dtype=np.int64),
        blade_dof=np.array([model.jnt_dofadr[j] for j in hinges], dtype=np.int64),
        blade_kind=kinds,
        blade_of=np.array([int(model.joint(j).name[5:].split("_")[0]) for j in hinges], dtype=np.int64))


def build_model(prop: Propeller, collective_rad: float, blades: str = "rigid",
                settings: IdentificationSettings | None = None) -> CompiledModel:
    """Describe and compile the propeller model at a collective pitch [rad]."""
    return compile_model(describe_model(prop, collective_rad, blades, settings))
