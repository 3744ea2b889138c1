"""The articulated G5 on the simplified pylon against an independent low-order model
(``support.flapping_rotor``): rigid flapping blades in multiblade coordinates, quasi-steady strip
theory linearized about the windmilling trim.  First the model itself against closed forms and
against its own slow reference (the nonlinear kinematics of all blades, linearized numerically);
then ω_stab and the critical whirl of the pipeline (MuJoCo identification, p-k on the pylon) against
the model's eigenvalues for ν_β ∈ {1.0, 1.1, 1.3} × ζ_β ∈ {0, 0.1}, the rigid-hub G5, and pitch-flap
coupling δ3 ∈ {15°, 30°, −15°} at ν_β = 1.1."""

import math
from dataclasses import dataclass, replace

import numpy as np
import pytest

from tmflutter.analysis.pylon import find_f_stab
from tmflutter.identify import identify
from tmflutter.inputs.case import Case
from tmflutter.inputs.propeller import load_propeller
from tmflutter.inputs.pylon import MapSettings, PylonModel
from tmflutter.model.flap import flap_modes, flap_properties
from tmflutter.model.mjmodel import build_model

from support.references import flapping_rotor as fr

HINGE_RADIUS_M = 0.12
# MuJoCo's section inertia across the chord, as a fraction of the one along it (the pipeline's
# documented choice in model/mjmodel.py); only the section-inertia variant of the model uses it.
THICKNESS_GYRATION_RATIO = 0.1


@dataclass(frozen=True)
class FlapCase:
    """ν_β [-], ζ_β [-] and δ3 [deg] of an articulated G5: ν_β = 1 on hinges at the centre without a
    spring, otherwise on hinges at e = 0.12 m with the spring for ν_β (without air, whatever δ3)."""

    frequency_ratio: float
    damping_ratio: float
    delta3_deg: float = 0.0

    @property
    def hinge_radius_m(self) -> float:
        return 0.0 if self.frequency_ratio == 1.0 else HINGE_RADIUS_M

    def __str__(self):
        name = f"nu{self.frequency_ratio:g}-zeta{self.damping_ratio:g}"
        return name if self.delta3_deg == 0.0 else f"{name}-delta3_{self.delta3_deg:g}"


CASES = [FlapCase(nu, zeta) for nu in (1.0, 1.1, 1.3) for zeta in (0.0, 0.1)]
DELTA3_CASES = [FlapCase(1.1, 0.0, d3) for d3 in (15.0, 30.0, -15.0)]
# δ3 lifts ω_stab above the shipped map's 20 Hz: the δ3 vertices are searched up to 40 Hz, both
# maps at the shipped map's spacing
DELTA3_MAP = MapSettings(f_max_hz=40.0, n_points=396)


def articulated(case: FlapCase):
    """The articulated G5 with the hinge, spring K_β = I_β (ν²Ω² − Ω²(1 + e S_β/I_β)), damper
    C_β = 2 ζ I_β ω_β and δ3 of the case, I_β and S_β from the blade's mass distribution (strip
    midpoints), and its identification settings."""
    prop, settings = load_propeller("g5_articulated")
    Omega = prop.reference.rotor_speed_rad_s
    bare = replace(prop, hub=replace(prop.hub, hinge_radius_m=case.hinge_radius_m, flap_spring_N_m_per_rad=0.0,
                                     flap_damping_N_m_s_per_rad=0.0))
    blade = fr.from_propeller(bare)
    I, S, e = blade.flap_inertia_kg_m2, blade.flap_first_moment_kg_m, case.hinge_radius_m
    nu = case.frequency_ratio
    spring = 0.0 if nu == 1.0 else I * Omega ** 2 * (nu ** 2 - 1.0 - e * S / I)
    damper = 2.0 * case.damping_ratio * I * nu * Omega
    hub = replace(bare.hub, flap_spring_N_m_per_rad=spring, flap_damping_N_m_s_per_rad=damper,
                  delta3_rad=math.radians(case.delta3_deg))
    return replace(bare, hub=hub), settings


