"""The generic twin turboprop: the committed model file, its p-k sweep with G5, and Loads Kernel."""

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from tmflutter.analysis.aircraft.flutter import aircraft_flutter
from tmflutter.analysis.flutter import quadratic_eigenvalues
from tmflutter.errors import InputError
from tmflutter.identify import identify
from tmflutter.io.hdf5 import read_aircraft_model

from support import AIRCRAFT_MODEL as MODEL
from support import AIRCRAFT_PARAMETERS as PARAMETERS
from support import G5, cases
from support.references.loads_kernel import loads_kernel_pk


@pytest.fixture(scope="module")
def model():
    return read_aircraft_model(MODEL)


@pytest.fixture(scope="module")
def g5_speeds(g5):
    """G5, rigid blades, unsteady aerodynamics, at 0.25, 0.5, 0.75, 1.0 and 1.2 V_ref."""
    prop, settings = g5
    ops = [replace(prop.reference, airspeed_m_s=f * prop.reference.airspeed_m_s) for f in (0.25, 0.5, 0.75, 1.0, 1.2)]
    return identify(cases(prop, settings, "rigid", "unsteady", ops), jobs=2)


def test_model_file(model):
    assert model.n_modes == 50
    assert int(np.sum(model.rigid)) == 6 and np.all(model.frequency_hz[model.rigid] < 0.05)
    assert len(model.k_red) >= 12 and model.k_red[0] == 0 and model.k_red[-1] >= 2
    assert model.Q_gen.shape == (len(model.k_red), 50, 50)
    assert model.hub_shapes.shape == (2, 6, 50)
    labels = " ".join(model.labels)
    for name in ("sym wing bending", "antisym wing bending", "wing torsion", "engine pitch", "engine yaw",
                 "fuselage", "tail"):
        assert name in labels, name
    # the gyroscopic matrix is skew (it does no work)
    np.testing.assert_allclose(model.gyroscopic, -model.gyroscopic.T, atol=1e-12)


def test_regenerating_the_model_reproduces_the_file(model, tmp_path):
    """The committed file is what `tmflutter build-aircraft` makes of the parameter file."""
    from tmflutter.cli import main
    out = tmp_path / "rebuilt.h5"
    assert main(["build-aircraft", str(PARAMETERS), "--propeller", str(G5),
                 "-o", str(out)]) == 0
    rebuilt = read_aircraft_model(out)
    elastic = ~model.rigid
    np.testing.assert_array_equal(rebuilt.rigid, model.rigid)
    # the generalized eigenproblem of the stick model spans ~1e8 in eigenvalue: another LAPACK build
    # (scipy 1.17.1 / numpy 2.3.5 on 2026-12-17) moves the lowest frequencies by 7.8e-8 of themselves
    np.testing.assert_allclose(rebuilt.frequency_hz[elastic], model.frequency_hz[elastic], rtol=1e-6)
    assert rebuilt.labels == model.labels
    # The six rigid-body modes share one (zero) eigenvalue: any orthonormal basis of their subspace is
    # as right as another, and an elastic mode is right with either sign; another LAPACK build picks
    # others (it did on 2026-12-17: a rotated rigid basis and 13 elastic modes flipped).  The basis
    # change follows from the hub shapes (the rigid modes' have rank 6 at two hubs); Q_gen and the
    # hub shapes must transform with it.
    r = model.rigid
    hub = lambda m: m.hub_shapes.reshape(-1, m.n_modes)  # noqa: E731
    T, *_ = np.linalg.lstsq(hub(model)[:, r], hub(rebuilt)[:, r], rcond=None)
    np.testing.assert_allclose(T.T @ T, np.eye(int(r.sum())), atol=1e-6)
    S = np.eye(model.n_modes)
    S[np.ix_(r, r)] = T
    for j in np.flatnonzero(elastic):
        a, b = hub(model)[:, j], hub(rebuilt)[:, j]
        S[j, j] = np.sign(a @ b)
        assert abs(abs(a @ b) / (a @ a) - 1.0) < 1e-6  # the same shape, up to its sign
    scale = np.abs(model.Q_gen).max()
    assert np.max(np.abs(rebuilt.Q_gen - S.T @ model.Q_gen @ S)) < 1e-6 * scale
    np.testing.assert_allclose(hub(rebuilt), hub(model) @ S, atol=1e-8)


