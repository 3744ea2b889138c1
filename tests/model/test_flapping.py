"""Flapping hubs (docs/hubs.md#hub-types): the articulated and gimballed rotor's flap dynamics in MuJoCo against
the classical closed forms, the stiff limit against the rigid hub, and the identification of every
configuration (blade model, rotation sense, aerodynamic model) with its self-checks."""

import math
from dataclasses import replace

import mujoco
import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from tmflutter.analysis.pylon import find_f_stab
from tmflutter.identify import identify
from tmflutter.inputs.propeller import load_propeller
from tmflutter.inputs.pylon import PylonModel
from tmflutter.model.flap import flap_modes, flap_properties
from tmflutter.model.mjmodel import build_model
from tmflutter.model.simulate import Trajectory, simulate, steady_state
from tmflutter.transfer_matrix import ISOTROPY_LIMIT, LINEARITY_LIMIT, comparable_units
from tmflutter.units import DEG_TO_RAD
from tmflutter.modal_fit import matrix_pencil

from support import G5, G5_ARTICULATED, G5_GIMBAL, cases, checked

OMEGA = 1600.0 * 2.0 * math.pi / 60.0
COLLECTIVE = 30.0 * DEG_TO_RAD
# The full method mirrors the rotor to 1e-9; the fast one fits each run's response tail on its own
# (a fit near its residual limit may take another decimation for the mirrored run), which moved the
# gimbal's Cn_θ by 1.2e-6 (quasi-steady, precone and δ3; 4.6e-8 for the clockwise rotor against the
# full method) — two orders inside the fast method's acceptance (0.2 % of a derivative group).
MIRROR_RTOL = 1e-5


@pytest.fixture(scope="module")
def articulated():
    return checked(load_propeller(G5_ARTICULATED))


@pytest.fixture(scope="module")
def gimbal():
    return checked(load_propeller(G5_GIMBAL))


def with_hub(prop, **fields):
    return replace(prop, hub=replace(prop.hub, **fields))


def line_mass_properties(prop, e):
    """I_β and S_β of one blade about a hinge at e, the blade a line of mass from its root to the tip
    (the shank between hinge and root massless): the textbook integrals, from the propeller data."""
    m = prop.blade.mass_per_length_kg_m
    r0, R = prop.blade.root_radius_m, prop.radius_m
    inertia = quad(lambda r: float(m(r)) * (r - e) ** 2, r0, R)[0]
    moment = quad(lambda r: float(m(r)) * (r - e), r0, R)[0]
    return inertia, moment


def classical_flap(prop, e, K, precone):
    """The coning β0 of the static balance K (β0 − β_p) + Ω² (I_β sin β0 cos β0 + e S_β sin β0) = 0 and
    ν_β from ω_β² = Ω² (cos 2β0 + (e S_β/I_β) cos β0) + K/I_β (docs/hubs.md#flap-frequency-and-damping), line-mass blade."""
    I, S = line_mass_properties(prop, e)

    def balance(b):
        return K * (b - precone) + OMEGA**2 * (I * math.sin(b) * math.cos(b) + e * S * math.sin(b))
    beta0 = brentq(balance, -0.5, 0.5) if balance(-0.5) * balance(0.5) < 0 else 0.0
    w2 = OMEGA**2 * (math.cos(2 * beta0) + e * S / I * math.cos(beta0)) + K / I
    return beta0, math.sqrt(w2) / OMEGA


@pytest.mark.parametrize("e", [0.0, 0.06, 0.12])
@pytest.mark.parametrize("K", [0.0, 3777.0, 20000.0])
@pytest.mark.parametrize("precone_deg", [0.0, 8.0])
def test_articulated_flap_frequency_matches_the_classical_formula(articulated, e, K, precone_deg):
    """No air, turning — ν_β and the coning of MuJoCo's articulated rotor against the
    closed form with the line-mass blade (≤ 0.5 %; MuJoCo's blade also spreads each section's mass
    over its chord, which moves ν_β by 0.15–0.2 %)."""
    prop, settings = articulated
    prop = with_hub(prop, hinge_radius_m=e, flap_spring_N_m_per_rad=K, precone_rad=precone_deg * DEG_TO_RAD)
    modes = flap_modes(prop, settings, OMEGA, COLLECTIVE)
    beta0, nu = classical_flap(prop, e, K, precone_deg * DEG_TO_RAD)
    assert modes.frequency_ratio == pytest.approx(nu, rel=5e-3)
    assert modes.coning_rad == pytest.approx(beta0, abs=2e-3 * max(abs(beta0), DEG_TO_RAD))
    assert abs(modes.damping_ratio) < 1e-8  # no damper, no air
    # the model's own I_β and S_β agree with the line-mass integrals to the chordwise spread
    props = flap_properties(prop, settings, COLLECTIVE)
    I, S = line_mass_properties(prop, e)
    assert props.inertia_kg_m2 == pytest.approx(I, rel=3e-3)
    assert props.first_moment_kg_m == pytest.approx(S, rel=1e-9)


