"""Sweep as geometry — the whole section (mass, elastic and torsion axis, aerodynamic
points) moved along the chord by s (r/R)², against the aerodynamic sweep that moves the
aerodynamic points only."""

from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import quad

from tmflutter.derivatives import ALL_DERIVATIVES, derivative_group
from tmflutter.errors import InputError
from tmflutter.identify import identify, inputs_digest
from tmflutter.inputs.case import Case

from support import cases


def _swept(prop, kind, s=0.1):
    return replace(prop, blade=replace(prop.blade, sweep_m=s, sweep_kind=kind))


def test_rigid_blades_differ_only_by_the_section_mass_offset(g5):
    """Rigid blades on a prescribed hub move every mass point the same way with and without air, so
    the mass offset leaves the aerodynamic H as the aerodynamic sweep's (to 1e-7) and changes only
    the removed inertial part; the rotor's polar inertia grows by the closed form
    N ∫ m(r) s² (r/R)⁴ cos²(θ + twist(r)) dr (the chord's share in the disk plane, the cross term
    with the span vanishing), 0.0198 kg m² of 13.66 for s = 0.1 m."""
    prop, settings = g5
    tms = {kind: identify(cases(_swept(prop, kind), settings, "rigid", "unsteady")) for kind in ("aerodynamic", "geometric")}
    a, g = tms["aerodynamic"], tms["geometric"]
    assert np.max(np.abs(g.H - a.H)) <= 1e-7 * np.max(np.abs(a.H))
    assert np.max(np.abs(g.H_inertial - a.H_inertial)) > 1e-3 * np.max(np.abs(a.H_inertial))
    b, R, theta = prop.blade, prop.radius_m, float(a.collective_rad[0])

    def integrand(r):
        r_ = np.array([r])
        return b.mass_per_length_kg_m(r_)[0] * 0.1**2 * (r / R) ** 4 * np.cos(theta + b.twist(r_)[0]) ** 2

    closed = prop.n_blades * quad(integrand, b.root_radius_m, R, limit=200)[0]
    assert g.polar_inertia_kg_m2 - a.polar_inertia_kg_m2 == pytest.approx(closed, rel=1e-5)
    assert g.inputs_sha256 != a.inputs_sha256
    # the field at its default leaves every earlier digest as it was
    assert inputs_digest(Case(prop, prop.reference, "rigid", "unsteady", settings)) == \
        inputs_digest(Case(replace(prop, blade=replace(prop.blade, sweep_kind="aerodynamic")), prop.reference, "rigid",
                           "unsteady", settings))


@pytest.mark.parametrize("s", [0.1, 0.2])
def test_the_swept_elastic_blade_against_a_curved_frame(g5, s):
    """A uniform untwisted elastic blade swept as geometry by s (r/R)² in its plane: its hinge chain's
    first four modes against a 3-D frame of 120 straight elements along the same curve (the
    bending–torsion coupling of a curved beam comes from the geometry alone) — at the variants' s =
    0.1 m to the chain's own discretization error on the straight blade (1 %, oop2 3 %; at 0.2 m the
    torsion mode is 1.04 % off) — and the sweep's shift of the first flap frequency (−0.7 % at 0.1 m,
    −2.7 % at 0.2 m) to 15 % of itself (a chain whose hinge axes kept the blade frame's directions
    shifted it by −2.2 % and −8 %)."""
    from support.references.frame_fe import frame_frequencies_hz
    from tmflutter.model.blade_modes import blade_modes
    from tmflutter.model.mjmodel import THICKNESS_GYRATION_RATIO
    from model.test_elastic import uniform_blade
    prop, settings = g5
    EI, GJ, chord, mass = 2.0e4, 3.0e3, 0.2, 3.0
    straight = uniform_blade(prop, EI, GJ, chord, mass)
    r0, R = straight.blade.root_radius_m, straight.radius_m
    polar = mass * (straight.blade.torsion_radius_of_gyration_over_chord * chord) ** 2 * (1 + THICKNESS_GYRATION_RATIO**2)
    x = np.linspace(r0, R, 121)
    chain, frame = {}, {}
    for sweep in (0.0, s):
        modes = blade_modes(_swept(straight, "geometric", sweep), settings, 0.0, 0.0, n_modes=4)
        chain[sweep] = [m.frequency_hz for m in modes]
        assert [m.label for m in modes] == ["oop1", "ip1", "tor1", "oop2"]
        frame[sweep] = frame_frequencies_hz(np.column_stack([x, sweep * (x / R) ** 2, 0 * x]), lambda r: EI,
                                            lambda r: 4 * EI, lambda r: GJ, lambda r: mass, lambda r: polar, 4)
    if s == 0.1:
        for got, fe, tol in zip(chain[s], frame[s], (0.01, 0.01, 0.01, 0.03)):
            assert got == pytest.approx(fe, rel=tol)
    shift_chain = chain[s][0] / chain[0.0][0] - 1.0
    shift_frame = frame[s][0] / frame[0.0][0] - 1.0
    assert shift_frame < -0.005 * (s / 0.1) ** 2  # the coupling is there to be checked
    assert shift_chain == pytest.approx(shift_frame, rel=0.15)


@pytest.mark.slow
def test_stiff_elastic_geometric_sweep_approaches_the_rigid_one(g5):
    """With EI and GJ × 100 the elastic blade with the geometric sweep approaches the rigid one:
    every derivative within 1 % (of itself or of its group's largest), and between × 10 and × 100
    the gap keeps its sign and shrinks as the compliance, by 1/10 (within a factor of two: 0.07–0.17 measured; from the
    × 1 blade it shrinks faster for Cy_θ, whose gap there is not yet linear in the compliance)."""
    prop, settings = g5
    swept = _swept(prop, "geometric")

    def stiffened(factor):
        el = swept.blade.elastic
        for parameter in ("EI_oop", "EI_ip", "GJ"):
            el = el.scaled(parameter, factor)
        return replace(swept, blade=replace(swept.blade, elastic=el))
    rigid, ten, hard = (identify(cases(p, settings, blades, "unsteady"), jobs=2).derivatives()
                        for p, blades in ((swept, "rigid"), (stiffened(10.0), "elastic"), (stiffened(100.0), "elastic")))
    for name in ALL_DERIVATIVES:
        scale = max(abs(rigid[n][0]) for n in ALL_DERIVATIVES if derivative_group(n) == derivative_group(name))
        gap_stiff = hard[name][0] - rigid[name][0]
        assert abs(gap_stiff) <= max(0.01 * abs(rigid[name][0]), 0.01 * scale), name
        gap_ten = ten[name][0] - rigid[name][0]
        if abs(gap_ten) > 0.005 * scale:
            assert 0.05 < gap_stiff / gap_ten < 0.2, name  # same sign, a tenth


def test_an_unknown_sweep_kind_is_refused(tmp_path):
    """A sweep_kind that is neither aerodynamic nor geometric: one line naming the choices."""
    from tmflutter.cli import main
    from support import G5
    toml = tmp_path / "g5.toml"
    toml.write_text(G5.read_text().replace("sweep_m = 0.0", 'sweep_m = 0.1\nsweep_kind = "curved"'))
    with pytest.raises(InputError, match="sweep_kind must be one of aerodynamic, geometric"):
        from tmflutter.inputs.propeller import load_propeller
        load_propeller(toml)
    assert main(["identify", str(toml), "--quiet", "-o", str(tmp_path / "H.h5")]) == 2
    assert not (tmp_path / "H.h5").exists()
