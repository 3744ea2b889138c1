"""Direct time simulation on the pylon against the TM chain, and the modal identification it uses."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from tmflutter.analysis.pylon import find_f_stab, pylon_modes, vacuum_whirl_frequencies
from tmflutter.errors import InputError
from tmflutter.inputs.pylon import PylonModel
from tmflutter.model.trim import trim_rotor
from tmflutter.modal_fit import matrix_pencil, oscillatory_modes
from tmflutter.validation.timedomain import TransientSettings, stability_boundary, time_domain_modes

from support import ROOT, case, cases


def _two_mode_signal(modes, shapes, dt, n, noise, seed):
    """Two channels of damped oscillations 2 Re(R e^{pt}) with white noise of ``noise`` × RMS."""
    t = np.arange(n) * dt
    y = np.zeros((2, n))
    for (f, zeta), shape in zip(modes, shapes):
        w = 2 * math.pi * f
        p = -zeta * w + 1j * w * math.sqrt(1 - zeta**2)
        y += 2 * (np.asarray(shape)[:, None] * np.exp(p * t)[None, :]).real
    rng = np.random.default_rng(seed)
    return y + noise * np.sqrt(np.mean(y**2)) * rng.standard_normal(y.shape)


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("modes", [((6.5, 0.02), (9.8, -0.01)), ((4.2, -0.01), (5.9, 0.05)), ((12.0, 0.004), (14.1, 0.02))])
def test_matrix_pencil_recovers_two_noisy_modes(modes, seed):
    """frequencies to 1 %, damping ratios to 0.002, with white noise of 3 %
    of the signal's RMS on a 3.8 s record at 200 Hz (the time-domain runs' window).  Measured over
    20 seeds: ≤ 0.27 % and ≤ 0.0017.  (Beyond the bound: a mode growing 20-fold beside one that
    has decayed within a second, (4.2 Hz, −0.03) with (5.9 Hz, 0.08), misses by 0.018 at 3 % noise.)"""
    shapes = ([0.5, 0.5j], [0.4, -0.3j])  # circling one way, then the other
    y = _two_mode_signal(modes, shapes, 1 / 200, 760, 0.03, seed)
    fit = oscillatory_modes(matrix_pencil(y, 1 / 200, 12), 0.5, 40.0, 2)
    for k, (f, zeta) in enumerate(modes):
        assert fit.frequency_hz[k] == pytest.approx(f, rel=0.01)
        assert abs(fit.damping_ratio[k] - zeta) <= 0.002
    # the sense of circling of the residues: ψ leads θ by 90° in the first, lags in the second
    senses = np.sign(np.imag(fit.residues[1] * np.conj(-fit.residues[0])))
    assert senses[0] == -senses[1] != 0


def test_matrix_pencil_is_exact_without_noise():
    modes, shapes = ((3.0, 0.05), (7.0, -0.02)), ([1.0 + 0.2j, -0.3j], [0.1, 0.7 + 0.1j])
    y = _two_mode_signal(modes, shapes, 1 / 100, 400, 0.0, 0)
    fit = oscillatory_modes(matrix_pencil(y, 1 / 100, 10), 0.5, 40.0, 2)
    damped = [f * math.sqrt(1 - z**2) for f, z in modes]  # |Im p|/2π, the convention of every mode list
    np.testing.assert_allclose(fit.frequency_hz, damped, rtol=1e-9)
    np.testing.assert_allclose(fit.damping_ratio, [0.05, -0.02], atol=1e-9)
    np.testing.assert_allclose(fit.residues, np.array(shapes).T, atol=1e-7)
    assert fit.residual < 1e-8
    np.testing.assert_allclose(fit.reconstruct(np.arange(400) / 100), y, atol=1e-7)


def test_matrix_pencil_bad_input():
    with pytest.raises(InputError, match="order < L"):
        matrix_pencil(np.zeros((2, 10)), 0.01, 8)
    y = np.ones((1, 100))
    y[0, 5] = np.nan
    with pytest.raises(InputError, match="non-finite"):
        matrix_pencil(y, 0.01, 4)


@pytest.fixture(scope="module")
def rigid_cases(g5):
    """Rigid G5 at the reference point, both aerodynamic models: trim and identified H."""
    from tmflutter.identify import identify
    prop, settings = g5
    out = {}
    for aero in ("quasi-steady", "unsteady"):
        out[aero] = (trim_rotor(case(prop, settings, "rigid", aero)),
                     identify(cases(prop, settings, "rigid", aero)))
    return out


@pytest.mark.parametrize("f_hz", [3.0, 9.0, 15.0])
def test_without_air_the_whirl_modes_are_the_gyroscopic_closed_form(g5, rigid_cases, f_hz):
    prop, settings = g5
    trim, tm = rigid_cases["unsteady"]
    pylon = PylonModel()
    m = time_domain_modes(case(prop, settings, "rigid", "unsteady"), pylon, f_hz, f_hz, trim=trim, air=False)
    exact = vacuum_whirl_frequencies(pylon, tm, pylon.stiffness(f_hz, f_hz)) / (2 * math.pi)
    np.testing.assert_allclose(m.frequency_hz, exact, rtol=1e-4)
    # first-order integration of the gyroscopic coupling: ±1.3e-4 at the default 5e-5 s step
    assert np.max(np.abs(m.damping_ratio)) < 2e-4
    assert list(m.whirl) == ["backward", "forward"]


@pytest.mark.parametrize("aero", ["quasi-steady", "unsteady"])
@pytest.mark.parametrize("where", [0.6, 1.0, 1.4])
def test_time_domain_agrees_with_the_tm_prediction(g5, rigid_cases, aero, where):
    """well below, at and above ω_stab, each whirl mode's damping ratio to
    0.005 and frequency to 2 % (measured: 1.5e-4 and 0.01 %)."""
    prop, settings = g5
    trim, tm = rigid_cases[aero]
    pylon = PylonModel()
    f = where * find_f_stab(tm, pylon).f_stab_hz
    m = time_domain_modes(case(prop, settings, "rigid", aero), pylon, f, f, trim=trim)
    prediction = pylon_modes(tm, pylon, np.array([f]), np.array([f])).to_dict((0,))["modes"]
    assert [p["whirl"] for p in prediction] == list(m.whirl) == ["backward", "forward"]
    for k, p in enumerate(prediction):
        assert m.frequency_hz[k] == pytest.approx(p["frequency_hz"], rel=0.02)
        assert abs(m.damping_ratio[k] - p["damping_ratio"]) <= 0.005
        assert abs(m.damping_ratio[k] - p["damping_ratio"]) <= 5e-4  # the regression value, 3× what we see
    if where == 1.0:  # the vertex is the boundary: the backward whirl is neutral there
        assert abs(m.damping_ratio[0]) < 5e-4


@pytest.mark.parametrize("aero", ["quasi-steady", "unsteady"])
def test_time_domain_stability_boundary_matches_omega_stab(g5, rigid_cases, aero):
    """(rigid) bisection on the least-damped mode's sign in the time domain."""
    prop, settings = g5
    trim, tm = rigid_cases[aero]
    pylon = PylonModel()
    f_tm = find_f_stab(tm, pylon).f_stab_hz
    f_td = stability_boundary(case(prop, settings, "rigid", aero), pylon, 0.9 * f_tm, 1.1 * f_tm, rel_tol=1e-3,
                              trim=trim)
    assert f_td == pytest.approx(f_tm, rel=0.02)
    # measured −0.64 % (QS) and −0.61 % (unsteady): the integrator's +1.3e-4 on the backward whirl's
    # damping over the flat damping slope at the vertex (0.002 per Hz); it halves with the step
    # (test_time_domain_boundary_converges_to_omega_stab)
    assert f_td == pytest.approx(f_tm, rel=0.01)


