"""The 2-DOF pylon model: p-k against direct solutions and closed forms, ω_stab and its convergence."""

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from tmflutter.analysis.flutter import quadratic_eigenvalues
from tmflutter.analysis.pylon import (find_f_stab, generalized_aero, gyroscopic, hub_motion, pylon_modes,
                                      stability_map)
from tmflutter.identify import identify
from tmflutter.inputs.pylon import PylonModel

from support import ROOT, cases


def quasi_steady_copy(tm):
    """The same file with H replaced by its exact linear fit H0 + iωH1 (frequency-independent parts)."""
    d = tm.derivatives()
    w = tm.omega_rad_s[None, :, None, None]
    return replace(tm, H=d.H0[:, None] + 1j * w * d.H1[:, None])


def test_shipped_pylon_file_is_spec(g5):
    assert PylonModel.from_toml(ROOT / "aircraft" / "pylon.toml") == PylonModel()
    m = PylonModel()
    assert (m.pivot_distance_m, m.pitch_inertia_kg_m2, m.yaw_inertia_kg_m2, m.damping_ratio) == (1.0, 200.0, 200.0, 0.0)
    assert m.grid.n_points >= 100 and (m.grid.f_min_hz, m.grid.f_max_hz) == (0.5, 20.0)


@pytest.mark.parametrize("damping", [0.0, 0.3])
@pytest.mark.parametrize("f_pitch, f_yaw", [(3.0, 3.0), (5.0, 5.0), (8.0, 6.0), (12.0, 15.0), (1.0, 10.0),
                                            (2.05, 5.0), (1.87, 5.0), (3.73, 1.87)])
def test_pk_equals_direct_quadratic_solution_for_quasi_steady_loads(g5_unsteady, f_pitch, f_yaw, damping):
    """Loads linear in motion and rate make every root of
    p² M + p (C + G − Q1) + (K − Q0) = 0 a p-k root; the two tracked modes must be two distinct ones
    of them, converged — also damped, anisotropic and next to the divergence boundary."""
    tm = quasi_steady_copy(g5_unsteady)
    model = PylonModel(damping_ratio=damping)
    modes = pylon_modes(tm, model, np.array([f_pitch]), np.array([f_yaw]))
    T = hub_motion(model.pivot_distance_m)
    d = tm.derivatives()
    Q0, Q1 = T.T @ d.H0[0] @ T, T.T @ d.H1[0] @ T
    K = model.stiffness(f_pitch, f_yaw)
    roots, _ = quadratic_eigenvalues(model.inertia, model.damping(K) + gyroscopic(tm) - Q1, K - Q0)
    tracked = modes.result.p[0]
    assert np.all(modes.result.converged)
    matched = [int(np.argmin(np.abs(roots - p))) for p in tracked]
    assert matched[0] != matched[1]
    for p, k in zip(tracked, matched):
        assert abs(roots[k] - p) < 1e-6 * abs(p)
    # the stability verdict is that of the direct roots
    unstable = np.any(roots.real > 1e-9 * np.abs(roots))
    assert bool(modes.unstable[0]) == bool(unstable)


def test_without_air_the_gyroscopic_whirl_frequencies(g5_unsteady):
    """Isotropic supports, no air: ω = (±I_xΩ + √((I_xΩ)² + 4IK))/(2I), forward above
    backward, undamped."""
    tm = g5_unsteady
    model = PylonModel()
    h = tm.polar_inertia_kg_m2 * tm.rotor_speed_rad_s[0]
    for f in (2.0, 7.0, 15.0):
        K = model.pitch_inertia_kg_m2 * (2 * math.pi * f) ** 2
        I = model.pitch_inertia_kg_m2
        forward = (h + math.sqrt(h * h + 4 * I * K)) / (2 * I) / (2 * math.pi)
        backward = (-h + math.sqrt(h * h + 4 * I * K)) / (2 * I) / (2 * math.pi)
        modes = pylon_modes(tm, model, np.array([f]), np.array([f]), aero=False)
        r = modes.result
        order = np.argsort(r.frequency_hz[0])
        assert r.frequency_hz[0][order] == pytest.approx([backward, forward], rel=1e-9)
        assert list(modes.whirl[0][order]) == ["backward", "forward"]
        assert np.max(np.abs(r.damping_ratio)) < 1e-9


def _synthetic_derivatives(rng):
    names = ["y", "z", "m", "n"]
    return {f"C{r}_{w}": rng.normal() for r in names for w in ("theta", "psi", "q", "r")}