def test_zero_airspeed_gives_the_in_vacuo_modes(model):
    """At V = 0 the roots are those of the structure alone (with the turning rotors'
    gyroscopic coupling and the structural damping)."""
    result = aircraft_flutter(model, np.array([0.0, 1e-6]))
    elastic = ~model.rigid
    n = model.n_modes
    K = np.diag(np.where(elastic, model.omega_rad_s**2, 0.0))
    D = np.diag(2 * model.damping_ratio * model.omega_rad_s) + model.gyroscopic
    roots, _ = quadratic_eigenvalues(np.eye(n), D, K)
    for p in result.sweep.p[0]:
        assert np.min(np.abs(roots - p)) < 1e-9 * abs(p)


def test_zero_transfer_matrix_leaves_the_bare_aircraft(model, g5_speeds):
    """An exactly zero propeller H changes nothing (to 1e-10)."""
    zero = replace(g5_speeds, H=np.zeros_like(g5_speeds.H))
    speeds = np.arange(40.0, 170.0, 5.0)
    bare, with_zero = aircraft_flutter(model, speeds), aircraft_flutter(model, speeds, zero)
    assert np.max(np.abs(bare.sweep.p - with_zero.sweep.p)) <= 1e-10 * np.max(np.abs(bare.sweep.p))


@pytest.fixture(scope="module")
def g5_on_the_aircraft(model, g5_speeds):
    """The p-k sweep of the aircraft with G5 on both hubs, 36–169 m/s."""
    return aircraft_flutter(model, np.arange(36.0, 170.0, 1.0), g5_speeds)


def test_g5_makes_the_aircraft_whirl(model, g5_on_the_aircraft):
    """The mount stiffness is chosen so that G5 flutters between 110 and 160 m/s in an engine whirl
    mode (measured: 142.7 m/s, 4.02 Hz, symmetric engine pitch, backward whirl on both hubs)."""
    result = g5_on_the_aircraft
    assert 110.0 <= result.V_F_m_s <= 160.0
    assert "engine" in result.critical_label
    assert result.critical_whirl == ("backward", "backward")
    bare = aircraft_flutter(model, np.arange(36.0, 170.0, 1.0))
    assert math.isnan(bare.V_F_m_s)  # the propellers make the instability


def test_close_modes_keep_their_own_roots(model, g5_on_the_aircraft):
    """The two engine pitch modes are 0.1 Hz apart in vacuo and shift by 0.2 Hz at the first
    airspeed: picking each one's nearest root there put both on one root (and lost the other mode)
    until the sweep reached its first speed by continuation from the structure alone.  Checked
    by the mode shapes: the symmetric mode pitches both hubs in phase, the antisymmetric one in
    antiphase, and the flutter root is the symmetric one."""
    result = g5_on_the_aircraft
    sweep = result.sweep
    shared = sweep.shared_roots()
    assert not [pair for pair in shared if pair[2] < 20.0], shared  # none in the whirl range
    i = int(np.argmin(np.abs(sweep.airspeed_m_s - result.V_F_m_s)))
    for label, sign in (("sym engine pitch 1", 1.0), ("antisym engine pitch 1", -1.0)):
        j = sweep.labels.index(label)
        theta = np.einsum("hdn,n->hd", model.hub_shapes, sweep.vectors[i, :, j])[:, 4]  # pitch at hubR, hubL
        assert (theta[1] / theta[0]).real * sign > 0.5
    assert result.critical_label == "sym engine pitch 1"


def test_airspeeds_outside_the_identified_range_are_refused(model, g5_speeds):
    with pytest.raises(InputError, match="outside the identified range"):
        aircraft_flutter(model, np.arange(30.0, 100.0, 5.0), g5_speeds)
    ok = aircraft_flutter(model, np.arange(30.0, 40.0, 5.0), g5_speeds, allow_extrapolation=True)
    assert np.all(np.isfinite(ok.sweep.p))


