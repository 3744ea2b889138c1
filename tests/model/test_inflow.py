"""Induced inflow and powered trims (docs/operating-points.md): the actuator-disc limit of the momentum inflow,
Prandtl's factors, an independent blade-element momentum solution, the Pitt–Peters time
constant, windmilling without inflow, and the trim targets."""

import math
from dataclasses import replace

import numpy as np
import pytest

from support.references import bem
from tmflutter.conventions import shaft_power
from tmflutter.inputs.case import Case
from tmflutter.inputs.propeller import Distribution
from tmflutter.model.inflow import (PITT_PETERS_M0, Annuli, momentum_inflow, pitt_peters_time_constants,
                                    prandtl_factor)
from tmflutter.model.mjmodel import build_model
from tmflutter.model.simulate import Trajectory, pulse_trajectory, simulate
from tmflutter.model.trim import trim_rotor
from tmflutter.units import DEG_TO_RAD


def _op(prop, trim, target, airspeed=None):
    return replace(prop.reference, trim=trim, trim_target=target,
                   airspeed_m_s=airspeed if airspeed is not None else prop.reference.airspeed_m_s)


def test_prandtl_factor_closed_form(g5):
    """F = (2/π)² acos(exp(−f_tip)) acos(exp(−f_hub)) with the textbook f's; 0 at the tip and the
    root, → 1 between them for many blades."""
    r = np.array([0.31, 0.5, 0.9, 1.3, 1.49])
    phi = np.array([0.9, 0.6, 0.4, 0.3, 0.25])
    R, rh, B = 1.5, 0.3, 5
    expected = [(2 / math.pi) ** 2 * math.acos(math.exp(-B * (R - ri) / (2 * ri * math.sin(p))))
                * math.acos(math.exp(-B * (ri - rh) / (2 * rh * math.sin(p)))) for ri, p in zip(r, phi)]
    np.testing.assert_allclose(prandtl_factor(r, R, rh, B, phi), expected, rtol=1e-14)
    assert prandtl_factor(np.array([R, rh]), R, rh, B, np.array([0.3, 0.3])) == pytest.approx([0.0, 0.0], abs=1e-12)
    assert prandtl_factor(np.array([0.9]), R, rh, 1000, np.array([0.3]))[0] == pytest.approx(1.0, abs=1e-12)
    # and the library's annulus momentum force with the factor, by hand
    a = Annuli(r, np.full(5, 0.06), B, R, rh, 100.0, 150.0, 1.2)
    v = np.linspace(1.0, 5.0, 5)
    F = prandtl_factor(r, R, rh, B, np.arctan2(100.0 + v, 150.0 * r))
    np.testing.assert_allclose(a.momentum_force(v), 4 * math.pi * r * 1.2 * F * v * (100 + v) * 0.06 / B, rtol=1e-14)


def _ideal_disc(g5, v_design, airspeed=60.0):
    """Twelve blades twisted and tapered so that, without losses, induced velocity v_design loads
    every annulus equally: pitch = atan((V + v)/(Ωr)) + α0 and chord c = K/W(r) make each element's
    axial force per span ½ ρ K CLα α0 Ω r ∝ r, uniform loading; momentum fixes α0."""
    prop, settings = g5
    n = 12
    omega = prop.reference.rotor_speed_rad_s
    r_tab = np.linspace(prop.blade.root_radius_m, prop.radius_m, 41)
    speed = np.hypot(omega * r_tab, airspeed + v_design)
    K = 0.1 * math.hypot(omega * 1.125, airspeed + v_design)
    chord = Distribution(tuple(r_tab), tuple(K / speed))
    twist = replace(prop.blade.twist, design_airspeed_m_s=airspeed + v_design, design_rotor_speed_rad_s=omega,
                    offset_rad=0.0)
    cla = prop.airfoil.CLa_per_rad
    alpha0 = 8 * math.pi * v_design * (airspeed + v_design) / (n * K * cla * omega)
    disc = replace(prop, n_blades=n, blade=replace(prop.blade, chord_m=chord, twist=twist, n_sections=40),
                   reference=_op(prop, "collective", alpha0, airspeed))
    return disc, settings