def test_generalized_aerodynamics_match_the_pivot_formulas(g5_unsteady):
    """From propeller derivatives to pivot moments.  H is built from the derivatives
    (hub translations as flow angles: ż acts like θ = ż/V, ẏ like ψ = −ẏ/V); Tᵀ H T must equal the
    textbook pivot matrices, written out by hand with θ_eff = θ − aθ̇/V, ψ_eff = ψ − aψ̇/V:
        M_θ = q∞S [D (Cmθ θ_eff + Cmψ ψ_eff + (Cmq θ̇ + Cmr ψ̇) R/V) − a (Czθ θ_eff + … )]
        M_ψ = q∞S [D (Cnθ θ_eff + …) + a (Cyθ θ_eff + …)]."""
    rng = np.random.default_rng(3)
    C = _synthetic_derivatives(rng)
    V, rho, R, a = 120.0, 1.1, 1.5, 1.3
    qS, D = 0.5 * rho * V**2 * math.pi * R**2, 2 * R
    rows = {"y": (1, qS), "z": (2, qS), "m": (4, qS * D), "n": (5, qS * D)}
    w = np.linspace(0.0, 2 * math.pi * 30, 61)
    H = np.zeros((1, len(w), 6, 6), complex)
    for r, (i, norm) in rows.items():
        H[0, :, i, 4] = norm * (C[f"C{r}_theta"] + 1j * w * C[f"C{r}_q"] * R / V)
        H[0, :, i, 5] = norm * (C[f"C{r}_psi"] + 1j * w * C[f"C{r}_r"] * R / V)
        H[0, :, i, 2] = norm * 1j * w * C[f"C{r}_theta"] / V
        H[0, :, i, 1] = -norm * 1j * w * C[f"C{r}_psi"] / V
    tm = replace(g5_unsteady, H=H, H_inertial=np.zeros_like(H), omega_rad_s=w, airspeed_m_s=np.array([V]),
                 density_kg_m3=np.array([rho]))
    Q = generalized_aero(tm, a).values  # (n_freq, 2, 2)

    def pivot(moment, force, sign):
        stiff = np.array([qS * (D * C[f"C{moment}_{x}"] + sign * a * C[f"C{force}_{x}"]) for x in ("theta", "psi")])
        rate = np.array([qS * (D * (C[f"C{moment}_{x}"] * R / V - C[f"C{moment}_{y}"] * a / V)
                               + sign * a * (C[f"C{force}_{x}"] * R / V - C[f"C{force}_{y}"] * a / V))
                         for x, y in (("q", "theta"), ("r", "psi"))])
        return stiff, rate

    for row, (moment, force, sign) in enumerate((("m", "z", -1.0), ("n", "y", 1.0))):
        stiff, rate = pivot(moment, force, sign)
        expected = stiff[None, :] + 1j * w[:, None] * rate[None, :]
        scale = np.abs(expected).max()
        assert np.max(np.abs(Q[:, row, :] - expected)) < 1e-8 * scale


def test_static_divergence_boundary_is_the_aerodynamic_stiffness(g5_unsteady):
    """With a stiff yaw support the pitch support diverges below K_θ = Re Q_θθ(0) (the propeller's
    destabilizing stiffness M_θ/θ = q∞S(D Cmθ − a Czθ)), to the coupling with the stiff yaw spring."""
    tm = g5_unsteady
    model = PylonModel()
    Q0 = generalized_aero(tm, model.pivot_distance_m).stiffness_part(np.array(0.0))
    f_div = math.sqrt(Q0[0, 0] / model.pitch_inertia_kg_m2) / (2 * math.pi)
    f = np.array([0.97 * f_div, 1.03 * f_div])
    modes = pylon_modes(tm, model, f, np.array([40.0, 40.0]))
    assert list(modes.divergent) == [True, False]
    assert 1.5 < f_div < 3.0


def test_f_stab_is_grid_independent(g5, g5_unsteady):
    """Ω_stab moves < 0.1 % when the map grid or the frequency table of H is refined."""
    prop, settings = g5
    model = PylonModel()
    base = find_f_stab(g5_unsteady, model)
    assert base.critical_whirl == "backward"
    for n in (100, 400):
        other = find_f_stab(g5_unsteady, replace(model, grid=replace(model.grid, n_points=n)))
        assert abs(other.f_stab_hz / base.f_stab_hz - 1) < 1e-3
    coarse_table = replace(g5_unsteady, omega_rad_s=g5_unsteady.omega_rad_s[::2], H=g5_unsteady.H[:, ::2],
                           H_inertial=g5_unsteady.H_inertial[:, ::2])
    assert abs(find_f_stab(coarse_table, model).f_stab_hz / base.f_stab_hz - 1) < 1e-3
    finer = identify(cases(prop, replace(settings, df_hz=0.125), "rigid", "unsteady"))
    assert abs(find_f_stab(finer, model).f_stab_hz / base.f_stab_hz - 1) < 1e-3


