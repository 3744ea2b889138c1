"""Elastic blades: the hinge chain against beam theory, rotating stiffening, gyroscopics,
identification and its rigid limit."""

import math
from dataclasses import replace

import numpy as np
import pytest

from tmflutter.derivatives import ALL_DERIVATIVES, derivative_group
from tmflutter.identify import identify
from tmflutter.inputs.propeller import BladeElastic, Distribution, Twist
from tmflutter.model.blade_modes import blade_modes
from tmflutter.model.mjmodel import THICKNESS_GYRATION_RATIO, build_model
from tmflutter.model.simulate import rate_ramp_trajectory, simulate
from tmflutter.units import DEG_TO_RAD, rpm_to_rad_s
from tmflutter.validation.beam import bending_frequencies_hz, torsion_frequencies_hz

from support import G5, ROOT, cases

EULER_BERNOULLI = (1.8751041, 4.6940911)  # β_n L of the clamped-free beam


def uniform_blade(prop, EI_oop, GJ, chord=0.2, mass=3.0):
    """G5's rotor with uniform, untwisted blades (zero pitch at zero collective)."""
    r0, R = prop.blade.root_radius_m, prop.radius_m

    def const(v):
        return Distribution((r0, R), (v, v))

    elastic = BladeElastic(const(EI_oop), const(4 * EI_oop), const(GJ), prop.blade.elastic.n_segments,
                           prop.blade.elastic.damping_time_s)
    blade = replace(prop.blade, chord_m=const(chord), mass_per_length_kg_m=const(mass),
                    twist=Twist(1e-12, 100.0, 0.0), elastic=elastic)
    return replace(prop, blade=blade)


def _mode(modes, label):
    return next(m for m in modes if m.label == label)


def test_uniform_cantilever_matches_euler_bernoulli(g5):
    """1.875² to 1 %, 4.694² to 3 %, first torsion to 1 %."""
    prop, settings = g5
    EI, GJ, chord, mass = 2.0e4, 3.0e3, 0.2, 3.0
    p = uniform_blade(prop, EI, GJ, chord, mass)
    L = p.radius_m - p.blade.root_radius_m
    modes = blade_modes(p, settings, 0.0, 0.0, n_modes=8)
    for label, beta_l, tol in (("oop1", EULER_BERNOULLI[0], 0.01), ("oop2", EULER_BERNOULLI[1], 0.03)):
        exact = beta_l**2 * math.sqrt(EI / (mass * L**4)) / (2 * math.pi)
        assert _mode(modes, label).frequency_hz == pytest.approx(exact, rel=tol), label
    polar = mass * (p.blade.torsion_radius_of_gyration_over_chord * chord) ** 2 * (1 + THICKNESS_GYRATION_RATIO**2)
    torsion = math.pi / (2 * L) * math.sqrt(GJ / polar) / (2 * math.pi)
    assert _mode(modes, "tor1").frequency_hz == pytest.approx(torsion, rel=0.01)


def test_g5_blade_against_finite_elements(g5):
    """The tapered G5 blade's first three bending frequencies (oop1, ip1, oop2) agree
    with the finite-element beam to 2 %; its first non-rotating oop bending is 62 Hz ± 1 %; its
    first torsion is above 150 Hz."""
    prop, settings = g5
    b, el = prop.blade, prop.blade.elastic
    r0, R = b.root_radius_m, prop.radius_m
    modes = blade_modes(prop, settings, 0.0, 30 * DEG_TO_RAD, n_modes=6)
    oop = bending_frequencies_hz(r0, R, el.EI_oop_N_m2, b.mass_per_length_kg_m, 2)
    ip = bending_frequencies_hz(r0, R, el.EI_ip_N_m2, b.mass_per_length_kg_m, 1)
    bending = sorted([m for m in modes if m.label[:-1] in ("oop", "ip")], key=lambda m: m.frequency_hz)[:3]
    assert [m.label for m in bending] == ["oop1", "ip1", "oop2"]
    for mode, fe in zip(bending, (oop[0], ip[0], oop[1])):
        assert mode.frequency_hz == pytest.approx(fe, rel=0.02), mode.label
    assert oop[0] == pytest.approx(62.0, rel=1e-4)  # the stiffness table is designed for it
    assert _mode(modes, "oop1").frequency_hz == pytest.approx(62.0, rel=0.01)
    polar = lambda r: (b.mass_per_length_kg_m(r) * (b.torsion_radius_of_gyration_over_chord * b.chord_m(r)) ** 2  # noqa
                       * (1 + THICKNESS_GYRATION_RATIO**2))
    tor_fe = torsion_frequencies_hz(r0, R, el.GJ_N_m2, polar, 1)[0]
    assert _mode(modes, "tor1").frequency_hz == pytest.approx(tor_fe, rel=0.01)
    assert _mode(modes, "tor1").frequency_hz > 150.0
    # the hinge damping β·k: ζ = βω/2 exactly for stiffness-proportional damping
    for m in modes:
        assert m.damping_ratio == pytest.approx(el.damping_time_s * 2 * math.pi * m.frequency_hz / 2, rel=0.02)