def low_order_pylon() -> fr.Pylon:
    """The model's pylon from the shipped pylon file (docs/theory.md#the-simplified-pylon-model)."""
    model = PylonModel.from_toml(None)
    assert model.pitch_inertia_kg_m2 == model.yaw_inertia_kg_m2
    return fr.Pylon(model.pivot_distance_m, model.pitch_inertia_kg_m2, model.damping_ratio)


@pytest.fixture(scope="module")
def pipeline():
    """``vertex(prop, settings, grid=None)``: the pipeline's ω_stab vertex of a propeller,
    quasi-steady rigid blades at the reference point, identified once per module, on the shipped
    pylon (its map or ``grid``)."""
    done = {}

    def vertex(prop, settings, grid=None):
        key = (prop, settings, grid)
        if key not in done:
            tm = identify(Case(prop, prop.reference, "rigid", "quasi-steady", settings))
            pylon = PylonModel.from_toml(None)
            done[key] = find_f_stab(tm, pylon if grid is None else replace(pylon, grid=grid), 0)
        return done[key]
    return vertex


# ---------------------------------------------------------------------------------------------
# The model against closed forms

def test_windmilling_trim_is_30_degrees_at_zero_angle_of_attack():
    """docs/models.md#g5-the-reference-propeller: the twist puts every section at zero angle of attack with +30° collective; the
    model's own zero-torque trim finds it, so lift, thrust and coning vanish at the trim."""
    prop, _ = load_propeller("g5_articulated")
    collective = fr.windmill_collective_rad(prop, prop.reference)
    assert math.degrees(collective) == pytest.approx(30.0, abs=1e-9)
    rotor = fr.from_propeller(prop)
    assert np.max(np.abs(rotor.angle_of_attack_rad())) < 1e-12


@pytest.mark.parametrize("collective_deg", [0.0, 30.0])
@pytest.mark.parametrize("e", [0.0, HINGE_RADIUS_M])
def test_flap_mass_properties(e, collective_deg):
    """I_β and S_β of the strip midpoints against the exact integrals of the linear mass
    distribution (midpoint error of a cubic: ≈ 1e-4 relative, a regression bound), and MuJoCo's
    (``flap_properties``) against the exact integrals plus each section's own inertia about the
    flap axis, ∫ m (k_c² sin²ϑ + k_t² cos²ϑ) dr (k_c = 0.25 c along the chord, k_t = 0.1 k_c across
    it): MuJoCo's I_β exceeds the point masses' by 0.04–0.05 % at zero collective and by 0.16 %
    (e = 0) to 0.22 % (e = 0.12 m) at the trimmed 30°."""
    from scipy.integrate import quad

    prop, settings = load_propeller("g5_articulated")
    prop = replace(prop, hub=replace(prop.hub, hinge_radius_m=e))
    rotor = fr.from_propeller(prop)
    blade = prop.blade
    r0, R = blade.root_radius_m, prop.radius_m
    exact_I = quad(lambda r: blade.mass_per_length_kg_m(r) * (r - e) ** 2, r0, R, epsabs=0.0, epsrel=1e-13)[0]
    exact_S = quad(lambda r: blade.mass_per_length_kg_m(r) * (r - e), r0, R, epsabs=0.0, epsrel=1e-13)[0]
    assert rotor.flap_inertia_kg_m2 == pytest.approx(exact_I, rel=2e-4)
    assert rotor.flap_first_moment_kg_m == pytest.approx(exact_S, rel=4e-4)

    def section(r):
        k = blade.torsion_radius_of_gyration_over_chord * blade.chord_m(r)
        pitch = math.radians(collective_deg) + blade.twist(r)
        return blade.mass_per_length_kg_m(r) * k ** 2 * (math.sin(pitch) ** 2
                                                         + THICKNESS_GYRATION_RATIO ** 2 * math.cos(pitch) ** 2)

    mujoco = flap_properties(prop, settings, math.radians(collective_deg))
    assert mujoco.first_moment_kg_m == pytest.approx(exact_S, rel=1e-9)
    assert mujoco.inertia_kg_m2 == pytest.approx(exact_I + quad(section, r0, R)[0], rel=1e-5)
    assert 3e-4 < mujoco.inertia_kg_m2 / rotor.flap_inertia_kg_m2 - 1.0 < 2.5e-3