@pytest.mark.parametrize("v_design", [3.0, 8.0, 15.0])
def test_actuator_disc_limit(g5, v_design):
    """Many blades, ideal twist, no losses: the momentum inflow is uniform and T = 2ρA v (V + v)
    over the loaded annulus to ≤ 1 %."""
    prop, settings = _ideal_disc(g5, v_design)
    op = prop.reference
    trim = trim_rotor(Case(prop, op, "rigid", "unsteady-inflow", settings), losses=False)
    v = trim.inflow.velocity_m_s
    np.testing.assert_allclose(v, v_design, rtol=0.01)
    area = math.pi * (prop.radius_m ** 2 - prop.blade.root_radius_m ** 2)
    mean = float(np.mean(v))  # equal-width strips: the area-weighted mean is Σ r v / Σ r
    r = build_model(prop, op.trim_target, "rigid", settings).sections.radius_m
    mean = float(np.sum(r * v) / np.sum(r))
    expected = 2 * op.density_kg_m3 * area * mean * (op.airspeed_m_s + mean)
    assert trim.thrust_N == pytest.approx(expected, rel=0.01)


@pytest.mark.parametrize("trim, target, airspeed", [
    ("thrust", 5000.0, 142.0), ("power", 400e3, 100.0), ("thrust", 12000.0, 80.0)])
def test_independent_blade_element_momentum(g5, trim, target, airspeed):
    """G5 (rigid) trimmed with induced inflow against a BEM written in the tests: thrust, torque and
    collective to ≤ 0.5 %."""
    prop, settings = g5
    op = _op(prop, trim, target, airspeed)
    result = trim_rotor(Case(prop, op, "rigid", "unsteady-inflow", settings))
    which = 0 if trim == "thrust" else 1
    beta = bem.collective_for(prop, op, target, which, 10 * DEG_TO_RAD, 60 * DEG_TO_RAD)
    T, Q, v, _ = bem.rotor(prop, op, beta)
    assert result.collective_rad == pytest.approx(beta, rel=0.005)
    assert result.thrust_N == pytest.approx(T, rel=0.005)
    assert -prop.spin_sign * result.torque_Nm == pytest.approx(Q, rel=0.005)
    np.testing.assert_allclose(result.inflow.velocity_m_s[:prop.blade.n_sections], v, rtol=0.005, atol=1e-3)


def test_thrust_and_power_trims_hit_their_targets(g5):
    """1e-6 relative, with and without inflow; power as −σ Ω Mx."""
    prop, settings = g5
    for aero in ("unsteady", "unsteady-inflow"):
        t = trim_rotor(Case(prop, _op(prop, "thrust", 2500.0), "rigid", aero, settings))
        assert t.thrust_N == pytest.approx(2500.0, rel=1e-6)
        p = trim_rotor(Case(prop, _op(prop, "power", 400e3), "rigid", aero, settings))
        power = shaft_power(p.torque_Nm, prop.reference.rotor_speed_rad_s, prop.spin_sign)
        assert power == pytest.approx(400e3, rel=1e-6)
        assert p.thrust_N > 0.0  # a driven propeller pulls


def test_windmilling_nominal_has_no_steady_inflow(g5):
    """At windmilling the nominal G5 has α = 0 everywhere: no thrust anywhere, no induced velocity,
    and the trim is the ``unsteady`` one to rounding."""
    prop, settings = g5
    plain = trim_rotor(Case(prop, prop.reference, "rigid", "unsteady", settings))
    inflow = trim_rotor(Case(prop, prop.reference, "rigid", "unsteady-inflow", settings))
    assert np.max(np.abs(inflow.inflow.velocity_m_s)) < 1e-10
    assert inflow.collective_rad == pytest.approx(plain.collective_rad, abs=1e-12)


