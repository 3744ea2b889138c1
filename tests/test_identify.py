"""Identification of rigid G5 against closed forms and a direct strip-theory evaluation."""

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import quad

from tmflutter.derivatives import ALL_DERIVATIVES, PITCH_DERIVATIVES, derivative_group, fit_derivatives
from tmflutter.identify import identify
from tmflutter.model.strip_theory import strip_theory_derivatives
from tmflutter.model.trim import trim_rotor

from support import case, cases, checked
from support.references import independent_strip_theory


def closed_form_quasi_steady(prop, op):
    """Closed-form quasi-steady derivatives (docs/validation.md; windmilling, zero angle of attack, no inflow), η = r/R, μ = V/(ΩR)."""
    R, N = prop.radius_m, prop.n_blades
    cla = prop.airfoil.CLa_per_rad
    mu = op.airspeed_m_s / (op.rotor_speed_rad_s * R)
    chord = lambda eta: float(prop.blade.chord_m(eta * R)) / R  # noqa: E731
    eta0 = prop.blade.root_radius_m / R
    cz_theta = -(N * cla / (2 * math.pi)) * quad(lambda e: chord(e) * mu / math.hypot(mu, e), eta0, 1.0)[0]
    cm_psi = (N * cla / (4 * math.pi)) * quad(lambda e: chord(e) * e * e / math.hypot(mu, e), eta0, 1.0)[0]
    return cz_theta, cm_psi


def test_closed_form_derivatives(g5, g5_quasi_steady):
    """Czθ, Cyψ = −Czθ, and |Cmψ| = |Cnθ| against the closed-form integrals to 0.5 %.
    Signs for the clockwise rotor: Cmψ < 0, Cnθ = −Cmψ > 0 (derived in the note)."""
    prop, _ = g5
    d = g5_quasi_steady.derivatives()
    cz, cm = closed_form_quasi_steady(prop, prop.reference)
    # acceptance bound, then the regression tier: what remains is the midpoint rule of 20 strips
    # against the integral (7e-5 and 8e-5 measured)
    for rel in (0.005, 2e-4):
        assert d["Cz_theta"][0] == pytest.approx(cz, rel=rel)
        assert d["Cy_psi"][0] == pytest.approx(-cz, rel=rel)
        assert d["Cm_psi"][0] == pytest.approx(-cm, rel=rel)
        assert d["Cn_theta"][0] == pytest.approx(cm, rel=rel)


def _assert_derivatives_agree(identified: dict, reference: dict, rel: float, floor: float):
    """|identified − reference| ≤ max(rel·|reference|, floor·scale), scale the largest reference
    derivative of the same group: derivatives that are zero by symmetry are held to the floor."""
    for name in ALL_DERIVATIVES:
        scale = max(abs(reference[n]) for n in ALL_DERIVATIVES if derivative_group(n) == derivative_group(name))
        assert abs(identified[name] - reference[name]) <= max(rel * abs(reference[name]), floor * scale), name


def test_all_derivatives_match_direct_strip_theory(g5, g5_quasi_steady):
    """The 16 identified derivatives against strip theory evaluated on a tilted and a
    rotating hub without MuJoCo (the tests' own, written from the propeller data alone), to 1 %,
    then to what the chain achieves (1e-5 of the largest derivative measured: pulse sampling)."""
    prop, _ = g5
    d = {k: v[0] for k, v in g5_quasi_steady.derivatives().values.items()}
    direct = independent_strip_theory.derivatives(prop, prop.reference, g5_quasi_steady.collective_rad[0])
    _assert_derivatives_agree(d, direct, rel=0.01, floor=1e-4)
    _assert_derivatives_agree(d, direct, rel=1e-4, floor=3e-5)
    # the library's own direct evaluation (offered to users) agrees with the tests' one
    library = strip_theory_derivatives(prop, prop.reference, g5_quasi_steady.collective_rad[0])
    _assert_derivatives_agree(library, direct, rel=1e-6, floor=1e-8)


def _check_variant(prop, settings, variants, name):
    p = variants[name].apply(prop, "rigid")
    tm = identify(cases(p, settings, "rigid", "quasi-steady"))
    direct = independent_strip_theory.derivatives(p, p.reference, tm.collective_rad[0])
    _assert_derivatives_agree({k: v[0] for k, v in tm.derivatives().values.items()}, direct, rel=1e-3, floor=3e-5)
    assert tm.linearity_error[0] < 0.01 and tm.isotropy_error[0] < 0.02