@pytest.mark.parametrize("case", CASES, ids=str)
def test_flap_frequencies_without_air(case):
    """No air, pylon held: the nonlinear kinematics' rotating flap frequency is the formula's of
    docs/hubs.md#flap-frequency-and-damping
    ω_β² = Ω²(1 + e S_β/I_β) + K_β/I_β, and the fixed-frame cyclic roots sit at
    −ζω_β ± i(ω_d ± Ω), ω_d = ω_β √(1 − ζ²) (at (ν_β ± 1)Ω without a damper)."""
    prop, _ = articulated(case)
    rotor = replace(fr.from_propeller(prop), density_kg_m3=0.0)
    Omega, I, S = rotor.rotor_speed_rad_s, rotor.flap_inertia_kg_m2, rotor.flap_first_moment_kg_m
    omega_beta2 = Omega ** 2 * (1.0 + case.hinge_radius_m * S / I) + rotor.flap_spring_N_m_per_rad / I
    assert omega_beta2 == pytest.approx((case.frequency_ratio * Omega) ** 2, rel=1e-12)
    M, C, K = fr.blade_linearization(rotor, 1.0)
    assert K[2, 2] / M[2, 2] == pytest.approx(omega_beta2, rel=1e-7)
    assert C[2, 2] / M[2, 2] == pytest.approx(2.0 * case.damping_ratio * math.sqrt(omega_beta2), rel=1e-7, abs=1e-9)
    wb, zeta = math.sqrt(omega_beta2), case.damping_ratio
    wd = wb * math.sqrt(1.0 - zeta ** 2)
    expected = sorted(2 * [abs(wd - Omega), wd + Omega])  # each root with its conjugate
    for M, C, K in (fr.analytic_matrices(rotor, fr.Pylon(), 0.0),
                    fr.cyclic_block(fr.numerical_matrices(rotor, fr.Pylon(), 0.0))):
        lam, _ = fr.eigen(M[2:, 2:], C[2:, 2:], K[2:, 2:])
        assert sorted(np.abs(lam.imag)) == pytest.approx(expected, rel=1e-6, abs=1e-6 * Omega)
        assert lam.real == pytest.approx([-zeta * wb] * 4, abs=1e-6 * Omega)


@pytest.mark.parametrize("f_hz", [2.0, 7.0, 15.0])
@pytest.mark.parametrize("hub", ["clamped", "stiff flap spring"])
def test_locked_flap_gives_the_gyroscopic_pylon(hub, f_hz):
    """No air, blades clamped (exact) or on a 1e10 N m/rad flap spring (the limit): the whirl
    frequencies of the 2-DOF gyroscopic pylon, ω = (±I_xΩ + √((I_xΩ)² + 4IK))/(2I), the higher one
    forward (in the rotor's sense), the lower backward."""
    prop, _ = load_propeller("g5" if hub == "clamped" else "g5_articulated")
    if hub != "clamped":
        prop = replace(prop, hub=replace(prop.hub, flap_spring_N_m_per_rad=1e10))
    rotor = replace(fr.from_propeller(prop), density_kg_m3=0.0)
    pylon = low_order_pylon()
    I, K = pylon.inertia_kg_m2, pylon.stiffness(f_hz)
    h = rotor.polar_inertia_kg_m2 * rotor.rotor_speed_rad_s
    expected = [(-h + math.sqrt(h * h + 4 * I * K)) / (2 * I), (h + math.sqrt(h * h + 4 * I * K)) / (2 * I)]
    lam, shapes = fr.eigen(*fr.analytic_matrices(rotor, pylon, f_hz))
    pylon_roots = np.flatnonzero((lam.imag > 0.0) & (lam.imag < 1e3))
    order = pylon_roots[np.argsort(lam[pylon_roots].imag)]
    rel = 1e-12 if hub == "clamped" else 1e-5
    assert lam[order].imag == pytest.approx(expected, rel=rel)
    assert np.max(np.abs(lam[order].real)) < 1e-9 * expected[0]
    assert [fr.whirl_of(shapes[0, k], shapes[1, k], rotor.spin_sign) for k in order] == ["backward", "forward"]