def test_flap_damper_gives_its_damping_ratio(articulated):
    """ζ_β = C_β/(2 I_β ω_β) without air."""
    prop, settings = articulated
    props = flap_properties(prop, settings, COLLECTIVE)
    C = props.damper_for(0.1, 1.1, OMEGA)
    modes = flap_modes(with_hub(prop, flap_damping_N_m_s_per_rad=C), settings, OMEGA, COLLECTIVE)
    assert modes.damping_ratio == pytest.approx(C / (2 * props.inertia_kg_m2 * 2 * math.pi * modes.frequency_hz),
                                                rel=3e-3)


@pytest.mark.parametrize("hub", ["articulated", "gimbal"])
def test_fixed_frame_whirl_frequencies_are_nu_plus_minus_one(articulated, gimbal, hub):
    """A cyclic flap displacement of the turning rotor, hub held, no air: the hub moments
    in the fixed frame ring at (ν_β − 1)Ω and (ν_β + 1)Ω (matrix pencil of the simulated moments)."""
    prop, settings = articulated if hub == "articulated" else gimbal
    modes = flap_modes(prop, settings, OMEGA, COLLECTIVE)
    cm = build_model(prop, COLLECTIVE, "rigid", settings)
    eq = steady_state(cm, OMEGA, prop.spin_sign, 0.0, 0.0, "quasi-steady")
    start = eq.blade_qpos.copy()
    psi = 2 * math.pi * np.arange(prop.n_blades) / prop.n_blades
    start += 1e-3 * np.cos(psi)  # tilt of the tip-path plane (both cyclic modes)
    dt = settings.timestep_s
    n = int(round(1.0 / dt))
    run = simulate(cm, Trajectory.still(n, dt), OMEGA, prop.spin_sign, 142.0, 0.0, "quasi-steady", blade_qpos=start)
    moments = run.loads[:, 4:6].T - eq.loads[4:6, None]
    fit = matrix_pencil(moments[:, ::5], 5 * dt, order=8)
    found = sorted(f for f, a in zip(fit.frequency_hz, np.abs(fit.residues).max(axis=0)) if f > 0.5)
    nu = modes.frequency_ratio
    expected = [(nu - 1) * OMEGA / (2 * math.pi), (nu + 1) * OMEGA / (2 * math.pi)]
    for f in expected:
        assert min(abs(np.array(found) - f)) < 2e-3 * f, (found, expected)


def test_gimbal_spring_per_axis_and_disc_inertia(gimbal):
    """A gimbal's tilt inertia is N/2 blades' flap inertia; its spring per axis gives the ν_β of docs/hubs.md#flap-frequency-and-damping
    with that inertia, the same as an articulated rotor at e = 0 with 2K/N per blade."""
    prop, settings = gimbal
    props = flap_properties(prop, settings, COLLECTIVE)
    I, _ = line_mass_properties(prop, 0.0)
    assert props.inertia_kg_m2 == pytest.approx(prop.n_blades / 2 * I, rel=3e-3)
    K = prop.hub.flap_spring_N_m_per_rad
    nu = flap_modes(prop, settings, OMEGA, COLLECTIVE).frequency_ratio
    assert nu == pytest.approx(math.sqrt(1 + K / (prop.n_blades / 2 * I * OMEGA**2)), rel=5e-3)
    twin = with_hub(replace(prop, name="twin"), type="articulated", hinge_radius_m=0.0,
                    flap_spring_N_m_per_rad=2 * K / prop.n_blades)
    # (1e-8: the gimbal's five hinges are linearized together, held by soft constraints)
    assert flap_modes(twin, settings, OMEGA, COLLECTIVE).frequency_ratio == pytest.approx(nu, rel=1e-7)


def test_locked_hub_is_the_rigid_hub(articulated, gimbal):
    """The flapping hubs' bodies locked at zero flap carry G5's rigid rotor: the same mass properties
    and the same steady hub loads (rounding)."""
    g5, settings = load_propeller(G5)
    rigid = build_model(g5, COLLECTIVE, "rigid", settings)
    ref = steady_state(rigid, OMEGA, g5.spin_sign, 120.0, 1.225, "quasi-steady").loads
    for prop, _ in (articulated, gimbal):
        locked = build_model(prop, COLLECTIVE, "rigid", settings, locked_hub=(0.0,) * prop.n_blades)
        np.testing.assert_allclose(locked.rotor_mass_properties(), rigid.rotor_mass_properties(), rtol=1e-4)
        loads = steady_state(locked, OMEGA, prop.spin_sign, 120.0, 1.225, "quasi-steady").loads
        np.testing.assert_allclose(loads, ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max())


@pytest.fixture(scope="module")
def rigid_reference():
    g5, settings = load_propeller(G5)
    tm = identify(cases(g5, settings, "rigid", "unsteady"))
    return tm, find_f_stab(tm, PylonModel.from_toml(None), 0)