@pytest.mark.slow
@pytest.mark.parametrize("aero", ["quasi-steady", "unsteady"])
def test_time_domain_boundary_converges_to_omega_stab(g5, rigid_cases, aero):
    """The time-domain boundary is first order in the time step; extrapolated to Δt → 0 from
    5e-5 s and 2.5e-5 s it meets the TM vertex to 0.02 % (measured), asserted to 0.2 %."""
    prop, settings = g5
    trim, tm = rigid_cases[aero]
    pylon = PylonModel()
    f_tm = find_f_stab(tm, pylon).f_stab_hz
    f = [stability_boundary(case(prop, settings, "rigid", aero), pylon, 0.9 * f_tm, 1.1 * f_tm, rel_tol=5e-4,
                            transient=TransientSettings(timestep_s=dt), trim=trim) for dt in (5e-5, 2.5e-5)]
    assert abs(f[1] - f_tm) < 0.6 * abs(f[0] - f_tm)      # the error halves with the step ...
    assert 2 * f[1] - f[0] == pytest.approx(f_tm, rel=2e-3)  # ... and extrapolates to the TM vertex


@pytest.mark.slow
@pytest.mark.parametrize("aero", ["quasi-steady", "unsteady"])
def test_elastic_time_domain_boundary_matches_omega_stab(g5, aero):
    from tmflutter.identify import identify
    prop, settings = g5
    pylon = PylonModel()
    tm = identify(cases(prop, settings, "elastic", aero), jobs=2)
    trim = trim_rotor(case(prop, settings, "elastic", aero))
    f_tm = find_f_stab(tm, pylon).f_stab_hz
    f_td = stability_boundary(case(prop, settings, "elastic", aero), pylon, 0.9 * f_tm, 1.1 * f_tm, rel_tol=2e-3,
                              trim=trim)
    assert f_td == pytest.approx(f_tm, rel=0.02)