def test_nonlinear_kinematics_give_the_rigid_rotor_inertia_and_gyroscopic_moments():
    """The blades' share of the slow reference, no air, clamped: pitch and yaw inertia about the
    pivot N Σ m (a² + r²/2) (parallel axes), gyroscopic moments M_θ = −σ I_x Ω ψ̇, M_ψ = σ I_x Ω θ̇
    with I_x = N Σ m r², and no stiffness."""
    prop, _ = load_propeller("g5")
    rotor = replace(fr.from_propeller(prop), density_kg_m3=0.0)
    a = 1.0
    M, C, K = fr.blade_linearization(rotor, a, t=0.0021)
    N, m, r = rotor.n_blades, rotor.mass_kg, rotor.radius_m
    Ix_blades = N * np.sum(m * r ** 2)
    assert M[:2, :2] == pytest.approx(N * np.sum(m * (a ** 2 + 0.5 * r ** 2)) * np.eye(2), rel=1e-7, abs=1e-6)
    h = rotor.spin_sign * Ix_blades * rotor.rotor_speed_rad_s
    assert C[:2, :2] == pytest.approx(np.array([[0.0, h], [-h, 0.0]]), rel=1e-7, abs=1e-6 * abs(h))
    assert np.max(np.abs(K[:2, :2])) < 1e-5 * abs(h) * rotor.rotor_speed_rad_s


@pytest.mark.parametrize("t", [0.0, 0.0123])
@pytest.mark.parametrize("case", CASES + DELTA3_CASES + [FlapCase(1.3, 0.1, -30.0)], ids=str)
def test_analytic_matrices_equal_the_nonlinear_kinematics(case, t):
    """The closed-form 4-DOF matrices equal those of the nonlinear kinematics of all five blades,
    linearized numerically and transformed to multiblade coordinates at any time t (constant
    coefficients for N ≥ 3); the cyclic pair and the pylon do not couple to β_0, β_2c, β_2s.  With
    δ3 the slow reference turns each flapped blade's sections by −tan(δ3) β about the span."""
    prop, _ = articulated(case)
    rotor = fr.from_propeller(prop)
    pylon = low_order_pylon()
    full = fr.numerical_matrices(rotor, pylon, 5.0, t)
    for analytic, numerical, whole in zip(fr.analytic_matrices(rotor, pylon, 5.0), fr.cyclic_block(full), full):
        scale = np.max(np.abs(analytic))
        assert np.max(np.abs(analytic - numerical)) < 1e-6 * scale
        cyclic, others = [0, 1, 3, 4], [2, 5, 6]
        assert np.max(np.abs(whole[np.ix_(cyclic, others)])) < 1e-6 * scale
        assert np.max(np.abs(whole[np.ix_(others, cyclic)])) < 1e-6 * scale


def test_clamped_aerodynamics_equal_the_independent_strip_theory():
    """With the pivot at the hub (a = 0) and the blades clamped, the model's aerodynamic stiffness
    and damping on [θ, ψ] are the hub moments of ``independent_strip_theory`` (nonlinear strip theory
    on a tilted, turning hub, differentiated numerically): My and Mz per θ, ψ, q, r."""
    from support.references import independent_strip_theory

    prop, _ = load_propeller("g5")
    op = prop.reference
    rotor = fr.from_propeller(prop)
    pylon = fr.Pylon(pivot_distance_m=0.0)
    M, C, K = fr.analytic_matrices(rotor, pylon, 0.0)
    air_C = -(C - fr.analytic_matrices(replace(rotor, density_kg_m3=0.0), pylon, 0.0)[1])
    air_K = -K
    step = 1e-6
    for col, (angle, rate) in enumerate((("theta", "q"), ("psi", "r"))):
        for matrix, name in ((air_K, angle), (air_C, rate)):
            plus = independent_strip_theory.hub_loads(prop, op, math.radians(30.0), **{name: step})
            minus = independent_strip_theory.hub_loads(prop, op, math.radians(30.0), **{name: -step})
            derivative = (plus - minus)[[4, 5]] / (2 * step)
            assert matrix[:, col] == pytest.approx(derivative, rel=1e-6, abs=1e-6 * np.max(np.abs(derivative)))