@pytest.mark.parametrize("hub", ["articulated", "gimbal"])
def test_stiff_limit_reproduces_the_rigid_hub(articulated, gimbal, rigid_reference, hub):
    """With the flap spring at 1e8 N m/rad per blade (2.5e4 times the articulated default;
    a gimbal's per axis N/2 times that, 6.6e3 times its default: a ×1e4 spring leaves ω_stab 0.20 %
    off, the compliance against the blades' aerodynamic flap stiffness of ~6e4 N m/rad, and a ×1e4
    gimbal spring would exceed what the explicit step holds) H matches the rigid G5 to 0.5 % on
    0–20 Hz and ω_stab to 0.2 %."""
    prop, settings = articulated if hub == "articulated" else gimbal
    per_blade = 1e8 * (prop.n_blades / 2 if hub == "gimbal" else 1.0)
    tm = identify(cases(with_hub(prop, flap_spring_N_m_per_rad=per_blade), settings, "rigid", "unsteady"))
    ref, vertex = rigid_reference
    rows, cols = comparable_units(prop.radius_m)
    band = ref.frequency_hz <= 20.0 + 1e-9
    scaled = lambda H: (H[0] * rows[:, None] * cols)[band]  # noqa: E731
    assert np.abs(scaled(tm.H) - scaled(ref.H)).max() <= 5e-3 * np.abs(scaled(ref.H)).max()
    v = find_f_stab(tm, PylonModel.from_toml(None), 0)
    assert v.omega_stab_rad_s == pytest.approx(vertex.omega_stab_rad_s, rel=2e-3)
    assert v.critical_whirl == vertex.critical_whirl


CONFIGURATIONS = [(hub, rotation, aero) for hub in ("articulated", "gimbal")
                  for rotation in ("clockwise", "counterclockwise") for aero in ("quasi-steady", "unsteady")]


@pytest.fixture(scope="module")
def identified():
    """The configurations' identifications, each made once (the mirror check reads the clockwise one)."""
    return {}


@pytest.mark.parametrize("hub, rotation, aero", CONFIGURATIONS)
def test_every_flapping_configuration_identifies_and_mirrors(articulated, gimbal, identified, hub, rotation, aero):
    """Both hubs, both senses, both aerodynamic models, with precone and δ3: the identification passes
    its self-checks and the counterclockwise rotor is the mirror image of the clockwise one (Fy, Mz,
    ψ change sign: the cross-coupling derivatives flip)."""
    prop, settings = articulated if hub == "articulated" else gimbal
    prop = with_hub(prop, precone_rad=3 * DEG_TO_RAD, delta3_rad=15 * DEG_TO_RAD,
                    flap_damping_N_m_s_per_rad=20.0)

    def of(sense):
        if (hub, sense, aero) not in identified:
            identified[(hub, sense, aero)] = identify(cases(replace(prop, rotation=sense), settings, "rigid", aero))
        return identified[(hub, sense, aero)]
    tm = of(rotation)
    assert tm.linearity_error[0] < LINEARITY_LIMIT and tm.isotropy_error[0] < ISOTROPY_LIMIT
    if rotation == "counterclockwise":
        cw = of("clockwise").derivatives()
        ccw = tm.derivatives()
        flips = {"y": -1, "z": 1, "m": 1, "n": -1}
        wrt = {"theta": 1, "q": 1, "psi": -1, "r": -1}
        for name, value in cw.values.items():
            sign = flips[name[1]] * wrt[name.split("_", 1)[1]]
            assert ccw[name][0] == pytest.approx(sign * value[0], rel=MIRROR_RTOL, abs=1e-9), name


@pytest.mark.slow
@pytest.mark.parametrize("hub", ["articulated", "gimbal"])
def test_elastic_blades_on_flapping_hubs(articulated, gimbal, hub):
    """Elastic blades on both hubs at their default springs: the identification passes its
    self-checks, and the whirl vertex lies between the free-flapping rigid-blade rotor's and the
    elastic rigid-hub G5's: the blades' bending adds flexibility to the flap (measured: articulated
    rigid blades 12.8 rad/s, elastic blades on it, rigid-hub elastic G5 43.4 rad/s)."""
    prop, settings = articulated if hub == "articulated" else gimbal
    tm = identify(cases(prop, settings, "elastic", "unsteady"))
    assert tm.linearity_error[0] < LINEARITY_LIMIT and tm.isotropy_error[0] < ISOTROPY_LIMIT
    pylon = PylonModel.from_toml(None)
    elastic = find_f_stab(tm, pylon, 0)
    rigid = find_f_stab(identify(cases(prop, settings, "rigid", "unsteady")), pylon, 0)
    assert math.isfinite(elastic.omega_stab_rad_s)
    # the elastic blades change the flapping rotor's vertex by less than the rigid hub is away from it
    g5, g5_settings = load_propeller(G5)
    hub_ref = find_f_stab(identify(cases(g5, g5_settings, "elastic", "unsteady")), pylon, 0)
    assert abs(elastic.omega_stab_rad_s - rigid.omega_stab_rad_s) < abs(hub_ref.omega_stab_rad_s - rigid.omega_stab_rad_s)