def test_zero_transfer_matrix_is_neutrally_stable(g5_unsteady):
    """With H = 0 the undamped gyroscopic pylon is neutrally stable everywhere: no flutter, no
    divergence, no vertex (rounding must not read as instability)."""
    zero = replace(g5_unsteady, H=np.zeros_like(g5_unsteady.H))
    smap = stability_map(zero, replace(PylonModel(), grid=replace(PylonModel().grid, n_points=60)))
    assert not np.any(smap.flutter) and not np.any(smap.divergence)
    assert math.isnan(smap.f_stab_hz) and smap.to_dict()["omega_stab_rad_s"] is None
    assert np.max(np.abs(smap.damping_ratio)) < 1e-9


def test_modes_above_the_table_are_refused(g5_unsteady):
    from tmflutter.errors import InputError
    with pytest.raises(InputError, match="above the highest frequency"):
        pylon_modes(g5_unsteady, PylonModel(), np.array([60.0]), np.array([60.0]))


def test_map_and_vertex(g5_unsteady):
    smap = stability_map(g5_unsteady, PylonModel())
    f = smap.f_stab_hz
    i = np.searchsorted(smap.f_pitch_hz, f)
    # below the vertex on the diagonal: unstable, above it: stable
    assert (smap.flutter | smap.divergence)[i - 2, i - 2] and not (smap.flutter | smap.divergence)[i + 1, i + 1]
    # the bell is symmetric about the diagonal for an isotropic rotor on equal inertias
    unstable = smap.flutter | smap.divergence
    assert np.mean(unstable != unstable.T) < 0.01
    d = smap.to_dict()
    assert d["omega_stab_rad_s"] == pytest.approx(2 * math.pi * f)


def _least_damped(modes):
    """Re p/|p| of each point's least damped tracked root (the test's own reading of the roots)."""
    p = modes.result.p
    return np.max(p.real / np.abs(p), axis=-1)


def test_pylon_explain_and_find_f_stab_give_one_vertex_at_the_crossing(tmp_path, capsys, g5_unsteady):
    """One ω_stab for every user: ``pylon --json``, ``explain --json`` and ``find_f_stab`` agree to
    1e-9, and the vertex is the flutter crossing itself: the least damped root's Re p changes sign
    between f_stab (1 ∓ 1e-8), and the unstable flag (which needs Re p/|p| > 1e-9) is set 1e-6 below
    and clear 1e-6 above."""
    from tmflutter.cli import main
    from tmflutter.io.hdf5 import write_transfer_matrix
    h = tmp_path / "h.h5"
    write_transfer_matrix(h, g5_unsteady)
    model = PylonModel()
    vertex = find_f_stab(g5_unsteady, model)
    assert main(["pylon", str(h), "--json"]) == 0
    pylon = json.loads(capsys.readouterr().out)
    assert main(["explain", str(h), "--json"]) == 0
    explained = json.loads(capsys.readouterr().out)
    assert pylon["omega_stab_rad_s"] == pytest.approx(vertex.omega_stab_rad_s, rel=1e-9)
    assert explained["value"] == pytest.approx(vertex.omega_stab_rad_s, rel=1e-9)
    f = vertex.f_stab_hz * (1 + np.array([-1e-8, 1e-8, -1e-6, 1e-6]))
    modes = pylon_modes(g5_unsteady, model, f, f)
    assert np.all(modes.result.converged)
    below, above = _least_damped(modes)[:2]
    assert below > 0 > above
    assert list(modes.unstable[2:]) == [True, False]


def test_a_static_divergence_vertex_is_where_the_stiffness_is_cancelled(g5_unsteady):
    """Constant real loads M_θ = q_θ θ, M_ψ = q_ψ ψ on the gyroscopic, damped pylon: a real root
    passes through p = 0 where det(K − Q) changes sign, so the pitch support diverges below
    K_θ = q_θ (an odd number of negative stiffnesses: gyroscopic terms cannot stabilize it) and the
    vertex is f = √(q_θ/I_θ)/2π = 5 Hz exactly, above the yaw support's 4 Hz."""
    model = PylonModel(damping_ratio=0.3)
    q = [model.pitch_inertia_kg_m2 * (2 * math.pi * 5.0) ** 2, model.yaw_inertia_kg_m2 * (2 * math.pi * 4.0) ** 2]
    H = np.zeros_like(g5_unsteady.H)
    H[:, :, 4, 4], H[:, :, 5, 5] = q
    tm = replace(g5_unsteady, H=H)
    vertex = find_f_stab(tm, model)
    assert vertex.f_stab_hz == pytest.approx(5.0, rel=1e-9)
    f = np.array([5.0 * (1 - 1e-6), 5.0 * (1 + 1e-6)])
    modes = pylon_modes(tm, model, f, f)
    assert list(modes.divergent) == [True, False] and not np.any(modes.flutter)