def _pulse_loads(prop, settings, aero, trim, **inflow):
    case = Case(prop, prop.reference, "rigid", aero, settings)
    cm = build_model(prop, trim.collective_rad, "rigid", settings)
    n = int(round(0.3 / settings.timestep_s))
    traj = pulse_trajectory(n, settings.timestep_s, 4, 1e-4, 0.05, settings.pulse_width_s)
    op = case.operating_point
    return simulate(cm, traj, op.rotor_speed_rad_s, prop.spin_sign, op.airspeed_m_s, op.density_kg_m3, aero,
                    inflow=trim.inflow if inflow else None, **inflow).loads


def test_frozen_inflow_reproduces_unsteady(g5):
    """With the Pitt–Peters states frozen, ``unsteady-inflow`` gives the ``unsteady`` loads of a
    pitch pulse to rounding at windmilling; free, the dynamic inflow changes them."""
    prop, settings = g5
    trim = trim_rotor(Case(prop, prop.reference, "rigid", "unsteady-inflow", settings))
    plain = _pulse_loads(prop, settings, "unsteady", trim)
    frozen = _pulse_loads(prop, settings, "unsteady-inflow", trim, inflow_frozen=True)
    free = _pulse_loads(prop, settings, "unsteady-inflow", trim, inflow_frozen=False)
    scale = np.max(np.abs(plain[:, 1:] - plain[0, 1:]))
    assert np.max(np.abs(frozen - plain)) <= 1e-9 * scale
    # the aerodynamic increment is ~2 % of these (inertial) loads: 1e-4 of them is ~0.5 % of it
    assert np.max(np.abs(free - plain)) > 1e-4 * scale


def test_pitt_peters_time_constant(g5):
    """Axial flight at 5 kN: the uniform state, displaced as by a step in collective, returns to its
    steady value with the Pitt–Peters time constant closed on the blades' own thrust response,
    τ = M0 ρ A R / (2 ρ A V_m + k), k = −dT/dv from the independent blade elements; ≤ 2 %."""
    prop, settings = g5  # at the identification's step (the kernel's one-step lag: −0.4 % at 2e-4 s, −0.05 % at 2.5e-5 s)
    op = _op(prop, "thrust", 5000.0)
    trim = trim_rotor(Case(prop, op, "rigid", "unsteady-inflow", settings))
    cm = build_model(prop, trim.collective_rad, "rigid", settings)
    dt = settings.timestep_s
    n = int(round(0.02 / dt))
    start = 0.05 * trim.inflow.mean_m_s
    run = simulate(cm, Trajectory.still(n, dt), op.rotor_speed_rad_s, prop.spin_sign, op.airspeed_m_s,
                   op.density_kg_m3, "quasi-steady", inflow=trim.inflow, initial_inflow_m_s=(start, 0.0, 0.0))
    v0 = run.inflow_m_s[:, 0]
    t = np.arange(n) * dt
    fit = slice(max(1, int(0.0005 / dt)), int(0.008 / dt))
    tau_measured = -1.0 / np.polyfit(t[fit], np.log(v0[fit] / start), 1)[0]
    # the blades' thrust response to a uniform inflow change, from the independent elements
    r, dr = bem.strips(prop)
    v = trim.inflow.velocity_m_s[:prop.blade.n_sections]
    dv = 1e-4
    k = -sum((bem.element(prop, op, trim.collective_rad, ri, vi + dv)[0]
              - bem.element(prop, op, trim.collective_rad, ri, vi - dv)[0]) / (2 * dv) * w
             for ri, vi, w in zip(r, v, dr))
    area = math.pi * prop.radius_m ** 2
    mean = momentum_inflow(trim.thrust_N, op.airspeed_m_s, op.density_kg_m3, area)
    v_m = op.airspeed_m_s + 2 * mean
    rho = op.density_kg_m3
    tau = PITT_PETERS_M0 * rho * area * prop.radius_m / (2 * rho * area * v_m + k)
    assert tau_measured == pytest.approx(tau, rel=0.02)
    # without the blades' response it would be the bare Pitt–Peters constant: the test can tell
    assert abs(pitt_peters_time_constants(prop.radius_m, v_m)[0] / tau - 1) > 0.1
