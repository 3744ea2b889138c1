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
joint armature (docs/theory.md#the-mujoco-model): it reproduces commanded motion far better than a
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
from ..inputs.propeller import BladeElastic, Propeller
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


def sweep_offset(prop: Propeller, r) -> np.ndarray:
    """s (r/R)² e_c(r) at radii ``r`` (..., 3), in the (pitched) blade frame [m]: e_c points to the
    leading edge, so a swept section lies at minus this (toward the trailing edge)."""
    r = np.asarray(r, dtype=float)
    e_c, _ = section_vectors(prop.spin_sign, prop.blade.twist(r))
    return (prop.blade.sweep_m * (r / prop.radius_m) ** 2)[..., None] * e_c


def axis_offset(prop: Propeller, r) -> np.ndarray:
    """Where the blade's mass and hinge line lies off the straight pitch axis at radii ``r`` (..., 3):
    −``sweep_offset`` for a geometric sweep, none for an aerodynamic one.  The elastic chain's
    segment roots move onto it, its hinge axes turn with its tangent (``hinge_axes``) and the
    springs keep their radial lengths."""
    r = np.asarray(r, dtype=float)
    return -sweep_offset(prop, r) if prop.blade.sweep_kind == "geometric" else np.zeros(r.shape + (3,))


def hinge_axes(prop: Propeller, r: float) -> dict[str, str]:
    """The elastic hinges' axes at radius ``r`` in the blade frame: torsion along the blade's axis
    (the curve of a geometric sweep: its local sweep angle is 2s/R = 7.6° at the tip for s = 0.1 m),
    the two bending axes square to it — a bending moment of a curved blade twists it where the axis
    turns, as a beam's does.  A straight blade's: the blade frame's own (``BLADE_HINGES``)."""
    if prop.blade.sweep_kind != "geometric" or prop.blade.sweep_m == 0.0:
        return dict(BLADE_HINGES)
    h = 1e-6 * prop.radius_m
    tangent = np.array([2.0 * h, 0.0, 0.0]) + axis_offset(prop, r + h) - axis_offset(prop, r - h)
    tangent /= np.linalg.norm(tangent)
    flap = np.array([0.0, 1.0, 0.0]) - tangent[1] * tangent
    flap /= np.linalg.norm(flap)
    return {"oop": _fmt(flap), "ip": _fmt(np.cross(tangent, flap)), "tor": _fmt(tangent)}


def blade_segment_inertia(prop: Propeller, r_start: float, r_end: float) -> BodyInertia:
    """Inertia of the blade between two radii in a blade frame with origin on the blade's axis at
    ``r_start`` (the straight pitch axis, or the curved one of a geometric sweep): the mass line on
    the quarter-chord axis plus each section's spread along and across its chord."""
    r, w = _gauss(r_start, r_end, 16)
    m = prop.blade.mass_per_length_kg_m(r) * w
    mass = float(m.sum())
    pos = np.zeros((len(r), 3))
    pos[:, 0] = r - r_start
    pos += axis_offset(prop, r) - axis_offset(prop, r_start)
    com = np.array([float((m * pos[:, k]).sum() / mass) for k in range(3)])  # (summed as before: same bits)
    e_c, e_n = section_vectors(prop.spin_sign, prop.blade.twist(r))
    k_chord, k_thick = section_gyration_m(prop, r)
    inertia = np.zeros((3, 3))
    for mi, pi, kc, kt, ec, en in zip(m, pos, k_chord, k_thick, e_c, e_n):
        d = pi - com
        inertia += mi * (np.dot(d, d) * np.eye(3) - np.outer(d, d))
        inertia += mi * (kc**2 * (np.eye(3) - np.outer(ec, ec)) + kt**2 * (np.eye(3) - np.outer(en, en)))
    return BodyInertia(mass, com, inertia)


# The shank between a blade's flap hinge and its root: a point mass at the hinge [kg] (MuJoCo wants
# mass on a body whose children move on joints of their own).
JOINT_BODY_MASS_KG = 1e-3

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


def _rot_y(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix by ``angle`` [rad] about the unit vector ``axis`` (Rodrigues)."""
    a = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * K @ K


def azimuth_frame(prop: Propeller, k: int) -> np.ndarray:
    """Unpitched, unconed frame of blade ``k`` in the hub frame (columns: radial X, Y = e_x × X, Z = e_x)."""
    psi = 2.0 * math.pi * k / prop.n_blades
    e_r = np.array([0.0, math.cos(psi), math.sin(psi)])
    e_x = np.array([1.0, 0.0, 0.0])
    return np.column_stack([e_r, np.cross(e_x, e_r), e_x])


def coned_frame(prop: Propeller, k: int) -> np.ndarray:
    """Blade ``k``'s frame with the precone applied (the tip forward, toward +x, by β_p), unpitched."""
    frame = azimuth_frame(prop, k)
    if prop.hub.precone_rad != 0.0:  # (the rigid hub's frames stay bit-identical without precone)
        frame = frame @ _rot_y(-prop.hub.precone_rad)
    return frame


def flap_axis(prop: Propeller) -> np.ndarray:
    """Axis of an articulated blade's flap hinge in its coned frame: positive rotation moves the tip
    forward (+x); skewed by δ3 toward the span so that flapping β pitches the blade by −β tan δ3
    (pitch is rotation about σ X, σ the spin sign)."""
    d3 = prop.hub.delta3_rad
    return np.array([-prop.spin_sign * math.sin(d3), -math.cos(d3), 0.0])


def blade_frame(prop: Propeller, k: int, collective_rad: float) -> np.ndarray:
    """Orientation of blade ``k`` in the hub frame (columns: span X, Y, Z), precone and collective
    applied, flap hinges at zero."""
    return coned_frame(prop, k) @ _rot_x(prop.spin_sign * collective_rad)


def hinge_radius(prop: Propeller) -> float:
    """Radius of the flap hinges [m]: e of an articulated hub, 0 for a gimbal (and a rigid hub)."""
    return prop.hub.hinge_radius_m if prop.hub.type == "articulated" else 0.0


def blade_root(prop: Propeller, k: int) -> np.ndarray:
    """Position of blade ``k``'s root (start of the aerodynamic and elastic blade) in the hub frame
    [m]: along the coned blade axis from the flap hinge (at the hub centre but for an articulated hub)."""
    e = hinge_radius(prop)
    return e * azimuth_frame(prop, k)[:, 0] + (prop.blade.root_radius_m - e) * coned_frame(prop, k)[:, 0]


def gimbal_modes(n_blades: int) -> list[np.ndarray]:
    """Weights w of the multiblade modes Σ w_k β_k that a gimbal holds at zero: the collective
    (coning) mode and every harmonic but the first (the two cyclic modes, the disc's tilt)."""
    psi = 2.0 * np.pi * np.arange(n_blades) / n_blades
    modes = [np.ones(n_blades)]
    for n in range(2, n_blades // 2 + 1):
        modes.append(np.cos(n * psi))
        if 2 * n != n_blades:
            modes.append(np.sin(n * psi))
    return modes


# The gimbal's equality constraints: critically damped with a time constant of 1 ms (at least two
# steps) and an impedance near one.  The held modes then ring near 1e3 rad/s, far above the whirl
# and flap modes they do not couple with anyway; as stiff as MuJoCo allows (two steps, 2e-4 s with
# the elastic blades' 1e-4 s) they made the elastic chain diverge within 0.1 s.  A coning moment of
# 360 N m per blade (G5 at 2 kN of thrust) opens the held coning by ~6e-4 rad.
GIMBAL_TIME_CONSTANT_S = 1e-3
GIMBAL_SOLIMP = "0.9999 0.9999 0.001 0.5 2"


def gimbal_constraints(prop: Propeller, timestep_s: float) -> list[str]:
    """MJCF of the gimbal's constraints: a fixed tendon per held multiblade mode, its length held at zero."""
    modes = gimbal_modes(prop.n_blades)
    lines = ["  <tendon>\n"]
    for i, w in enumerate(modes):
        lines.append(f'    <fixed name="gimbal_mode{i}">\n')
        lines += [f'      <joint joint="blade{k}_flap" coef="{c:.17g}"/>\n' for k, c in enumerate(w) if abs(c) > 1e-12]
        lines.append("    </fixed>\n")
    lines.append("  </tendon>\n  <equality>\n")
    lines += [f'    <tendon tendon1="gimbal_mode{i}" solref="{max(2 * timestep_s, GIMBAL_TIME_CONSTANT_S):.17g} 1" '
              f'solimp="{GIMBAL_SOLIMP}"/>\n'
              for i in range(len(modes))]
    lines.append("  </equality>\n")
    return lines


def _fmt(v) -> str:
    return " ".join(f"{float(x):.17g}" for x in np.ravel(v))


def _inertial_xml(bi: BodyInertia, indent: str) -> str:
    I = bi.inertia
    full = [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]
    return f'{indent}<inertial pos="{_fmt(bi.com)}" mass="{bi.mass:.17g}" fullinertia="{_fmt(full)}"/>\n'


def _solver_tolerance(prop: Propeller, locked_hub) -> str:
    """A gimbal's constraints are solved to rounding (MuJoCo's default stops the Newton solver at a
    relative improvement of 1e-8: a perturbation of the flap angles by 1e-7 then left the constraint
    forces unchanged and the static equilibrium's Jacobian singular)."""
    return ' tolerance="1e-14"' if prop.hub.type == "gimbal" and locked_hub is None else ""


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
    rotor_radius_m: float = math.nan


def describe_model(prop: Propeller, collective_rad: float, blades: str = "rigid",
                   settings: IdentificationSettings | None = None,
                   locked_hub: tuple[float, ...] | None = None) -> ModelDescription:
    """Build the MJCF text of the propeller at a given collective pitch [rad].

    ``locked_hub`` locks the flap hinges of a flapping hub at the given angles, one per blade [rad]:
    the bodies are built there and the joints (and the gimbal's constraints) left out.

    A gimbal is built as its linear kinematics: a flap hinge per blade at the hub centre (e = 0,
    skewed by δ3 like an articulated one, the blade's pitch relative to the shaft kept by its pitch
    link), the blades' flapping held to a rigid tilt of the rotor disc by equality constraints on
    every multiblade mode but the two cyclic ones (coning and, for N ≥ 4, the differential modes).
    The gimbal's spring and damper per axis, K and C, become 2K/N and 2C/N per hinge: the same
    energy and dissipation for a tilt.  Welding the blades to a tilting yoke instead would feather
    each blade by the tilt about its span — a 90° pitch-flap coupling that no gimbal with pitch
    links has (it makes the windmilling G5 on a soft gimbal diverge within a second).
    """
    settings = settings or IdentificationSettings()
    _check_model_inputs(prop, blades, settings, locked_hub)
    elastic = prop.blade.elastic if blades == "elastic" else None
    chain = _blade_chain(prop, elastic)
    bodies, table, radii, blade_index = _section_table(prop, collective_rad, chain)
    return ModelDescription(
        mjcf=_mjcf(prop, collective_rad, blades, settings, chain, locked_hub), section_bodies=bodies,
        section_table=table, section_radius_m=radii, section_blade=blade_index, collective_rad=collective_rad,
        blades=blades, rotor_radius_m=prop.radius_m)


def _check_model_inputs(prop: Propeller, blades: str, settings: IdentificationSettings,
                       locked_hub: tuple[float, ...] | None) -> None:
    """Refuse a model that cannot be built: a hub lock with the wrong number of angles, a blade model
    the propeller has no data for, an elastic time step its hinge springs cannot hold."""
    if locked_hub is not None:
        expected = prop.n_blades if prop.hub.flapping else 0
        if len(locked_hub) != expected:
            raise InputError(f"a locked {prop.hub.type} hub takes {expected} angles, got {len(locked_hub)}")
    check_blade_model(prop, blades)
    elastic = prop.blade.elastic if blades == "elastic" else None
    dt = settings.timestep_for(blades)
    if elastic is not None and dt > 2.0 * elastic.damping_time_s * (1 + 1e-9):
        raise InputError(f"elastic time step {dt:g} s exceeds twice the blade damping time "
                         f"{elastic.damping_time_s:g} s: the blade hinge springs would go unstable")


@dataclass(frozen=True)
class _BladeChain:
    """What every blade's chain of bodies shares: one body for rigid blades, a segment per hinge
    station for elastic ones (``elastic``: the blade's elastic data, None for rigid blades)."""

    elastic: BladeElastic | None
    edges: np.ndarray  # (n_seg + 1,) segment edges [m]
    roots: np.ndarray  # (n_seg + 1, 3) the edges on the blade's axis (curved by a geometric sweep) [m]
    inertias: list[BodyInertia]  # per segment, in its frame
    springs: dict[str, np.ndarray] | None  # the elastic hinges' stiffness per kind [N m/rad]

    @property
    def n_segments(self) -> int:
        return len(self.edges) - 1

    def body_name(self, k: int, i: int) -> str:
        """The name of segment ``i`` of blade ``k``."""
        return f"blade{k}" if self.elastic is None else f"blade{k}_seg{i}"


def _blade_chain(prop: Propeller, elastic: BladeElastic | None) -> _BladeChain:
    n_seg = elastic.n_segments if elastic is not None else 1
    edges = np.linspace(prop.blade.root_radius_m, prop.radius_m, n_seg + 1)
    return _BladeChain(elastic, edges, axis_offset(prop, edges),
                       [blade_segment_inertia(prop, a, b) for a, b in zip(edges[:-1], edges[1:])],
                       hinge_stiffness(prop, edges) if elastic is not None else None)


def _flap_joint_attributes(prop: Propeller, elastic: BladeElastic | None) -> str:
    """The stiffness and damping of a flap hinge's joint (MJCF attributes) from the hub's flap
    spring and damper."""
    hub = prop.hub
    # the spring and damper act on the flap β = γ cos δ3 of a hinge turned by γ about its skewed
    # axis: K γ² cos² δ3 is the energy of K β²; a gimbal's per axis become 2/N of that per hinge
    per_hinge = (2.0 / prop.n_blades if hub.type == "gimbal" else 1.0) * math.cos(hub.delta3_rad) ** 2
    spring = per_hinge * hub.flap_spring_N_m_per_rad
    # with elastic blades the flap spring joins the chain of explicit hinge springs and takes their
    # stiffness-proportional damping β·K as well (for G5's default spring ζ_β grows by 3e-4)
    damper = per_hinge * hub.flap_damping_N_m_s_per_rad + (elastic.damping_time_s * spring if elastic else 0.0)
    return f'stiffness="{spring:.17g}" damping="{damper:.17g}"'


def _mjcf(prop: Propeller, collective_rad: float, blades: str, settings: IdentificationSettings,
          chain: _BladeChain, locked_hub: tuple[float, ...] | None) -> str:
    """The model's MJCF text: the carrier and hub, each blade's bodies, the gimbal's constraints and
    the hub's sensors."""
    dt = settings.timestep_for(blades)
    lines = _carrier_and_hub_xml(prop, blades, dt, settings.carrier_armature, chain.elastic, locked_hub)
    for k in range(prop.n_blades):
        lines += _blade_xml(prop, k, collective_rad, chain, locked_hub)
    lines += [
        '      </body>\n',
        '    </body>\n',
        '  </worldbody>\n',
        *(gimbal_constraints(prop, dt) if prop.hub.type == "gimbal" and locked_hub is None else []),
        '  <sensor>\n',
        '    <force name="hub_force" site="hub_center"/>\n',
        '    <torque name="hub_torque" site="hub_center"/>\n',
        '  </sensor>\n',
        '</mujoco>\n',
    ]
    return "".join(lines)


def _carrier_and_hub_xml(prop: Propeller, blades: str, dt: float, arm: float, elastic: BladeElastic | None,
                         locked_hub: tuple[float, ...] | None) -> list[str]:
    """The MJCF from its head to the hub body's own elements: the options, the carrier on its six
    armature-loaded joints, the hub on its spin joint with the sensors' site."""
    hub = prop.hub
    lines = [
        f'<mujoco model={quoteattr(f"{prop.name}-{prop.variant}-{blades}")}>\n',
        '  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>\n',
        # implicitfast integrates the elastic hinges' damping implicitly (what makes β·k damping stable)
        f'  <option timestep="{dt:.17g}" gravity="0 0 0" '
        f'integrator="{"implicitfast" if elastic is not None else "Euler"}"{_solver_tolerance(prop, locked_hub)}>\n',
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
        f'        <geom type="cylinder" fromto="-0.15 0 0 0.25 0 0" size="{prop.blade.root_radius_m * 0.9:.4g}" '
        'contype="0" conaffinity="0" rgba="0.6 0.6 0.65 1"/>\n',
    ]
    return lines


def _blade_xml(prop: Propeller, k: int, collective_rad: float, chain: _BladeChain,
               locked_hub: tuple[float, ...] | None) -> list[str]:
    """The bodies of blade ``k``, nested in the hub body: a flapping hub's hinge body, then the
    blade's segments root to tip, each with its hinges (elastic blades)."""
    indent = "        "
    if prop.hub.flapping:
        lines, first = _flap_hinge_xml(prop, k, collective_rad, chain, locked_hub, indent)
        indent += "  "
    else:
        frame = blade_frame(prop, k, collective_rad)
        root = blade_root(prop, k) + frame @ chain.roots[0]
        lines, first = [], f'pos="{_fmt(root)}" xyaxes="{_fmt(frame[:, 0])} {_fmt(frame[:, 1])}"'
    edges, roots, elastic = chain.edges, chain.roots, chain.elastic
    mid_chord = float(prop.blade.chord_m(0.5 * (prop.blade.root_radius_m + prop.radius_m)))
    for i in range(chain.n_segments):
        step = np.array([edges[i] - edges[i - 1], 0.0, 0.0]) + roots[i] - roots[i - 1] if i else None
        where = first if i == 0 else f'pos="{_fmt(step)}"'
        lines.append(f'{indent}<body name="{chain.body_name(k, i)}" {where}>\n')
        lines.append(_inertial_xml(chain.inertias[i], indent + "  "))
        if elastic is not None:
            for kind, axis in hinge_axes(prop, float(edges[i])).items():
                stiffness = chain.springs[kind][i]
                lines.append(f'{indent}  <joint name="blade{k}_{kind}{i}" type="hinge" axis="{axis}" '
                             f'stiffness="{stiffness:.17g}" damping="{elastic.damping_time_s * stiffness:.17g}"/>\n')
        length = edges[i + 1] - edges[i]
        lines.append(f'{indent}  <geom type="box" pos="{0.5 * length:.6g} 0 0" size="{0.5 * length:.6g} '
                     f'{0.5 * mid_chord:.6g} 0.01" contype="0" conaffinity="0" rgba="0.55 0.35 0.2 1"/>\n')
        indent += "  "
    for i in range(chain.n_segments + (1 if prop.hub.flapping else 0)):
        indent = indent[:-2]
        lines.append(f"{indent}</body>\n")
    return lines


def _flap_hinge_xml(prop: Propeller, k: int, collective_rad: float, chain: _BladeChain,
                    locked_hub: tuple[float, ...] | None, indent: str) -> tuple[list[str], str]:
    """The opening of blade ``k``'s hinge body on a flapping hub (its flap joint unless the hub is
    locked, then at its locked angle), and where the blade's first body lies in it."""
    r_root = prop.blade.root_radius_m
    shank = coned_frame(prop, k)
    if locked_hub is not None:
        shank = shank @ axis_rotation(flap_axis(prop), locked_hub[k])
    hinge = hinge_radius(prop) * azimuth_frame(prop, k)[:, 0]
    lines = [f'{indent}<body name="blade{k}_hinge" pos="{_fmt(hinge)}" '
             f'xyaxes="{_fmt(shank[:, 0])} {_fmt(shank[:, 1])}">\n',
             # a gram at the hinge, nothing against the blade's flap inertia of ~1 kg m²
             f'{indent}  <inertial pos="0 0 0" mass="{JOINT_BODY_MASS_KG:g}" diaginertia="1e-6 1e-6 1e-6"/>\n']
    if locked_hub is None:
        lines.append(f'{indent}  <joint name="blade{k}_flap" type="hinge" axis="{_fmt(flap_axis(prop))}" '
                     f'{_flap_joint_attributes(prop, chain.elastic)}/>\n')
    lines.append(f'{indent}  <geom type="capsule" fromto="0 0 0 {r_root - hinge_radius(prop):.6g} 0 0" '
                 'size="0.02" contype="0" conaffinity="0" rgba="0.4 0.4 0.45 1"/>\n')
    pitch = _rot_x(prop.spin_sign * collective_rad)
    start = np.array([r_root - hinge_radius(prop), 0.0, 0.0]) + pitch @ chain.roots[0]
    return lines, f'pos="{_fmt(start)}" xyaxes="{_fmt(pitch[:, 0])} {_fmt(pitch[:, 1])}"'


def _section_table(prop: Propeller, collective_rad: float,
                   chain: _BladeChain) -> tuple[tuple[str, ...], np.ndarray, np.ndarray, np.ndarray]:
    """The aerodynamic sections of every blade in blade and strip order: the body each rides on,
    its row of the kernel's table (position and chord and normal vectors in that body's frame, the
    polar), its radius [m] and its blade."""
    strips = blade_strips(prop)
    e_c, e_n = section_vectors(prop.spin_sign, strips["twist"])
    aero_offset = sweep_offset(prop, strips["r"])  # the sections' aerodynamic points, off the pitch axis
    edges, roots, n_seg = chain.edges, chain.roots, chain.n_segments
    # rigid blades of a rigid hub are welded to it: their sections ride on the hub body, in the hub
    # frame, so that the kernel sums one long run of sections
    on_hub = chain.elastic is None and not prop.hub.flapping
    rows, bodies, radii, blade_index = [], [], [], []
    for k in range(prop.n_blades):
        frame = blade_frame(prop, k, collective_rad)
        root = blade_root(prop, k)
        for i in range(n_seg):
            for j in np.flatnonzero((strips["r"] >= edges[i]) & (strips["r"] < edges[i + 1] + 1e-12 * (i == n_seg - 1))):
                local = np.array([strips["r"][j] - edges[i], 0.0, 0.0]) - aero_offset[j] - roots[i]
                polar = (strips["chord"][j], strips["width"][j], strips["CL0"][j], strips["CLa"][j],
                         strips["CMa"][j], strips["CD0"][j])
                if on_hub:
                    rows.append(aero.section_row(root + frame @ (roots[0] + local), frame @ e_c[j], frame @ e_n[j], *polar))
                    bodies.append("hub")
                else:
                    rows.append(aero.section_row(local, e_c[j], e_n[j], *polar))
                    bodies.append(chain.body_name(k, i))
                radii.append(strips["r"][j])
                blade_index.append(k)
    return tuple(bodies), np.array(rows), np.array(radii), np.array(blade_index)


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

    @property
    def radius_m(self) -> float:
        """The propeller's radius [m]."""
        return self.description.rotor_radius_m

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


# An explicitly integrated spring of natural frequency ω is stable for ω Δt < 2; beyond this share of
# it a flap spring is refused before the run (the divergence would take a few steps to show).
FLAP_SPRING_STEP_LIMIT = 1.8


def _check_flap_springs(model: mujoco.MjModel, hinges: list[int]) -> None:
    """Refuse flap springs too stiff for the explicit time step: ω = √(K/I) of each flap hinge with
    I its joint-space inertia (the whole flapping blade)."""
    flaps = [j for j in hinges if joint_kind(model.joint(j).name) == "flap" and model.jnt_stiffness[j] > 0.0]
    if not flaps:
        return
    data = mujoco.MjData(model)
    with mujoco_warnings():
        mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    dt = model.opt.timestep
    for j in flaps:
        dof = model.jnt_dofadr[j]
        omega = math.sqrt(model.jnt_stiffness[j] / full[dof, dof])
        if omega * dt > FLAP_SPRING_STEP_LIMIT:
            raise InputError(f"the flap spring makes the flap hinge ring at {omega:.4g} rad/s, too stiff for the "
                             f"{dt:g} s time step (ω Δt = {omega * dt:.3g} > {FLAP_SPRING_STEP_LIMIT:g}): lower "
                             "hub flap_spring_N_m_per_rad or the time step, or use a rigid hub")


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
    hinges = rotor_joints(model)
    _check_flap_springs(model, hinges)
    kinds = tuple(joint_kind(model.joint(j).name) for j in hinges)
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
        blade_of=np.array([joint_blade(model.joint(j).name) for j in hinges], dtype=np.int64))


def rotor_joints(model: mujoco.MjModel) -> list[int]:
    """The rotor's own joints, in model order: flap hinges and elastic blade hinges (everything
    but the carrier, the pylon mount and the spin)."""
    return [j for j in range(model.njnt) if model.joint(j).name.startswith("blade")]


def joint_kind(name: str) -> str:
    """``oop``, ``ip``, ``tor`` (elastic hinges) or ``flap`` (articulated and gimballed hubs)."""
    return name.split("_", 1)[1].rstrip("0123456789")


def joint_blade(name: str) -> int:
    """The blade a rotor joint belongs to."""
    return int(name[5:].split("_")[0])


def build_model(prop: Propeller, collective_rad: float, blades: str = "rigid",
                settings: IdentificationSettings | None = None,
                locked_hub: tuple[float, ...] | None = None) -> CompiledModel:
    """Describe and compile the propeller model at a collective pitch [rad] (``describe_model``)."""
    return compile_model(describe_model(prop, collective_rad, blades, settings, locked_hub))