@pytest.mark.parametrize("variant, label, factor", [("EIoop_plus", "oop1", 1.1), ("EIip_minus", "ip1", 0.9),
                                                    ("GJ_plus", "tor1", 1.1)])
def test_stiffness_variants_scale_their_modes(g5, variants, variant, label, factor):
    prop, settings = g5
    base = _mode(blade_modes(prop, settings, 0.0, 0.0), label).frequency_hz
    scaled = _mode(blade_modes(variants[variant].apply(prop, "elastic"), settings, 0.0, 0.0), label).frequency_hz
    assert scaled / base == pytest.approx(math.sqrt(factor), rel=1e-6)


def test_rotating_flap_frequency_follows_centrifugal_stiffening(g5):
    """First flap frequency of a uniform rotating blade, ω² = ω0² + K Ω², against the
    finite-element beam with centrifugal tension (root at 0.3 m), to 2 % over 0–2000 rpm."""
    prop, settings = g5
    EI, mass = 3.0e3, 3.0
    p = uniform_blade(prop, EI, 3.0e3, 0.2, mass)
    r0, R = p.blade.root_radius_m, p.radius_m
    fe = {}
    for rpm in (0, 500, 1000, 1500, 2000):
        omega = rpm_to_rad_s(rpm)
        fe[rpm] = bending_frequencies_hz(r0, R, lambda r: EI + 0 * r, lambda r: mass + 0 * r, 1,
                                         rotor_speed_rad_s=omega)[0]
        mj = _mode(blade_modes(p, settings, omega, 0.0), "oop1").frequency_hz
        assert mj == pytest.approx(fe[rpm], rel=0.02), rpm
    # the stiffening is strong here (Ω up to 2.7 ω0) and of Southwell form: K varies by < 5 %
    K = [((fe[n] / fe[0]) ** 2 - 1) * (2 * math.pi * fe[0]) ** 2 / rpm_to_rad_s(n) ** 2 for n in (500, 1000, 2000)]
    assert fe[2000] > 2.0 * fe[0]
    assert max(K) / min(K) < 1.05


def test_gyroscopic_moment_with_elastic_blades(g5):
    """No air, constant pitch rate: mean yaw moment σ I_x Ω q to 1e-3."""
    prop, settings = g5
    cm = build_model(prop, 30 * DEG_TO_RAD, "elastic", settings)
    dt, q = cm.timestep_s, 0.1
    n = int(0.6 / dt)
    run = simulate(cm, rate_ramp_trajectory(n, dt, 4, q, 0.1), prop.reference.rotor_speed_rad_s, prop.spin_sign,
                   prop.reference.airspeed_m_s, 0.0, "quasi-steady")
    steady = run.loads[run.time_s > 0.2]
    expected = prop.spin_sign * cm.polar_inertia_kg_m2 * prop.reference.rotor_speed_rad_s * q
    assert abs(steady[:, 5].mean() / expected - 1.0) < 1e-3