@pytest.mark.parametrize("name", ["CL0_grad_plus", "CD0_grad_plus", "CMa_const_plus", "sweep_plus"])
def test_direct_strip_theory_off_the_trivial_trim(g5, variants, name):
    """The same comparison with lift offset, drag, pitching moment and sweep (non-zero steady
    loads and aerodynamic centres off the quarter chord)."""
    _check_variant(*g5, variants, name)


@pytest.mark.slow
def test_every_rigid_variant_matches_direct_strip_theory(g5, variants):
    for name, variant in variants.items():
        if "rigid" in variant.blades:
            _check_variant(*g5, variants, name)


def test_every_rigid_variant_trims(g5, variants):
    """All 16 rigid configurations of docs/models.md#blade-parameter-variants and the geometric sweep build and trim to
    windmilling."""
    prop, settings = g5
    rigid = [v for v in variants.values() if "rigid" in v.blades]
    assert len(rigid) == 17 and "sweep_geometric_plus" in {v.name for v in rigid}
    for variant in rigid:
        p = variant.apply(prop, "rigid")
        trim = trim_rotor(case(p, settings, "rigid", "quasi-steady"))
        assert abs(trim.torque_Nm) <= settings.trim.tolerance * trim.torque_per_degree_Nm, variant.name


def test_self_checks_pass(g5_quasi_steady, g5_unsteady):
    for tm in (g5_quasi_steady, g5_unsteady):
        assert tm.linearity_error[0] < 0.01
        assert tm.isotropy_error[0] < 0.02


def test_unsteady_lag_shows(g5_quasi_steady, g5_unsteady):
    """The unsteady derivatives differ from the quasi-steady ones; the circulation lag
    gives a side force from pitch (Cyθ), which quasi-steady strip theory makes zero."""
    qs, us = g5_quasi_steady.derivatives(), g5_unsteady.derivatives()
    assert abs(qs["Cy_theta"][0]) < 1e-6 * abs(qs["Cz_theta"][0])
    assert abs(us["Cy_theta"][0]) > 0.05 * abs(us["Cz_theta"][0])
    for name in ("Cz_theta", "Cn_theta", "Cz_q", "Cn_q"):
        assert abs(us[name][0] / qs[name][0] - 1.0) > 0.02, name


def test_inertial_part_is_rigid_body_inertia(g5_quasi_steady):
    """H_inertial (the no-air identification) equals the rigid rotor's inertia and gyroscopic terms:
    F = mω²x, Mx = I_x ω² φ, My = I_d ω² θ − iω σ I_x Ω ψ, Mz = I_d ω² ψ + iω σ I_x Ω θ.
    The accelerations are second differences of the sampled motion, so ω² is exactly
    (2 − 2 cos ωΔt)/Δt² (0.03 % below ω² at 50 Hz)."""
    tm = g5_quasi_steady
    w = tm.omega_rad_s
    dt = tm.settings["timestep_s"]
    w2 = (2.0 - 2.0 * np.cos(w * dt)) / dt**2
    assert np.max(np.abs(w2[1:] / w[1:] ** 2 - 1.0)) < (w[-1] * dt) ** 2 / 12 * 1.01
    sigma = -1.0 if tm.rotation == "clockwise" else 1.0
    gyro = sigma * tm.polar_inertia_kg_m2 * tm.rotor_speed_rad_s[0]
    expected = np.zeros((len(w), 6, 6), complex)
    for i in range(3):
        expected[:, i, i] = tm.rotor_mass_kg * w2
    expected[:, 3, 3] = tm.polar_inertia_kg_m2 * w2
    expected[:, 4, 4] = expected[:, 5, 5] = tm.diametral_inertia_kg_m2 * w2
    expected[:, 4, 5] = -1j * w * gyro
    expected[:, 5, 4] = 1j * w * gyro
    scale = np.abs(expected).max(axis=0, keepdims=True)
    scale = np.where(scale > 0, scale, np.abs(expected).max())
    # What remains is the sampling of the 40-step pulse: the gyroscopic terms come out 0.9e-5 to
    # 1.1e-5 low at Δt = 2e-4 s and 0.07e-5 at Δt = 1e-4 s (it falls as Δt⁴).
    assert np.max(np.abs(tm.H_inertial[0] - expected) / scale) < 2e-5