@pytest.mark.parametrize("e, spring", [(0.0, 0.0), (HINGE_RADIUS_M, 3749.75)])
def test_section_inertia_explains_mujoco_flap_frequency(e, spring):
    """MuJoCo's blades carry each section's mass spread along its chord (k = 0.25 c) and across it;
    that lowers the rotating flap frequency below the formula of docs/hubs.md#flap-frequency-and-damping (the centrifugal stiffness of a
    body is Ω²(I_x − I_r), its flap inertia I_t): ν_β = 0.99827 instead of 1 on hinges at the centre.
    The slow reference with the same section inertia gives MuJoCo's ν_β (``flap_modes``)."""
    prop, settings = load_propeller("g5_articulated")
    prop = replace(prop, hub=replace(prop.hub, hinge_radius_m=e, flap_spring_N_m_per_rad=spring))
    Omega = prop.reference.rotor_speed_rad_s
    rotor = replace(fr.from_propeller(prop, thickness_gyration_ratio=THICKNESS_GYRATION_RATIO), density_kg_m3=0.0)
    M, _, K = fr.blade_linearization(rotor, 1.0)
    mujoco = flap_modes(prop, settings, Omega, math.radians(30.0))
    assert math.sqrt(K[2, 2] / M[2, 2]) / Omega == pytest.approx(mujoco.frequency_ratio, abs=3e-5)
    point_masses = fr.from_propeller(prop)
    assert point_masses.flap_frequency_rad_s / Omega - mujoco.frequency_ratio > 1.5e-3


def lift_flap_moment_per_pitch(prop, collective_rad: float) -> float:
    """∂M_β/∂ϑ = ∫ ½ ρ U² c CLα (r − e) cos ϑ dr [N m/rad]: the flap moment of one blade per unit of
    pitch at zero angle of attack, integrated exactly over the blade (not in strips)."""
    from scipy.integrate import quad

    op, blade, e = prop.reference, prop.blade, prop.hub.hinge_radius_m

    def integrand(r):
        pitch = collective_rad + blade.twist(r)
        lift_slope = float(np.ravel(prop.airfoil.coefficients(np.array([r]), prop.radius_m)["CLa"])[0])
        dynamic_pressure = 0.5 * op.density_kg_m3 * (op.airspeed_m_s ** 2 + (op.rotor_speed_rad_s * r) ** 2)
        return dynamic_pressure * blade.chord_m(r) * lift_slope * (r - e) * math.cos(pitch)
    return quad(integrand, blade.root_radius_m, prop.radius_m, epsabs=0.0, epsrel=1e-12)[0]


@pytest.mark.parametrize("delta3_deg", [15.0, 30.0, -15.0])
def test_positive_delta3_is_an_aerodynamic_flap_spring(delta3_deg):
    """the δ3 of docs/hubs.md#hub-types pitches a forward-flapped blade down; at the zero-lift windmilling trim that
    gives the flap an aerodynamic spring K_δ(δ3) − K_δ(0) = tan δ3 ∂M_β/∂ϑ (the lift slope, not
    the trim lift: no lift is needed), positive for δ3 > 0, raising the in-air flap frequency
    (strip midpoints against the exact integral: 4e-4)."""
    prop, _ = articulated(FlapCase(1.1, 0.0, delta3_deg))
    rotor = fr.from_propeller(prop)
    flat = fr.in_air_flap(replace(rotor, delta3_rad=0.0))
    coupled = fr.in_air_flap(rotor)
    expected = math.tan(math.radians(delta3_deg)) * lift_flap_moment_per_pitch(prop, math.radians(30.0))
    assert coupled.aero_spring_N_m_per_rad - flat.aero_spring_N_m_per_rad == pytest.approx(expected, rel=1e-3)
    assert np.sign(coupled.frequency_rad_s - flat.frequency_rad_s) == np.sign(delta3_deg)