def _stiffened(prop, factor):
    el = prop.blade.elastic
    for parameter in ("EI_oop", "EI_ip", "GJ"):
        el = el.scaled(parameter, factor)
    return replace(prop, blade=replace(prop.blade, elastic=el))


def test_elastic_identification_self_checks(g5_elastic):
    """Linearity and isotropy pass; the blades deform at trim (collective changes)."""
    assert g5_elastic.linearity_error[0] < 0.01
    assert g5_elastic.isotropy_error[0] < 0.02
    assert g5_elastic.blades == "elastic"
    assert abs(g5_elastic.collective_rad[0] - 30 * DEG_TO_RAD) > 0.1 * DEG_TO_RAD


def test_stiff_elastic_blades_approach_rigid(g5, g5_unsteady, g5_elastic):
    """With all stiffnesses × 100 the elastic derivatives approach the rigid ones to
    1 % (of each derivative, or of the largest of its group for the small ones), and the remaining
    difference is the compliance-linear 1/100 of the elastic one."""
    prop, settings = g5
    stiff = identify(cases(_stiffened(prop, 100.0), settings, "elastic", "unsteady"), jobs=2)
    rigid, soft, hard = (tm.derivatives() for tm in (g5_unsteady, g5_elastic, stiff))
    for name in ALL_DERIVATIVES:
        scale = max(abs(rigid[n][0]) for n in ALL_DERIVATIVES if derivative_group(n) == derivative_group(name))
        gap_stiff = abs(hard[name][0] - rigid[name][0])
        assert gap_stiff <= max(0.01 * abs(rigid[name][0]), 0.01 * scale), name
        gap_soft = abs(soft[name][0] - rigid[name][0])
        if gap_soft > 0.05 * scale:  # a clear elastic effect shrinks with the compliance
            assert 0.003 < gap_stiff / gap_soft < 0.03, name


def test_design_script_reproduces_the_g5_tables():
    """Regenerating the stiffness tables gives what g5.toml holds (docs/models.md#g5-the-reference-propeller: 62 Hz, EI_ip = 4 EI_oop)."""
    import subprocess
    import sys
    import tomllib

    out = subprocess.run([sys.executable, str(ROOT / "propeller_models" / "design" / "stiffness.py"), str(G5), "62", "180"],
                         capture_output=True, text=True, check=True).stdout
    generated = tomllib.loads("\n".join(line for line in out.splitlines() if not line.startswith("#")))
    with open(G5, "rb") as fh:
        shipped = tomllib.load(fh)["blade"]["elastic"]
    for name in ("EI_oop_N_m2", "EI_ip_N_m2", "GJ_N_m2"):
        assert generated[name]["r_m"] == shipped[name]["r_m"], name
        # the file holds them rounded (EI to 0.1 N m², GJ to 0.01): equal to half that digit
        half_digit = 0.005 if name == "GJ_N_m2" else 0.05
        np.testing.assert_allclose(generated[name]["values"], shipped[name]["values"], rtol=1e-7, atol=half_digit,
                                   err_msg=name)
    np.testing.assert_allclose(shipped["EI_ip_N_m2"]["values"], 4 * np.array(shipped["EI_oop_N_m2"]["values"]),
                               rtol=1e-5)  # both printed to 0.1 N m²


def test_modes_command(tmp_path, capsys):
    import json

    from tmflutter.cli import main
    assert main(["modes", str(G5), "--json", "--rpm", "1600"]) == 0
    data = json.loads(capsys.readouterr().out)
    labels = [m["label"] for m in data["non_rotating"]]
    assert labels[:3] == ["oop1", "ip1", "tor1"]
    still = {m["label"]: m["frequency_hz"] for m in data["non_rotating"]}
    turning = {m["label"]: m["frequency_hz"] for m in data["rotating"]}
    assert turning["oop1"] > still["oop1"] * 1.05  # centrifugal stiffening at 1600 rpm
    assert main(["modes", str(G5), "--plot", str(tmp_path / "campbell.png"), "--quiet"]) == 0
    assert (tmp_path / "campbell.png").stat().st_size > 20000