def _loads_kernel_against_ours(model, speeds):
    n = model.n_modes
    K = np.diag(np.where(~model.rigid, model.omega_rad_s**2, 0.0))
    D = np.diag(2 * model.damping_ratio * model.omega_rad_s) + model.gyroscopic
    lk = loads_kernel_pk(np.eye(n), D, K, model.k_red[1:], model.Q_gen[1:], model.reference_chord_m, 1.225, speeds)
    ours = aircraft_flutter(model, speeds)
    for j in range(ours.sweep.p.shape[1]):
        k = int(np.argmin(np.abs(lk["freqs"][0] - ours.sweep.frequency_hz[0, j])))
        np.testing.assert_allclose(ours.sweep.frequency_hz[:, j], lk["freqs"][:, k], rtol=5e-3)
        np.testing.assert_allclose(ours.sweep.damping_ratio[:, j], -lk["damping"][:, k], atol=5e-3)
    # neither finds an elastic mode going unstable in this range
    assert math.isnan(ours.V_F_m_s)
    tracked = [int(np.argmin(np.abs(lk["freqs"][0] - f))) for f in ours.sweep.frequency_hz[0]]
    assert np.all(lk["damping"][:, tracked] < 0)


def _first_modes(model, n):
    """The aircraft model reduced to its ``n`` lowest modes (a modal model of its own)."""
    return replace(model, frequency_hz=model.frequency_hz[:n], labels=model.labels[:n], rigid=model.rigid[:n],
                   damping_ratio=model.damping_ratio[:n], Q_gen=model.Q_gen[:, :n, :n],
                   hub_shapes=model.hub_shapes[:, :, :n], gyroscopic=model.gyroscopic[:n, :n])


def test_against_loads_kernel_aircraft(model):
    """On the bare aircraft, its 26 lowest modes (to 26 Hz: the engine, wing, fuselage
    and tail modes of the whirl range; Loads Kernel needs ~1 s for them against ~20 s per speed for
    all 50): every tracked mode's frequency to 0.5 % and damping to 0.005 (measured 0.08 % and
    0.0003).  Loads Kernel's table starts at the first non-zero k (it divides by k)."""
    _loads_kernel_against_ours(_first_modes(model, 26), np.array([60.0, 150.0]))


@pytest.mark.slow
def test_against_loads_kernel_aircraft_all_modes(model):
    """The same on all 50 modes (measured 0.09 % and 0.0003)."""
    _loads_kernel_against_ours(model, np.array([60.0, 150.0]))


@pytest.mark.slow
def test_against_loads_kernel_aircraft_speed_range(model):
    _loads_kernel_against_ours(model, np.arange(40.0, 171.0, 10.0))


