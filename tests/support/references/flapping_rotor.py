"""Low-order whirl-flutter model of a propeller with flap hinges on the simplified pylon, written
from rotor-dynamics textbook equations and the propeller data alone (nothing of the library's
model, identification or analysis), for the tests.

Frames and signs (docs/conventions.md#frames-signs-and-units): nacelle axes x forward, y right, z down; pylon pitch θ about y (nose
up), yaw ψ about z (nose right), both about a pivot a behind the rotor plane, so that the hub
centre moves by (0, aψ, −aθ).  The rotor spins at σΩ e_x (σ = −1: clockwise seen from the front);
blade k points along e_r = (0, cos χ_k, sin χ_k) with χ_k = σΩt + 2πk/N, e_χ = e_x × e_r, and moves
along e_t = σ e_χ.  Blade k flaps by β_k (tip forward, +x) about a hinge at radius e along −e_χ;
its mass points sit on the quarter-chord axis at span s = r − e from the hinge.

Derivation (`analytic_matrices`).  To second order in θ, ψ, β the blade's kinetic energy holds,
beyond the locked rotor's, ½ I_β β̇² − ½ Ω² J β² − J (β̇ w·e_χ + σΩ β w·e_r) with w = (0, θ̇, ψ̇),
I_β = ∫ s² dm, S_β = ∫ s dm and J = ∫ r s dm = I_β + e S_β.  Lagrange's equations give per blade

    I_β β̈ + C_β β̇ + (K_β + J Ω²) β + 2σΩ J w·e_r − J ẇ·e_χ = M_β,aero,

so ω_β² = Ω² (1 + e S_β/I_β) + K_β/I_β (docs/hubs.md#flap-frequency-and-damping at β0 = 0), and the terms J (β̈ + Ω² β)(sin χ,
−cos χ) in the pylon's pitch and yaw equations.  The locked rotor adds its inertia about the pivot
(already in the pylon's I_θ = I_ψ, docs/theory.md#the-simplified-pylon-model) and the gyroscopic moments M_θ = −σ I_x Ω ψ̇,
M_ψ = σ I_x Ω θ̇.  The multiblade transformation β_k = β_0 + β_1c cos χ_k + β_1s sin χ_k + …,
with the blade equations projected on Σ_k cos χ_k and Σ_k sin χ_k, leaves the cyclic pair coupled
to θ, ψ only, with constant coefficients (N ≥ 3).

Aerodynamics: quasi-steady strip theory linearized about the windmilling trim, at which every
section sits at zero angle of attack (no lift, no drag: CD0 = 0, no coning).  A section's lift
per unit span is ½ ρ U c CLα δW_n, U = √(V² + Ω² r²), δW_n the change of the air's velocity along
the section normal e_n = −sin ϑ e_t + cos ϑ e_x (ϑ = collective + twist) at the three-quarter-chord
point (docs/models.md#g5-the-reference-propeller); it acts along e_n at the quarter chord.  The three-quarter-chord point lies c/2
behind the quarter chord, so the section's rotation rate about its span — from the pylon's rates
and, on a flapped blade, the share σΩβ of the spin — adds to δW_n:

    δW_n = σV sin ϑ (θ cos χ + ψ sin χ) + σ (c/2 − a sin ϑ)(θ̇ cos χ + ψ̇ sin χ)
           + r cos ϑ (ψ̇ cos χ − θ̇ sin χ) − s cos ϑ β̇ + (c/2) Ω β.

Pitch-flap coupling δ3 (docs/hubs.md#hub-types): blade k's pitch about its quarter-chord axis is ϑ − k_δ β_k,
k_δ = tan δ3 (positive δ3: flap forward, pitch down).  At the zero-lift trim the flow meets the
section along −e_c at speed U, so the pitch change turns the normal against it by δW_n = −k_δ U β_k,
and its rate turns the three-quarter-chord point: δW_n = −k_δ (c/2) β̇_k.  The lift still acts at
the quarter chord, on the pitch axis, so the pitch moves no point where a load acts; with point
masses on that axis it adds no inertia.  Per blade, pylon held, the lift's flap moment is then a
spring and a damper,

    K_δ = Σ ½ ρ U c CLα s cos ϑ (k_δ U − (c/2) Ω) dr,    C_aero = Σ ½ ρ U c CLα s cos ϑ (s cos ϑ + k_δ c/2) dr

(``in_air_flap``), but the same lift also loads the hub: its axial part as a moment on the disc's
tilt relative to the shaft, its in-plane part as a force at the pivot arm a.

The same linear system follows without any derivation in `numerical_matrices`: the exact nonlinear
kinematics of all N blades on the tilting, translating hub, generalized forces by virtual work,
complex-step derivatives, then the multiblade transformation.

Simplifications against the pipeline: blades are point masses on the quarter-chord axis.  MuJoCo's
sections also spread their mass along and across the chord; that makes its I_β 0.05–0.2 % larger
and, through the centrifugal stiffness Ω²(I_x − I_r) of a body with rotational inertia, its ν_β
≈ 0.002 lower, which moves ω_stab by up to 1 % (3 % at δ3 = 15°, where ω_stab is that steep in
ν_β); with δ3 the sections' inertia about the span adds tan²δ3 times itself to the flap inertia,
and its centrifugal pitch stiffness tan²δ3 times that (ν_β 0.0002–0.0024 lower at δ3 = 15–45°,
ω_stab ≤ 0.3 %).  ``numerical_matrices`` can carry both (the ``thickness_gyration_ratio`` of
`from_propeller`).  The hub is an axisymmetric rigid body (only its polar inertia enters, in the
gyroscopic term).  The dynamic pressure uses the velocity in the section plane: the
three-quarter-chord point's radial velocity (c/2) Ω cos ϑ (≤ 4 % of U) is left out of U² (≤ 0.15 %
of it).  Small perturbations about the trim.  Not simplified: the air velocity at the
three-quarter chord (at the quarter chord instead, ω_stab moves by 3–19 % and ν_β = 1.1, ζ_β = 0
changes its whirl), the hub's translation from the pivot offset, the flapping velocity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

# a root is unstable above this Re λ/|λ| (the rounding of an undamped root must not read as flutter)
UNSTABLE_TOLERANCE = 1e-9


@dataclass(frozen=True)
class FlappingRotor:
    """A propeller on flap hinges at its operating point, in strips.

    Parameters
    ----------
    n_blades : int
    spin_sign : float
        σ: +1 for a spin vector along +x, −1 for a rotor turning clockwise seen from the front.
    rotor_speed_rad_s, airspeed_m_s, density_kg_m3 : float
        Ω [rad/s], V [m/s], ρ [kg/m³].
    radius_m, width_m : (n,) float
        Strip midpoints r_j [m] and widths [m].
    chord_m, pitch_rad, lift_slope_per_rad, mass_kg : (n,) float
        Chord c [m], section pitch ϑ = collective + twist [rad], CLα [1/rad] and strip mass [kg].
    hinge_radius_m : float or None
        e [m]; None: the blades are clamped (no flap DOFs).
    flap_spring_N_m_per_rad, flap_damping_N_m_s_per_rad : float
        K_β and C_β per blade.
    hub_polar_inertia_kg_m2 : float
        The hub's own polar inertia [kg m²].
    chord_gyration_m, thickness_gyration_m : (n,) float
        Radii of gyration of each strip's mass about its quarter chord along and across the chord
        [m]; only ``numerical_matrices`` uses them (zero: a point mass, as in ``analytic_matrices``).
    delta3_rad : float
        Pitch-flap coupling δ3 [rad]: blade k's pitch about its quarter-chord axis is
        ϑ − tan(δ3) β_k (positive δ3: flap forward, pitch down; docs/hubs.md#hub-types).
    """

    n_blades: int
    spin_sign: float
    rotor_speed_rad_s: float
    airspeed_m_s: float
    density_kg_m3: float
    radius_m: np.ndarray
    width_m: np.ndarray
    chord_m: np.ndarray
    pitch_rad: np.ndarray
    lift_slope_per_rad: np.ndarray
    mass_kg: np.ndarray
    hinge_radius_m: float | None
    flap_spring_N_m_per_rad: float
    flap_damping_N_m_s_per_rad: float
    hub_polar_inertia_kg_m2: float
    chord_gyration_m: np.ndarray | None = None
    thickness_gyration_m: np.ndarray | None = None
    delta3_rad: float = 0.0

    @property
    def flapping(self) -> bool:
        return self.hinge_radius_m is not None

    @property
    def span_m(self) -> np.ndarray:
        """Distance s = r − e of each strip from the hinge [m] (from the axis on a clamped blade)."""
        return self.radius_m - (self.hinge_radius_m or 0.0)

    @property
    def pitch_flap_ratio(self) -> float:
        """k = tan δ3: the blade's pitch change per unit flap, −k [rad/rad] (zero on clamped blades)."""
        return math.tan(self.delta3_rad) if self.flapping else 0.0

    @property
    def flap_inertia_kg_m2(self) -> float:
        """I_β = ∫ s² dm of one blade about its hinge [kg m²]."""
        return float(np.sum(self.mass_kg * self.span_m ** 2))

    @property
    def flap_first_moment_kg_m(self) -> float:
        """S_β = ∫ s dm of one blade about its hinge [kg m]."""
        return float(np.sum(self.mass_kg * self.span_m))

    @property
    def flap_coupling_kg_m2(self) -> float:
        """J = ∫ r s dm = I_β + e S_β [kg m²]: the centrifugal flap stiffness over Ω² and the
        blade's inertial coupling with the hub's rotation."""
        return float(np.sum(self.mass_kg * self.radius_m * self.span_m))

    @property
    def polar_inertia_kg_m2(self) -> float:
        """I_x of the locked rotor: the hub's and N blades' ∫ r² dm [kg m²]."""
        return self.hub_polar_inertia_kg_m2 + self.n_blades * float(np.sum(self.mass_kg * self.radius_m ** 2))

    @property
    def flap_frequency_rad_s(self) -> float:
        """Rotating flap frequency without air, ω_β = √((K_β + J Ω²)/I_β) [rad/s]."""
        return math.sqrt((self.flap_spring_N_m_per_rad + self.flap_coupling_kg_m2 * self.rotor_speed_rad_s ** 2)
                         / self.flap_inertia_kg_m2)

    def angle_of_attack_rad(self) -> np.ndarray:
        """Trim angle of attack ϑ − atan(V/(Ω r)) of each strip [rad]."""
        return self.pitch_rad - np.arctan2(self.airspeed_m_s, self.rotor_speed_rad_s * self.radius_m)


@dataclass(frozen=True)
class InAirFlap:
    """One blade's flap in air with the pylon held, in the rotating frame: I_β β̈ + (C_β + C_aero) β̇
    + (K_β + J Ω² + K_δ) β = 0.

    Attributes
    ----------
    aero_spring_N_m_per_rad, aero_damping_N_m_s_per_rad : float
        K_δ and C_aero of the lift [N m/rad, N m s/rad].
    frequency_rad_s : float
        ω_β,air = √((K_β + J Ω² + K_δ)/I_β) [rad/s].
    damping_ratio : float
        (C_β + C_aero)/(2 I_β ω_β,air) [-].
    rotor_speed_rad_s : float
        Ω [rad/s].
    """

    aero_spring_N_m_per_rad: float
    aero_damping_N_m_s_per_rad: float
    frequency_rad_s: float
    damping_ratio: float
    rotor_speed_rad_s: float

    @property
    def frequency_ratio(self) -> float:
        """ν_β,air = ω_β,air/Ω [-]."""
        return self.frequency_rad_s / self.rotor_speed_rad_s

    @property
    def fixed_frame_roots(self) -> np.ndarray:
        """The cyclic flap modes seen in the fixed frame, −ζω ± i(ω_d ± Ω) with ω_d = ω√(1 − ζ²),
        one of each conjugate pair: [regressing (at |ω_d − Ω|), progressing], (2,) complex [rad/s]."""
        w, z, Om = self.frequency_rad_s, self.damping_ratio, self.rotor_speed_rad_s
        wd = w * math.sqrt(1.0 - z * z)
        return np.array([complex(-z * w, abs(wd - Om)), complex(-z * w, wd + Om)])


def in_air_flap(rotor: FlappingRotor) -> InAirFlap:
    """The closed-form in-air flap of one blade with the pylon held (module docstring): the lift
    of the flap rate, of the spin's share σΩβ about the flapped span (at the three-quarter chord)
    and of the pitch −tan(δ3) β and its rate, as a moment about the hinge."""
    if not rotor.flapping:
        raise ValueError("clamped blades do not flap")
    Om, k, c = rotor.rotor_speed_rad_s, rotor.pitch_flap_ratio, rotor.chord_m
    s, cos = rotor.span_m, np.cos(rotor.pitch_rad)
    U = np.hypot(rotor.airspeed_m_s, Om * rotor.radius_m)
    A = 0.5 * rotor.density_kg_m3 * U * c * rotor.width_m * rotor.lift_slope_per_rad
    spring = float(np.sum(A * s * cos * (k * U - 0.5 * c * Om)))
    damper = float(np.sum(A * s * cos * (s * cos + 0.5 * k * c)))
    Ib = rotor.flap_inertia_kg_m2
    omega = math.sqrt((rotor.flap_spring_N_m_per_rad + rotor.flap_coupling_kg_m2 * Om ** 2 + spring) / Ib)
    zeta = (rotor.flap_damping_N_m_s_per_rad + damper) / (2.0 * Ib * omega)
    return InAirFlap(spring, damper, omega, zeta, Om)


def section_pitch_rad(prop, radius_m: np.ndarray, collective_rad: float) -> np.ndarray:
    """ϑ = collective + unpitched twist at radii [m], [rad]."""
    return collective_rad + prop.blade.twist(radius_m)


def strips(prop) -> tuple[np.ndarray, np.ndarray]:
    """Midpoints and widths [m] of the propeller's equal aerodynamic and mass strips."""
    edges = np.linspace(prop.blade.root_radius_m, prop.radius_m, prop.blade.n_sections + 1)
    return 0.5 * (edges[1:] + edges[:-1]), np.diff(edges)


def shaft_torque_Nm(prop, op, collective_rad: float) -> float:
    """Aerodynamic torque of the rotor about its spin axis in axial flow, positive driving the
    rotor [N m]: strip theory, no induced inflow, lift and drag from the polar."""
    r, dr = strips(prop)
    polar = prop.airfoil.coefficients(r, prop.radius_m)
    inflow = np.arctan2(op.airspeed_m_s, op.rotor_speed_rad_s * r)
    alpha = section_pitch_rad(prop, r, collective_rad) - inflow
    dyn = 0.5 * op.density_kg_m3 * (op.airspeed_m_s ** 2 + (op.rotor_speed_rad_s * r) ** 2) * prop.blade.chord_m(r) * dr
    lift = dyn * (polar["CL0"] + polar["CLa"] * alpha)
    drag = dyn * polar["CD0"]
    # the in-plane force along the motion: lift tilts back with the inflow angle, drag opposes
    return float(prop.n_blades * np.sum(r * (-lift * np.sin(inflow) - drag * np.cos(inflow))))


def windmill_collective_rad(prop, op) -> float:
    """The collective of zero shaft torque [rad] (windmilling), by bracketing between 0° and 80°."""
    return brentq(lambda c: shaft_torque_Nm(prop, op, c), 0.0, math.radians(80.0), xtol=1e-14, rtol=1e-14)


def from_propeller(prop, op=None, collective_rad: float | None = None,
                   thickness_gyration_ratio: float | None = None) -> FlappingRotor:
    """The rotor of a propeller input (articulated or rigid hub) at an operating point (default:
    its reference), trimmed to windmilling unless a collective [rad] is given.

    ``thickness_gyration_ratio`` (None: point masses) gives each strip the rotational inertia of
    its mass spread along the chord, radius of gyration k = the propeller's
    torsion_radius_of_gyration_over_chord times c, and across it by this fraction of k, for
    ``numerical_matrices``."""
    op = op or prop.reference
    if collective_rad is None:
        collective_rad = windmill_collective_rad(prop, op)
    r, dr = strips(prop)
    k_chord = prop.blade.torsion_radius_of_gyration_over_chord * prop.blade.chord_m(r)
    articulated = prop.hub.type == "articulated"
    if prop.hub.type not in ("rigid", "articulated"):
        raise ValueError(f"the low-order model knows rigid and articulated hubs, not {prop.hub.type!r}")
    if articulated and prop.hub.precone_rad != 0.0:
        raise ValueError("the low-order model has no precone")
    return FlappingRotor(
        n_blades=prop.n_blades, spin_sign=-1.0 if prop.rotation == "clockwise" else 1.0,
        rotor_speed_rad_s=op.rotor_speed_rad_s, airspeed_m_s=op.airspeed_m_s, density_kg_m3=op.density_kg_m3,
        radius_m=r, width_m=dr, chord_m=prop.blade.chord_m(r), pitch_rad=section_pitch_rad(prop, r, collective_rad),
        lift_slope_per_rad=prop.airfoil.coefficients(r, prop.radius_m)["CLa"] * np.ones_like(r),
        mass_kg=prop.blade.mass_per_length_kg_m(r) * dr,
        hinge_radius_m=float(prop.hub.hinge_radius_m) if articulated else None,
        flap_spring_N_m_per_rad=prop.hub.flap_spring_N_m_per_rad if articulated else 0.0,
        flap_damping_N_m_s_per_rad=prop.hub.flap_damping_N_m_s_per_rad if articulated else 0.0,
        hub_polar_inertia_kg_m2=prop.hub.polar_inertia_kg_m2,
        chord_gyration_m=None if thickness_gyration_ratio is None else k_chord,
        thickness_gyration_m=None if thickness_gyration_ratio is None else thickness_gyration_ratio * k_chord,
        delta3_rad=float(prop.hub.delta3_rad) if articulated else 0.0)


@dataclass(frozen=True)
class Pylon:
    """The simplified pylon (docs/theory.md#the-simplified-pylon-model): pivot a [m] behind the rotor plane, inertia I about it
    [kg m²] of nacelle and locked rotor, the same in pitch and yaw, and structural damping ratio."""

    pivot_distance_m: float = 1.0
    inertia_kg_m2: float = 200.0
    damping_ratio: float = 0.0

    def stiffness(self, f_hz: float) -> float:
        """K = I (2π f)² [N m/rad]."""
        return self.inertia_kg_m2 * (2.0 * math.pi * f_hz) ** 2


def analytic_matrices(rotor: FlappingRotor, pylon: Pylon, f_hz: float, velocity_point: str = "three_quarter"):
    """M, C, K of M q̈ + C q̇ + K q = 0 for q = [θ, ψ, β_1c, β_1s] (clamped blades: [θ, ψ]).

    The cyclic flap equations are the blade equations projected on Σ_k cos χ_k and Σ_k sin χ_k
    (N/2 times the multiblade equations), which keeps M and K's conservative part symmetric.

    Parameters
    ----------
    velocity_point : {"three_quarter", "quarter"}
        Where a section's air velocity is taken: the three-quarter chord of
        docs/models.md#g5-the-reference-propeller, or the classical
        quarter chord (for showing what the pitch-rate terms are worth).

    Returns
    -------
    M, C, K : (4, 4) or (2, 2) float
    """
    N, sig, Om = rotor.n_blades, rotor.spin_sign, rotor.rotor_speed_rad_s
    V, a = rotor.airspeed_m_s, pylon.pivot_distance_m
    r, s, th = rotor.radius_m, rotor.span_m, rotor.pitch_rad
    half_chord = {"three_quarter": 0.5, "quarter": 0.0}[velocity_point] * rotor.chord_m
    sin, cos = np.sin(th), np.cos(th)
    U = np.hypot(V, Om * r)
    A = 0.5 * rotor.density_kg_m3 * U * rotor.chord_m * rotor.width_m * rotor.lift_slope_per_rad
    zero = np.zeros_like(r)
    # δW_n = P_c cos χ + P_s sin χ; rows: dP/dq and dP/dq̇ on q = [θ, ψ, β_1c, β_1s]
    dPc_dq = np.stack([sig * V * sin, zero, half_chord * Om, -sig * Om * s * cos], -1)
    dPc_dv = np.stack([sig * (half_chord - a * sin), r * cos, -s * cos, zero], -1)
    dPs_dq = np.stack([zero, sig * V * sin, sig * Om * s * cos, half_chord * Om], -1)
    dPs_dv = np.stack([-r * cos, sig * (half_chord - a * sin), zero, -s * cos], -1)
    # pitch-flap coupling: the pitch −k β_k turns the section's normal against the trim flow
    # (δW_n = −k U β_k) and turns the three-quarter-chord point at −k β̇_k (δW_n = −k (c/2) β̇_k),
    # β̇_k = (β̇_1c + σΩ β_1s) cos χ + (β̇_1s − σΩ β_1c) sin χ
    k = rotor.pitch_flap_ratio
    dPc_dq[:, 2] -= k * U
    dPc_dq[:, 3] -= k * half_chord * sig * Om
    dPs_dq[:, 2] += k * half_chord * sig * Om
    dPs_dq[:, 3] -= k * U
    dPc_dv[:, 2] -= k * half_chord
    dPs_dv[:, 3] -= k * half_chord
    # generalized forces Σ_k (virtual displacement · lift) = N/2 Σ_j A (w_c P_c + w_s P_s)
    w_c = np.stack([sig * a * sin, -r * cos, s * cos, zero], -1)
    w_s = np.stack([r * cos, sig * a * sin, zero, s * cos], -1)
    Q_q = 0.5 * N * (np.einsum("j,ja,jb->ab", A, w_c, dPc_dq) + np.einsum("j,ja,jb->ab", A, w_s, dPs_dq))
    Q_v = 0.5 * N * (np.einsum("j,ja,jb->ab", A, w_c, dPc_dv) + np.einsum("j,ja,jb->ab", A, w_s, dPs_dv))

    Ip, Kp = pylon.inertia_kg_m2, pylon.stiffness(f_hz)
    cp = 2.0 * pylon.damping_ratio * math.sqrt(Kp * Ip)
    h = sig * rotor.polar_inertia_kg_m2 * Om
    if not rotor.flapping:
        M = Ip * np.eye(2)
        C = np.array([[cp, h], [-h, cp]]) - Q_v[:2, :2]
        K = Kp * np.eye(2) - Q_q[:2, :2]
        return M, C, K
    Ib, J = rotor.flap_inertia_kg_m2, rotor.flap_coupling_kg_m2
    Cb, k_cyc = rotor.flap_damping_N_m_s_per_rad, rotor.flap_spring_N_m_per_rad + (J - Ib) * Om ** 2
    n2 = 0.5 * N
    M = np.array([[Ip, 0.0, 0.0, n2 * J],
                  [0.0, Ip, -n2 * J, 0.0],
                  [0.0, -n2 * J, n2 * Ib, 0.0],
                  [n2 * J, 0.0, 0.0, n2 * Ib]])
    C = np.array([[cp, h, -N * J * sig * Om, 0.0],
                  [-h, cp, 0.0, -N * J * sig * Om],
                  [N * J * sig * Om, 0.0, n2 * Cb, N * Ib * sig * Om],
                  [0.0, N * J * sig * Om, -N * Ib * sig * Om, n2 * Cb]])
    K = np.array([[Kp, 0.0, 0.0, 0.0],
                  [0.0, Kp, 0.0, 0.0],
                  [0.0, 0.0, n2 * k_cyc, n2 * Cb * sig * Om],
                  [0.0, 0.0, -n2 * Cb * sig * Om, n2 * k_cyc]])
    return M, C - Q_v, K - Q_q


# ---------------------------------------------------------------------------------------------
# The slow reference: nonlinear kinematics of all blades, linearized numerically.

def _rotation(axis: int, angle):
    """Right-handed rotation matrix (3, 3) about a coordinate axis (0: x, 1: y, 2: z) by an angle
    [rad] that may be complex (complex-step derivatives)."""
    c, s = np.cos(angle), np.sin(angle)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    R = np.zeros((3, 3), dtype=np.result_type(angle, float))
    R[axis, axis] = 1.0
    R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
    return R


def _blade_points(rotor: FlappingRotor, pivot_distance_m: float, q, t: float):
    """Inertial positions of every strip's quarter-chord and three-quarter-chord point, the
    section's chord and normal directions, (N, n, 3) each, and of its mass points (N, n, n_m, 3),
    for pylon and flap angles q = [θ, ψ, β_0 … β_{N−1}] at time t [s]; a flapped blade then pitches
    by −tan(δ3) β about its span (a feathering bearing outboard of the hinge).  The inertial origin is
    the undeflected hub centre.  A strip's mass is one point at the quarter chord, or four (a quarter
    each) at ±√2 k along the chord and across it when it has radii of gyration k."""
    a, e, sig = pivot_distance_m, rotor.hinge_radius_m or 0.0, rotor.spin_sign
    nacelle = _rotation(1, q[0]) @ _rotation(2, q[1])
    s = rotor.span_m
    th = rotor.pitch_rad[:, None]
    # the blade's own frame before spin: span along y, the rotor axis x, e_χ = z
    e_t = np.array([0.0, 0.0, sig])
    e_x = np.array([1.0, 0.0, 0.0])
    chord = np.cos(th) * e_t + np.sin(th) * e_x
    normal = -np.sin(th) * e_t + np.cos(th) * e_x
    pivot = np.array([a, 0.0, 0.0])
    out = []
    for k in range(rotor.n_blades):
        beta = q[2 + k] if rotor.flapping else 0.0
        spin = _rotation(0, sig * rotor.rotor_speed_rad_s * t + 2.0 * math.pi * k / rotor.n_blades)
        flap = _rotation(2, -beta)  # about −e_χ: tip forward for β > 0
        # then the pitch −tan(δ3) β about the flapped span (pitch up is a turn about σ e_r)
        pitch = _rotation(1, -sig * rotor.pitch_flap_ratio * beta)
        body = nacelle @ spin @ flap @ pitch
        hinge = nacelle @ (pivot + spin @ np.array([0.0, e, 0.0])) - pivot
        quarter = hinge[None, :] + np.outer(s, [0.0, 1.0, 0.0]) @ body.T
        c_dir, n_dir = chord @ body.T, normal @ body.T
        three_quarter = quarter - 0.5 * rotor.chord_m[:, None] * c_dir
        if rotor.chord_gyration_m is None:
            mass_points = quarter[:, None, :]
        else:
            kc = math.sqrt(2.0) * rotor.chord_gyration_m[:, None]
            kt = math.sqrt(2.0) * rotor.thickness_gyration_m[:, None]
            mass_points = np.stack([quarter + kc * c_dir, quarter - kc * c_dir,
                                    quarter + kt * n_dir, quarter - kt * n_dir], axis=1)
        out.append((quarter, three_quarter, c_dir, n_dir, mass_points))
    return tuple(np.stack(x) for x in zip(*out))


def _generalized_forces(rotor: FlappingRotor, pivot_distance_m: float, q, v, acc, t: float,
                        time_step_s: float = 2e-6, angle_step_rad: float = 1e-6) -> np.ndarray:
    """Blade inertial and aerodynamic generalized forces and the flap springs and dampers, (N+2,),
    at coordinates q, rates v and accelerations acc (complex allowed) at time t [s].

    Velocities and accelerations of the points are central differences along the path
    q + v τ + acc τ²/2 at t + τ; virtual displacements ∂P/∂q_i central differences at fixed t.
    """
    def at(tau):
        return _blade_points(rotor, pivot_distance_m, q + v * tau + 0.5 * acc * tau ** 2, t + tau)

    h = time_step_s
    (_, p0_34, c0, n0, m0), (_, pp_34, _, _, mp), (_, pm_34, _, _, mm) = at(0.0), at(h), at(-h)
    acc_mass = (mp - 2.0 * m0 + mm) / h ** 2
    vel_34 = (pp_34 - pm_34) / (2.0 * h)
    W = np.array([-rotor.airspeed_m_s, 0.0, 0.0]) - vel_34
    Wc, Wn = np.sum(W * c0, -1), np.sum(W * n0, -1)
    U2 = Wc ** 2 + Wn ** 2
    alpha = np.arctan(Wn / -Wc)
    lift = 0.5 * rotor.density_kg_m3 * U2 * rotor.chord_m * rotor.width_m * rotor.lift_slope_per_rad * alpha
    lift_force = lift[..., None] * (Wn[..., None] * c0 - Wc[..., None] * n0) / np.sqrt(U2)[..., None]
    n_points = m0.shape[2]
    inertia_force = -(rotor.mass_kg / n_points)[:, None, None] * acc_mass  # d'Alembert
    n_q = 2 + rotor.n_blades
    Q = np.zeros(n_q, dtype=np.result_type(q, v, acc, float))
    for i in range(n_q):
        dq = np.zeros(n_q)
        dq[i] = angle_step_rad
        plus = _blade_points(rotor, pivot_distance_m, q + dq, t)
        minus = _blade_points(rotor, pivot_distance_m, q - dq, t)
        Q[i] = (np.sum((plus[0] - minus[0]) * lift_force)
                + np.sum((plus[4] - minus[4]) * inertia_force)) / (2.0 * angle_step_rad)
    if rotor.flapping:
        Q[2:] -= rotor.flap_spring_N_m_per_rad * q[2:] + rotor.flap_damping_N_m_s_per_rad * v[2:]
    return Q


def blade_linearization(rotor: FlappingRotor, pivot_distance_m: float, t: float = 0.0):
    """M, C, K (N+2, N+2) of the blades alone (inertia, air, flap springs and dampers) in the
    blade coordinates [θ, ψ, β_0 … β_{N−1}] at time t [s]: complex-step derivatives of minus the
    generalized forces by accelerations, rates and coordinates."""
    n_q = 2 + rotor.n_blades
    step = 1e-30
    mats = []
    for block in range(3):  # derivatives by q, v, acc
        out = np.zeros((n_q, n_q))
        for i in range(n_q):
            args = [np.zeros(n_q, complex) for _ in range(3)]
            args[block][i] = 1j * step
            out[:, i] = -_generalized_forces(rotor, pivot_distance_m, *args, t).imag / step
        mats.append(out)
    K, C, M = mats
    return M, C, K


def _multiblade(rotor: FlappingRotor, t: float, derivative: int) -> np.ndarray:
    """The multiblade transformation q = T(t) z, or its first or second time derivative, (N+2, N+2):
    z = [θ, ψ, β_0, β_1c, β_1s, β_2c, β_2s, …, (β_{N/2} for even N)]."""
    N, sig, Om = rotor.n_blades, rotor.spin_sign, rotor.rotor_speed_rad_s
    chi = sig * Om * t + 2.0 * math.pi * np.arange(N) / N
    T = np.zeros((N + 2, N + 2))
    if derivative == 0:
        T[0, 0] = T[1, 1] = 1.0
    columns = [(0, None)] + [(m, f) for m in range(1, (N - 1) // 2 + 1) for f in ("c", "s")]
    if N % 2 == 0:
        columns.append((N // 2, "c"))
    for j, (m, f) in enumerate(columns):
        if m == 0:
            T[2:, 2 + j] = 1.0 if derivative == 0 else 0.0
            continue
        rate = m * sig * Om
        phase = m * chi + (0.0 if f == "c" else -0.5 * math.pi) + 0.5 * math.pi * derivative
        T[2:, 2 + j] = rate ** derivative * np.cos(phase)
    return T


def numerical_matrices(rotor: FlappingRotor, pylon: Pylon, f_hz: float, t: float = 0.0):
    """M, C, K (N+2, N+2) in multiblade coordinates z = [θ, ψ, β_0, β_1c, β_1s, …] from the
    nonlinear kinematics of all blades at time t [s] (``blade_linearization``), by
    M_z = TᵀMT, C_z = Tᵀ(2MṪ + CT), K_z = Tᵀ(MT̈ + CṪ + KT).  The nacelle brings I minus the
    locked blades' share (I holds the locked rotor, docs/theory.md#the-simplified-pylon-model), the support springs and dampers, and
    the hub's gyroscopic moments.  Clamped blades: (2, 2)."""
    M, C, K = blade_linearization(rotor, pylon.pivot_distance_m, t)
    Ip, Kp = pylon.inertia_kg_m2, pylon.stiffness(f_hz)
    h_hub = rotor.spin_sign * rotor.hub_polar_inertia_kg_m2 * rotor.rotor_speed_rad_s
    cp = 2.0 * pylon.damping_ratio * math.sqrt(Kp * Ip)
    M[:2, :2] = Ip * np.eye(2)
    C[:2, :2] += np.array([[cp, h_hub], [-h_hub, cp]])
    K[:2, :2] += Kp * np.eye(2)
    if not rotor.flapping:
        return M[:2, :2], C[:2, :2], K[:2, :2]
    T, Td, Tdd = (_multiblade(rotor, t, d) for d in range(3))
    return T.T @ M @ T, T.T @ (2.0 * M @ Td + C @ T), T.T @ (M @ Tdd + C @ Td + K @ T)


def cyclic_block(matrices):
    """The [θ, ψ, β_1c, β_1s] block of multiblade matrices (M, C, K) (N+2, N+2)."""
    idx = np.ix_([0, 1, 3, 4], [0, 1, 3, 4])
    return tuple(x[idx] for x in matrices)


# ---------------------------------------------------------------------------------------------
# Eigenvalues and the stability vertex

def eigen(M: np.ndarray, C: np.ndarray, K: np.ndarray):
    """Roots λ (2n,) and displacement shapes (n, 2n) of M q̈ + C q̇ + K q = 0, from the first-order
    form ẋ = A x, x = (q, q̇)."""
    n = len(M)
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])
    lam, vec = np.linalg.eig(A)
    return lam, vec[:n]


def whirl_of(theta: complex, psi: complex, spin_sign: float) -> str | None:
    """'forward' if the hub's axis circles (y = aψ, z = −aθ, time factor e^{iωt}, ω > 0) in the
    rotor's sense, 'backward' against it, None if it does not circle."""
    sense = np.sign(np.imag(psi * np.conj(-theta)))
    if sense == 0:
        return None
    return "forward" if sense == spin_sign else "backward"


@dataclass(frozen=True)
class Vertex:
    """ω_stab [rad/s], the whirl of the critical root there ('forward', 'backward' or None for a
    static root) and its frequency [Hz]."""

    omega_stab_rad_s: float
    critical_whirl: str | None
    critical_frequency_hz: float

    @property
    def f_stab_hz(self) -> float:
        return self.omega_stab_rad_s / (2.0 * math.pi)


def _unstable(matrices) -> bool:
    lam, _ = eigen(*matrices)
    return bool(np.any(lam.real > UNSTABLE_TOLERANCE * np.abs(lam)))


def omega_stab(rotor: FlappingRotor, pylon: Pylon, f_min_hz: float = 0.5, f_max_hz: float = 20.0,
               n_scan: int = 400, rel_tol: float = 1e-4, matrices=None) -> Vertex:
    """The largest support frequency f on the diagonal f_pitch = f_yaw with a root in the right
    half plane, by a scan and bisection to ``rel_tol``, and the critical root's whirl there.

    ``matrices(f_hz) -> (M, C, K)``: the system at a support frequency (default:
    ``analytic_matrices``)."""
    if matrices is None:
        def matrices(f_hz):
            return analytic_matrices(rotor, pylon, f_hz)
    f = np.linspace(f_min_hz, f_max_hz, n_scan)
    unstable = np.array([_unstable(matrices(x)) for x in f])
    if not np.any(unstable):
        return Vertex(math.nan, None, math.nan)
    top = int(np.flatnonzero(unstable)[-1])
    if top == n_scan - 1:
        raise ValueError(f"still unstable at {f_max_hz} Hz")
    lo, hi = f[top], f[top + 1]
    while hi - lo > 0.5 * rel_tol * lo:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _unstable(matrices(mid)) else (lo, mid)
    lam, shapes = eigen(*matrices(lo))
    upper = lam.imag >= 0.0  # one of each conjugate pair: the time factor e^{iωt} with ω ≥ 0
    lam, shapes = lam[upper], shapes[:, upper]
    k = int(np.argmax(lam.real / np.abs(lam)))
    whirl = whirl_of(shapes[0, k], shapes[1, k], rotor.spin_sign) if lam[k].imag > 1e-9 * abs(lam[k]) else None
    return Vertex(2.0 * math.pi * lo, whirl, lam[k].imag / (2.0 * math.pi))


def support_sweep(matrices_at_rest, pylon: Pylon):
    """``matrices(f_hz)`` for ``omega_stab`` from matrices without support springs (f = 0): the
    springs K = I (2πf)² and their dampers added to the θ and ψ rows."""
    M, C0, K0 = matrices_at_rest

    def matrices(f_hz):
        Kp = pylon.stiffness(f_hz)
        C, K = C0.copy(), K0.copy()
        C[[0, 1], [0, 1]] += 2.0 * pylon.damping_ratio * math.sqrt(Kp * pylon.inertia_kg_m2)
        K[[0, 1], [0, 1]] += Kp
        return M, C, K
    return matrices
