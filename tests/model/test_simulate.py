"""Prescribed hub motion in MuJoCo: gyroscopic loads, rigid-body inertia, divergence detection."""

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import quad

from tmflutter.errors import SimulationError
from tmflutter.model.mjmodel import build_model
from tmflutter.model.simulate import Trajectory, koch_pulse, rate_ramp_trajectory, simulate
from tmflutter.units import DEG_TO_RAD


def test_koch_pulse_shape_and_derivatives():
    t = np.linspace(0.0, 0.03, 30001)
    p, dp = koch_pulse(t, 0.01, 0.008)
    assert p.max() == pytest.approx(1.0, abs=1e-6)
    assert t[np.argmax(p)] == pytest.approx(0.014, abs=2e-6)
    assert np.all(p[(t < 0.01) | (t > 0.018)] == 0.0)
    np.testing.assert_allclose(np.gradient(p, t), dp, atol=2e-4 * np.abs(dp).max())
    # C² at the joints: the slope and curvature vanish at both ends and match at the peak
    assert np.abs(np.gradient(dp, t)[[10000, 18000]]).max() < 1e-3 * np.abs(np.gradient(dp, t)).max()


def test_pulse_trajectory_is_consistent():
    from tmflutter.model.simulate import pulse_trajectory
    dt = 2e-4
    tr = pulse_trajectory(400, dt, 4, 1e-3, 0.01, 0.008)
    x = tr.position[:, 4]
    np.testing.assert_allclose(tr.acceleration[1:-1, 4], (x[2:] - 2 * x[1:-1] + x[:-2]) / dt**2, rtol=1e-12, atol=1e-9)
    p, dp = koch_pulse(tr.time_s, 0.01, 0.008)
    np.testing.assert_array_equal(tr.position[:, 4], 1e-3 * p)
    np.testing.assert_array_equal(tr.velocity[:, 4], 1e-3 * dp)


@pytest.mark.parametrize("rotation", ["clockwise", "counterclockwise"])
def test_gyroscopic_moment_of_pitch_rate(g5, rotation):
    """No air, constant pitch rate q: the nacelle feels M = −q e_y × h with the
    rotor's angular momentum h = I_x Ω_spin, i.e. Mz = σ I_x Ω q (σ = −1 clockwise), nothing else."""
    prop, settings = g5
    prop = replace(prop, rotation=rotation)
    cm = build_model(prop, 30 * DEG_TO_RAD, "rigid", settings)
    q = 0.1
    n = int(0.4 / settings.timestep_s)
    run = simulate(cm, rate_ramp_trajectory(n, settings.timestep_s, 4, q, 0.1), prop.reference.rotor_speed_rad_s,
                   prop.spin_sign, prop.reference.airspeed_m_s, 0.0, "quasi-steady")
    steady = run.loads[run.time_s > 0.15]
    expected = prop.spin_sign * cm.polar_inertia_kg_m2 * prop.reference.rotor_speed_rad_s * q
    assert abs(steady[:, 5].mean() / expected - 1.0) < 1e-4
    assert np.max(np.abs(steady[:, 5] / expected - 1.0)) < 1e-4
    assert np.max(np.abs(steady[:, :5])) < 1e-6 * abs(expected)


def test_rotor_mass_properties_match_blade_integrals(g5):
    """Mass, polar and diametral inertia read from MuJoCo equal the integrals of the blade data."""
    prop, settings = g5
    collective = 30 * DEG_TO_RAD
    cm = build_model(prop, collective, "rigid", settings)
    b, N = prop.blade, prop.n_blades
    r0, R = b.root_radius_m, prop.radius_m
    m = lambda r: float(b.mass_per_length_kg_m(r))  # noqa: E731
    k2 = lambda r: float((b.torsion_radius_of_gyration_over_chord * b.chord_m(r)) ** 2)  # noqa: E731
    t2 = lambda r: 0.01 * k2(r)  # noqa: E731  (across the thickness: a tenth of the chordwise radius)
    beta = lambda r: collective + float(b.twist(r))  # noqa: E731
    mass = prop.hub.mass_kg + N * quad(m, r0, R)[0]
    # section mass spread along the chord (k) and across it (t): inertia m k² about axes normal to
    # the chord, m t² about axes normal to the chord normal
    c2 = lambda r: math.cos(beta(r)) ** 2  # noqa: E731
    polar = prop.hub.polar_inertia_kg_m2 + N * quad(
        lambda r: m(r) * (r * r + k2(r) * c2(r) + t2(r) * (1 - c2(r))), r0, R)[0]
    diametral = prop.hub.diametral_inertia_kg_m2 + quad(
        lambda r: m(r) * (0.5 * N * r * r + k2(r) * (N - 0.5 * N * c2(r)) + t2(r) * (N - 0.5 * N * (1 - c2(r)))),
        r0, R)[0]
    mj_mass, mj_diametral = cm.rotor_mass_properties()
    assert mj_mass == pytest.approx(mass, rel=1e-9)
    assert cm.polar_inertia_kg_m2 == pytest.approx(polar, rel=1e-9)
    assert mj_diametral == pytest.approx(diametral, rel=1e-9)


def test_diverging_simulation_is_reported(g5):
    """MuJoCo resets a diverging simulation silently; the run must raise instead."""
    prop, settings = g5
    cm = build_model(prop, 30 * DEG_TO_RAD, "rigid", settings)
    traj = Trajectory.still(200, settings.timestep_s)
    traj.acceleration[100:, 4] = 1e13  # far beyond MuJoCo's bound on accelerations
    with pytest.raises(SimulationError, match="diverged"):
        simulate(cm, traj, prop.reference.rotor_speed_rad_s, prop.spin_sign, 142.0, 1.225, "unsteady")


def test_non_finite_loads_are_reported(g5):
    prop, settings = g5
    cm = build_model(prop, 30 * DEG_TO_RAD, "rigid", settings)
    with pytest.raises(SimulationError):
        simulate(cm, Trajectory.still(50, settings.timestep_s), prop.reference.rotor_speed_rad_s, prop.spin_sign,
                 142.0, float("inf"), "quasi-steady")