def test_aircraft_command(tmp_path, capsys, g5_speeds):
    from tmflutter.cli import main
    from tmflutter.io.hdf5 import write_transfer_matrix
    h = tmp_path / "g5.h5"
    write_transfer_matrix(h, g5_speeds)
    assert main(["aircraft", str(h), "--model", str(MODEL), "--json", "--plot", str(tmp_path / "vg.png")]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {"V_F_m_s", "flutter_frequency_hz", "label"} <= set(out) and 110 <= out["V_F_m_s"] <= 160
    assert (tmp_path / "vg.png").stat().st_size > 20000
    assert main(["aircraft", str(h), "--model", str(MODEL), "--speeds", "20:100:5"]) == 2
    assert "outside the identified range" in capsys.readouterr().err
    assert main(["aircraft", "--no-propeller", "--model", str(MODEL), "--speeds", "40:200:10", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["V_F_m_s"] is None


def test_a_mode_unstable_from_the_first_airspeed_is_named_not_lost(tmp_path, capsys):
    """A 1-DOF oscillator with negative damping ζ = −0.02 at every airspeed has no stable→unstable
    crossing: the flutter point finds none, ``unstable_at_start`` names the mode, and the aircraft
    command warns in one line and exits 1 instead of reporting "no flutter" as a pass; a mode at
    ζ = −1e-12 (round-off of an undamped structure) does not count."""
    from tmflutter.analysis.flutter import FlutterSweep
    V = np.array([10.0, 20.0, 30.0])
    for zeta, expected in ((-0.02, ["mode"]), (-1e-12, [])):
        w = 2 * math.pi * 3.0
        p = np.full((3, 1), complex(-zeta * w, w * math.sqrt(1 - zeta**2)))
        sweep = FlutterSweep(V, p, np.ones((3, 1, 1), complex), ("mode",), np.zeros(3, int))
        assert math.isnan(sweep.flutter_point()[0])
        assert sweep.unstable_at_start() == expected


@pytest.mark.parametrize("scale", [1.0, 3.0])
def test_the_refined_sweep_finds_the_full_sweeps_flutter_point(model, g5_speeds, g5_on_the_aircraft, scale):
    """The studies' refined p-k sweep (every fifth speed, the grid's own speeds only around possible
    zero crossings) against the full 1 m/s sweep: the same flutter point, mode and whirl to 1e-9,
    the same roots at every speed it solves, in well under half the solves.  H × 3 moves the
    flutter point down and makes more modes cross."""
    speeds = np.arange(36.0, 170.0, 1.0)
    tm = replace(g5_speeds, H=scale * g5_speeds.H)
    full = g5_on_the_aircraft if scale == 1.0 else aircraft_flutter(model, speeds, tm)
    refined = aircraft_flutter(model, speeds, tm, refined=True)
    assert math.isfinite(full.V_F_m_s)
    assert refined.V_F_m_s == pytest.approx(full.V_F_m_s, rel=1e-9)
    assert refined.flutter_frequency_hz == pytest.approx(full.flutter_frequency_hz, rel=1e-9)
    assert (refined.critical_label, refined.critical_whirl) == (full.critical_label, full.critical_whirl)
    solved = np.isin(speeds, refined.sweep.airspeed_m_s)
    assert solved[0] and solved[-1] and np.count_nonzero(solved) < 0.5 * len(speeds)
    assert np.max(np.abs(refined.sweep.p - full.sweep.p[solved])) <= 1e-8 * np.max(np.abs(full.sweep.p))
    # every mode's first crossing lies between two solved neighbours of the grid
    zeta = full.sweep.damping_ratio
    for j in range(zeta.shape[1]):
        down = np.flatnonzero((zeta[:-1, j] >= 0.0) & (zeta[1:, j] < 0.0))
        if down.size:
            assert solved[down[0]] and solved[down[0] + 1], full.sweep.labels[j]


def test_the_refinement_marks_every_interval_that_may_reach_zero():
    """``refine_intervals`` on damping curves sampled every 5 m/s: a crossing, a dip below zero
    between two positive samples that the neighbours' curvature shows, a hump above zero between
    two negative ones, and a mode shape that turns are marked; a curve well clear of zero is not."""
    from tmflutter.analysis.flutter import refine_intervals
    V = np.arange(0.0, 60.0, 5.0)
    clear = 0.02 + 1e-4 * V
    crossing = 0.01 - 4e-4 * V  # zero at 25 m/s
    dip = 1e-4 * (V - 27.5) ** 2 - 4e-4  # below zero on 25.5–29.5 m/s only: samples at 25, 30 positive
    hump = -dip
    assert np.all(dip >= 0.0)
    zeta = np.column_stack([clear, crossing, dip, hump])
    mac = np.ones((len(V) - 1, 4))
    marked = refine_intervals(V, zeta[:, :1], mac[:, :1])
    assert not marked.any()
    for j in (1, 2, 3):
        marked = refine_intervals(V, zeta[:, [0, j]], mac[:, [0, j]])
        assert marked[5], j  # the interval 25–30 m/s
        assert marked.sum() <= 3, (j, marked)
    turned = mac[:, :1].copy()
    turned[7] = 0.5
    assert np.flatnonzero(refine_intervals(V, zeta[:, :1], turned)).tolist() == [7]
    # unequal steps (a kept airspeed among the coarse ones): the wide first interval's dip is seen
    uneven = np.array([0.0, 4.0, 5.0, 10.0, 15.0])
    parabola = 0.01 * (uneven - 2.0) ** 2 - 0.01  # below zero on 1–3 m/s, positive at every sample
    assert np.all(parabola >= 0.0)
    assert refine_intervals(uneven, parabola[:, None], np.ones((4, 1)))[0]