def test_rotation_sense_mirrors_cross_coupling(g5, g5_unsteady):
    """Mirroring y → −y turns a clockwise rotor into a counterclockwise one: Fy, Mz, ψ and r change
    sign, so the cross-coupling derivatives flip and the direct ones stay."""
    prop, settings = g5
    ccw = replace(prop, rotation="counterclockwise")
    mirrored = identify(cases(ccw, settings, "rigid", "unsteady")).derivatives()
    cw = g5_unsteady.derivatives()
    flips = {"y": -1, "z": 1, "m": 1, "n": -1}
    wrt = {"theta": 1, "q": 1, "psi": -1, "r": -1}
    for name in ALL_DERIVATIVES:
        sign = flips[name[1]] * wrt[name.split("_", 1)[1]]
        assert mirrored[name][0] == pytest.approx(sign * cw[name][0], rel=1e-6, abs=1e-9), name


def test_record_length_and_parallel_runs_do_not_change_h(g5, g5_unsteady):
    """A twice longer record (the response has decayed) and two worker processes give the same H."""
    prop, settings = g5
    longer = identify(cases(prop, replace(settings, record_s=2 * settings.record_s), "rigid", "unsteady"))
    scale = np.abs(g5_unsteady.H).max()
    assert np.max(np.abs(longer.H - g5_unsteady.H)) < 1e-9 * scale
    parallel = identify(cases(prop, settings, "rigid", "unsteady"), jobs=2)
    np.testing.assert_array_equal(parallel.H, g5_unsteady.H)


def test_several_airspeeds_are_each_trimmed(g5):
    prop, settings = g5
    ops = [replace(prop.reference, airspeed_m_s=v) for v in (80.0, 142.0)]
    tm = identify(cases(prop, settings, "rigid", "quasi-steady", ops))
    # zero angle of attack at 75 % radius is not the trim at 80 m/s, but the trimmed torque is zero
    assert np.all(np.abs(tm.torque_Nm) < 1e-3)
    assert tm.collective_rad[0] < tm.collective_rad[1]
    fitted = fit_derivatives(tm)
    direct = strip_theory_derivatives(prop, ops[0], tm.collective_rad[0])
    for name in PITCH_DERIVATIVES:
        if abs(direct[name]) > 1e-3:
            assert fitted[name][0] == pytest.approx(direct[name], rel=0.01)


def test_three_bladed_rotor_at_low_airspeed_matches_direct_strip_theory():
    """A three-bladed rotor's second-order pulse response reaches its in-plane hub loads at 3/rev and
    so depends on the pulse's start azimuth; the mirrored pulse pair removes it.  X3 rigid at a
    quarter of its cruise speed (where that response is largest against the linear one: 0.7 % of
    Cz_θ, 27 % of the small pair Cy_θ / Cz_ψ from a single pulse) against the tests' direct strip
    theory to the same tolerance as G5, isotropic to 1e-6, and the even part reported by the
    linearity check."""
    from tmflutter.identify import mirrored_pulses
    from tmflutter.inputs.propeller import load_propeller
    prop, settings = checked(load_propeller("x3"))
    assert mirrored_pulses(prop)
    op = replace(prop.reference, airspeed_m_s=0.25 * prop.reference.airspeed_m_s)
    tm = identify(cases(prop, settings, "rigid", "quasi-steady", [op]))
    d = {k: v[0] for k, v in tm.derivatives().values.items()}
    direct = independent_strip_theory.derivatives(prop, op, tm.collective_rad[0])
    _assert_derivatives_agree(d, direct, rel=1e-4, floor=3e-5)
    assert tm.isotropy_error[0] < 1e-6
    assert 1e-4 < tm.linearity_error[0] < 0.05


@pytest.mark.slow
def test_an_identification_does_not_depend_on_the_kernel_cache(tmp_path):
    """The same identification in a process that compiles the kernels (numba's cache cold) and in
    one that loads them from the cache gives the same H to the bit — on a gimballed rotor, where the
    fastmath kernels once differed by 2e-7 of H between the two."""
    import os
    import subprocess
    import sys
    import numpy as np
    script = ("import sys, numpy as np\n"
              "from dataclasses import replace\n"
              "from tmflutter.inputs.case import load_cases\n"
              "from tmflutter.identify import identify\n"
              "cases = load_cases('g5_gimbal', aero_model='unsteady')\n"
              "cases = [replace(c, settings=replace(c.settings, record_s=0.5, df_hz=0.5)) for c in cases]\n"
              "np.save(sys.argv[1], identify(cases).H)\n")
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba"))
    for name in ("cold.npy", "warm.npy"):
        subprocess.run([sys.executable, "-c", script, str(tmp_path / name)], env=env, check=True)
    assert np.array_equal(np.load(tmp_path / "cold.npy"), np.load(tmp_path / "warm.npy"))