def test_pylon_lighter_than_its_rotor_is_refused(g5):
    prop, settings = g5
    with pytest.raises(InputError, match="must exceed the rotor's own inertia"):
        time_domain_modes(case(prop, settings, "rigid", "quasi-steady"),
                          PylonModel(pitch_inertia_kg_m2=50.0, yaw_inertia_kg_m2=50.0), 5.0, 5.0)


@pytest.mark.parametrize("kwargs, message", [({"initial_pitch_rad": 0.1}, "must be small"),
                                             ({"timestep_s": 2e-4}, "at most 1e-4"),
                                             ({"settle_s": 3.0}, "more than twice the settling time")])
def test_bad_transient_settings(kwargs, message):
    with pytest.raises(InputError, match=message):
        TransientSettings(**kwargs)


def _cli(*argv):
    return subprocess.run([sys.executable, "-m", "tmflutter.cli", "timedomain", "propeller_models/g5.toml", *argv],
                          capture_output=True, text=True, cwd=ROOT)


def test_timedomain_command_json_next_to_the_tm_prediction(tmp_path):
    proc = _cli("--f-pitch", "6", "--f-yaw", "8", "--aero", "quasi-steady", "--json", "--quiet",
                "--plot", str(tmp_path / "t.png"))
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert {"frequency_hz", "damping_ratio", "whirl", "label"} <= set(out["modes"][0])  # docs/cli.md mode list
    for m, p in zip(out["modes"], out["tm_prediction"]["modes"]):
        assert m["whirl"] == p["whirl"] and abs(m["damping_ratio"] - p["damping_ratio"]) < 5e-4
    assert (tmp_path / "t.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("argv, message", [((), "give --f-pitch and --f-yaw"),
                                           (("--f-pitch", "5"), "give --f-pitch and --f-yaw"),
                                           (("--sweep", "5", "9", "3", "--f-pitch", "5"), "leave out --f-pitch"),
                                           (("--sweep", "9", "5", "3"), "0 < F_MIN < F_MAX"),
                                           (("--f-pitch", "-5", "--f-yaw", "5"), "must be positive")])
def test_timedomain_bad_arguments(argv, message):
    proc = _cli(*argv)
    assert proc.returncode == 2 and message in proc.stderr and len(proc.stderr.strip().splitlines()) == 1, proc.stderr


def test_transfer_matrix_of_another_configuration_is_refused(tmp_path, g5_quasi_steady):
    from tmflutter.io.hdf5 import write_transfer_matrix
    path = tmp_path / "qs.h5"
    write_transfer_matrix(path, g5_quasi_steady)
    proc = _cli("--f-pitch", "5", "--f-yaw", "5", "--aero", "unsteady", "--transfer-matrix", str(path))
    assert proc.returncode == 2 and "holds g5/nominal/rigid/quasi-steady" in proc.stderr, proc.stderr


@pytest.mark.slow
@pytest.mark.parametrize("hub", ["g5_articulated", "g5_gimbal"])
def test_flapping_hubs_in_the_time_domain_agree_with_the_tm_prediction(hub):
    """the rotor on the pylon with its hinges free, at the vertex and at 2.5 and
    4 times it: each whirl mode within 0.005 in damping ratio and 2 % in frequency of the TM
    prediction, the same whirl direction.  The time domain runs at 1.25e-5 s: the flap's explicit
    aerodynamic damping makes it first order in the step (the critical ζ −0.017 at 5e-5 s,
    −0.021 at 1.25e-5 s, against −0.021 of the TM prediction extrapolated in its step at the
    2e-4 s identification's vertex).  A mode damped beyond ζ = 0.2 (the backward whirl at the vertex,
    ζ ≈ 0.5) is compared by direction only: p-k evaluates H at the root's frequency, not at the
    root, and a strongly frequency-dependent H places a far-damped root 3 % and 0.03 off."""
    from tmflutter.identify import identify
    from tmflutter.inputs.propeller import load_propeller
    prop, settings = load_propeller(hub)
    c = case(prop, settings, "rigid", "unsteady")
    tm = identify(c)
    trim = trim_rotor(c)
    pylon = PylonModel()
    f_stab = find_f_stab(tm, pylon).f_stab_hz
    for where in (1.0, 2.5, 4.0):
        f = where * f_stab
        m = time_domain_modes(c, pylon, f, f, TransientSettings(timestep_s=1.25e-5), trim=trim)
        prediction = pylon_modes(tm, pylon, np.array([f]), np.array([f])).to_dict((0,))["modes"]
        assert [p["whirl"] for p in prediction] == list(m.whirl) == ["backward", "forward"]
        for k, p in enumerate(prediction):
            if p["damping_ratio"] > 0.2:
                assert m.damping_ratio[k] > 0.2
                continue
            assert m.frequency_hz[k] == pytest.approx(p["frequency_hz"], rel=0.02), (where, k)
            assert abs(m.damping_ratio[k] - p["damping_ratio"]) <= 0.005, (where, k)