def test_pylon_command(tmp_path, capsys, g5_unsteady, g5_quasi_steady):
    from tmflutter.cli import main
    from tmflutter.io.hdf5 import write_transfer_matrix
    a, b = tmp_path / "us.h5", tmp_path / "qs.h5"
    write_transfer_matrix(a, g5_unsteady)
    write_transfer_matrix(b, g5_quasi_steady)
    assert main(["pylon", str(a), "--json", "--reference", str(b), "--plot", str(tmp_path / "map.png"),
                 "--overlay", str(b)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["critical_whirl"] == "backward" and out["f_stab_hz"] > 0
    assert out["d_omega_stab"] == pytest.approx(out["omega_stab_rad_s"] / out["reference_omega_stab_rad_s"] - 1)
    assert (tmp_path / "map.png").stat().st_size > 20000
    assert main(["pylon", str(a), "--at", "5", "5", "--json"]) == 0
    at = json.loads(capsys.readouterr().out)
    assert [m["whirl"] for m in at["modes"]] == ["backward", "forward"]
    assert all(m["converged"] for m in at["modes"])
    assert set(at["modes"][0]) >= {"frequency_hz", "damping_ratio", "whirl", "label"}
    assert at["modes"][0]["damping_ratio"] < 0 < at["modes"][1]["damping_ratio"]  # inside the bell


def test_counterclockwise_rotor_gives_the_same_stability(g5, g5_unsteady):
    """Mirroring the rotor (y → −y) leaves pitch and yaw frequencies where they are: same map, same
    ω_stab, still backward whirl — relative to the rotor's own sense."""
    prop, settings = g5
    ccw = replace(prop, rotation="counterclockwise")
    mirrored = identify(cases(ccw, settings, "rigid", "unsteady"))
    model = PylonModel()
    a, b = stability_map(g5_unsteady, model), stability_map(mirrored, model)
    assert b.f_stab_hz == pytest.approx(a.f_stab_hz, rel=1e-9)
    assert b.critical_whirl == a.critical_whirl == "backward"
    np.testing.assert_array_equal(a.flutter | a.divergence, b.flutter | b.divergence)


@pytest.mark.parametrize("argv, message", [
    (["--at", "5", "5", "--plot", "{d}/m.png"], "--at gives the modes at one point"),
    (["--overlay", "{h}"], "give --plot too"),
    (["--op", "3"], "out of range"),
    (["--plot", "{d}/m.png/"], "must end in .png"),
    (["--at", "70", "70"], "above the highest frequency"),
    (["--model", "{d}/bad.toml"], "unknown field 'pivot_distanc_m'"),
])
def test_pylon_command_errors(tmp_path, capsys, g5_unsteady, argv, message):
    from tmflutter.cli import main
    from tmflutter.io.hdf5 import write_transfer_matrix
    h = tmp_path / "h.h5"
    write_transfer_matrix(h, g5_unsteady)
    (tmp_path / "bad.toml").write_text("[pylon]\npivot_distanc_m = 1.0\n")
    assert main(["pylon", str(h)] + [a.format(d=tmp_path, h=h) for a in argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml", "h.h5"]


def test_pylon_reference_outside_the_range_gives_null(tmp_path, capsys, g5_unsteady):
    from tmflutter.cli import main
    from tmflutter.io.hdf5 import write_transfer_matrix
    h = tmp_path / "h.h5"
    write_transfer_matrix(h, g5_unsteady)
    (tmp_path / "high.toml").write_text("[pylon]\n[map]\nf_min_hz = 9.5\nf_max_hz = 20.0\nn_points = 50\n")
    assert main(["pylon", str(h), "--model", str(tmp_path / "high.toml"), "--reference", str(h), "--json"]) == 0
    captured = capsys.readouterr()
    out = json.loads(captured.out)
    assert out["omega_stab_rad_s"] is None and out["d_omega_stab"] is None
    assert "warning" in captured.err