@pytest.mark.parametrize("case", [FlapCase(1.1, 0.0), FlapCase(1.1, 0.1, 30.0)] + DELTA3_CASES, ids=str)
def test_in_air_flap_modes_with_the_pylon_held(case):
    """Pylon held, in air: the multiblade flap equations of the closed-form matrices and of the
    nonlinear kinematics have the roots of one blade's rotating-frame equation with the closed-form
    aerodynamic spring and damper (``in_air_flap``) seen in the fixed frame, −ζω ± i(ω_d ± Ω)."""
    prop, _ = articulated(case)
    rotor = fr.from_propeller(prop)
    expected = fr.in_air_flap(rotor).fixed_frame_roots
    Omega = rotor.rotor_speed_rad_s
    for M, C, K in (fr.analytic_matrices(rotor, fr.Pylon(), 0.0),
                    fr.cyclic_block(fr.numerical_matrices(rotor, fr.Pylon(), 0.0))):
        lam, _ = fr.eigen(M[2:, 2:], C[2:, 2:], K[2:, 2:])
        lam = lam[lam.imag > 0.0]
        lam = lam[np.argsort(lam.imag)]
        assert lam.real == pytest.approx(expected.real, rel=1e-6)
        assert lam.imag == pytest.approx(expected.imag, rel=1e-6, abs=1e-6 * Omega)


@pytest.mark.parametrize("delta3_deg", [15.0, 30.0])
def test_skewed_hinge_adds_the_sections_pitch_inertia(delta3_deg):
    """The pipeline's flap hinge skewed by δ3 turns the blade by γ = β/cos δ3 about an axis with a
    share sin δ3 along the span: its joint inertia over cos²δ3 (on β) exceeds the unskewed one by
    tan²δ3 ∫ m (k_c² + k_t²) dr, the sections' inertia about the span — the pitch −tan(δ3) β of the
    slow reference, whose flap inertia grows by the same (exact integral against MuJoCo's and the
    strips': 1.4e-4 and 1.9e-4)."""
    from scipy.integrate import quad

    prop, settings = articulated(FlapCase(1.1, 0.0))
    blade = prop.blade

    def pitch_inertia_density(r):
        k = blade.torsion_radius_of_gyration_over_chord * blade.chord_m(r)
        return blade.mass_per_length_kg_m(r) * k ** 2 * (1.0 + THICKNESS_GYRATION_RATIO ** 2)
    expected = math.tan(math.radians(delta3_deg)) ** 2 * quad(pitch_inertia_density, blade.root_radius_m,
                                                                prop.radius_m, epsabs=0.0, epsrel=1e-12)[0]

    def mujoco_on_beta(d3):
        skewed = replace(prop, hub=replace(prop.hub, delta3_rad=d3))
        cm = build_model(skewed, math.radians(30.0), "rigid", settings)
        joint = np.flatnonzero((np.array(cm.blade_kind) == "flap") & (np.array(cm.blade_of) == 0))[0]
        dof = cm.blade_dof[joint]
        return (cm.mass_matrix()[dof, dof] - cm.model.dof_armature[dof]) / math.cos(d3) ** 2

    def reference_on_beta(d3):
        rotor = fr.from_propeller(replace(prop, hub=replace(prop.hub, delta3_rad=d3)),
                                  thickness_gyration_ratio=THICKNESS_GYRATION_RATIO)
        return fr.blade_linearization(replace(rotor, density_kg_m3=0.0), 1.0)[0][2, 2]

    d3 = math.radians(delta3_deg)
    assert mujoco_on_beta(d3) - mujoco_on_beta(0.0) == pytest.approx(expected, rel=1e-3)
    assert reference_on_beta(d3) - reference_on_beta(0.0) == pytest.approx(expected, rel=1e-3)


# ---------------------------------------------------------------------------------------------
# The pipeline against the model

@pytest.mark.parametrize("case", CASES, ids=str)
def test_omega_stab_of_the_articulated_g5(case, pipeline):
    """Acceptance: the pipeline's ω_stab within 2 % of the low-order model's eigenvalues and the
    same critical whirl direction.  The model: point-mass blades, quasi-steady strip theory at the
    three-quarter chord, exact in time."""
    prop, settings = articulated(case)
    mine = fr.omega_stab(fr.from_propeller(prop), low_order_pylon())
    theirs = pipeline(prop, settings)
    assert theirs.critical_whirl == mine.critical_whirl
    assert theirs.omega_stab_rad_s == pytest.approx(mine.omega_stab_rad_s, rel=0.02)


def test_omega_stab_of_the_rigid_g5(pipeline):
    """The rigid-hub G5 against the model with clamped blades (2 DOF): the pipeline's identification
    is exact here (prescribed motion, no integrated DOF), so the two agree to 1e-4 once the model
    carries MuJoCo's section inertia as well, and to 0.1 % without it."""
    prop, settings = load_propeller("g5")
    pylon = low_order_pylon()
    theirs = pipeline(prop, settings)
    mine = fr.omega_stab(fr.from_propeller(prop), pylon)
    assert theirs.critical_whirl == mine.critical_whirl == "backward"
    assert theirs.omega_stab_rad_s == pytest.approx(mine.omega_stab_rad_s, rel=1e-3)
    assert theirs.omega_stab_rad_s == pytest.approx(with_section_inertia(prop, pylon).omega_stab_rad_s, rel=1e-4)


def with_section_inertia(prop, pylon, **scan):
    """The model's ω_stab vertex with each strip's mass spread along and across its chord as in
    MuJoCo (the slow reference's matrices: ``analytic_matrices`` has point masses only); ``scan``:
    the map's range for ``omega_stab``."""
    rotor = fr.from_propeller(prop, thickness_gyration_ratio=THICKNESS_GYRATION_RATIO)
    matrices = fr.numerical_matrices(rotor, pylon, 0.0)
    if rotor.flapping:
        matrices = fr.cyclic_block(matrices)
    return fr.omega_stab(rotor, pylon, matrices=fr.support_sweep(matrices, pylon), **scan)


@pytest.mark.parametrize("case", CASES, ids=str)
def test_omega_stab_with_mujocos_section_inertia(case, pipeline):
    """The tight tier: the model carrying MuJoCo's section inertia as well (which moves its ν_β by
    −0.002 and its ω_stab by up to 1 %) leaves the pipeline's ω_stab within 0.1 % (measured:
    ≤ 0.02 %), with its time-step extrapolation of H for flapping hubs; before it (one step of
    2e-4 s) ν_β = 1.0, ζ_β = 0 sat 3.7 % low, the critical damping being flat in f there."""
    prop, settings = articulated(case)
    mine = with_section_inertia(prop, low_order_pylon())
    theirs = pipeline(prop, settings)
    assert theirs.critical_whirl == mine.critical_whirl
    assert theirs.omega_stab_rad_s == pytest.approx(mine.omega_stab_rad_s, rel=1e-3)


def test_omega_stab_does_not_depend_on_the_time_step(pipeline):
    """ν_β = 1.0 without a damper, the case most sensitive to the flap's damping: the pipeline at
    half its time step still agrees with the model with section inertia to 0.1 %."""
    case = FlapCase(1.0, 0.0)
    prop, settings = articulated(case)
    mine = with_section_inertia(prop, low_order_pylon())
    theirs = pipeline(prop, replace(settings, timestep_s=0.5 * settings.timestep_s))
    assert theirs.critical_whirl == mine.critical_whirl
    assert theirs.omega_stab_rad_s == pytest.approx(mine.omega_stab_rad_s, rel=1e-3)


@pytest.mark.parametrize("case", DELTA3_CASES, ids=str)
def test_omega_stab_with_pitch_flap_coupling(case, pipeline):
    """Acceptance for δ3 (ν_β = 1.1, ζ_β = 0): the pipeline's ω_stab within 2 % of the model's and
    the same critical whirl, both maps up to 40 Hz.  The model carries MuJoCo's section inertia: at
    δ3 = 15° ω_stab is so steep in ν_β that the point masses' ν_β, 0.0024 above MuJoCo's, put it
    3.2 % low (measured with section inertia: +0.05 % at 15°, −0.5 % at 30°, where the critical
    damping changes by only 4e-5 per 1 % of f, +0.006 % at −15°).  Beyond both maps (and the
    pipeline's 50 Hz of H) the model has a second, weak band near the progressing flap mode at
    positive δ3 (58–65 Hz at 30°)."""
    prop, settings = articulated(case)
    mine = with_section_inertia(prop, low_order_pylon(), f_min_hz=DELTA3_MAP.f_min_hz, f_max_hz=DELTA3_MAP.f_max_hz,
                                n_scan=2 * DELTA3_MAP.n_points)
    theirs = pipeline(prop, settings, DELTA3_MAP)
    assert theirs.critical_whirl == mine.critical_whirl
    assert theirs.omega_stab_rad_s == pytest.approx(mine.omega_stab_rad_s, rel=0.02)
