"""The flutter-point sensitivities against central finite differences (each derivative
perturbed in H as its linear fit carries it, the flutter point solved again), and the
decomposition of a change against a reference."""

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from tmflutter.analysis.explain import (aircraft_flutter_point, aircraft_gradient, derivatives_at,
                                        pylon_gradient, with_derivative_changed)
from tmflutter.analysis.pylon import find_f_stab
from tmflutter.derivatives import ALL_DERIVATIVES, PITCH_DERIVATIVES, derivative_group
from tmflutter.identify import identify
from tmflutter.inputs.pylon import PylonModel
from tmflutter.io.hdf5 import read_aircraft_model, read_transfer_matrix, write_transfer_matrix

from support import REFERENCE, cases

STEP = 1e-3  # of the largest derivative of each group


def _steps(d: dict) -> dict:
    """A finite-difference step per derivative: STEP of the largest of its group."""
    return {n: STEP * max(abs(d[m]) for m in ALL_DERIVATIVES if derivative_group(m) == derivative_group(n))
            for n in ALL_DERIVATIVES}


def _agree(analytic: dict, fd: dict, names) -> None:
    # to 1 % of each, with a floor of 1e-4 of the largest gradient (a few are nearly zero)
    floor = 1e-4 * max(abs(fd[n]) for n in names)
    for n in names:
        assert abs(analytic[n] - fd[n]) <= 0.01 * max(abs(fd[n]), floor), (n, analytic[n], fd[n])


def _pylon_against_differences(tm, model, names):
    """The pylon gradient at operating point 0, each of ``names`` held to the central difference of
    the re-solved vertex (``_agree``); returns the gradient."""
    g = pylon_gradient(tm, model, 0)
    steps = _steps(derivatives_at(tm, None, 0))
    fd = {}
    for n in names:
        w = [find_f_stab(with_derivative_changed(tm, {n: s * steps[n]}), model, 0)
             .omega_stab_rad_s for s in (1.0, -1.0)]
        fd[n] = (w[0] - w[1]) / (2 * steps[n])
    _agree(g.gradient, fd, names)
    return g


@pytest.mark.parametrize("blades", ["rigid", "elastic"])
def test_pylon_vertex_gradient_against_finite_differences(blades):
    """Pylon: ∂ω_stab/∂C_k of all 16 derivatives equal the central differences of the
    re-solved vertex to 1 % (measured: 2e-6 rigid)."""
    tm = read_transfer_matrix(REFERENCE / f"g5_{blades}_unsteady.h5")
    model = PylonModel.from_toml(None)
    g = _pylon_against_differences(tm, model, ALL_DERIVATIVES)
    assert g.value == pytest.approx(find_f_stab(tm, model, 0).omega_stab_rad_s, rel=1e-9)  # the pylon command's


@pytest.mark.parametrize("hub", ["g5_articulated", "g5_gimbal"])
def test_the_gradient_holds_on_flapping_hubs(hub):
    """The pylon vertex's gradient for the pitch derivatives of G5 on an articulated hub and on a
    gimbal (docs/hubs.md#hub-types; the derivatives summarize the hub's flapping H as they do a rigid hub's)
    against the central differences of the re-solved vertex, to 1 %."""
    from tmflutter.inputs.propeller import load_propeller
    from support import ROOT
    prop, settings = load_propeller(ROOT / "propeller_models" / f"{hub}.toml")
    _pylon_against_differences(identify(cases(prop, settings, "rigid", "unsteady")), PylonModel.from_toml(None),
                               PITCH_DERIVATIVES)


@pytest.fixture(scope="module", params=["rigid", "elastic"])
def five_airspeeds(request, g5):
    prop, settings = g5
    ops = [replace(prop.reference, airspeed_m_s=f * prop.reference.airspeed_m_s) for f in (0.25, 0.5, 0.75, 1.0, 1.2)]
    return identify(cases(prop, settings, request.param, "unsteady", ops), jobs=2)


def test_aircraft_flutter_speed_gradient_against_finite_differences(five_airspeeds):
    """Aircraft: ∂V_F/∂C_k of the pitch derivatives (the same ΔC_k at every airspeed)
    equal the central differences of the re-solved flutter speed to 1 % (measured: 1.3e-6 rigid)."""
    tm = five_airspeeds
    aircraft = read_aircraft_model(None)
    g = aircraft_gradient(aircraft, tm)
    steps = _steps(derivatives_at(tm, g.value))
    fd = {}
    for n in PITCH_DERIVATIVES:
        V = [aircraft_flutter_point(aircraft, with_derivative_changed(tm, {n: s * steps[n]}), near=(g.value, g.root))[0]
             for s in (1.0, -1.0)]
        fd[n] = (V[0] - V[1]) / (2 * steps[n])
    _agree(g.gradient, fd, PITCH_DERIVATIVES)


def test_the_decomposition_of_a_small_change_is_linear(tmp_path, capsys):
    """`tmflutter explain --reference` on a file whose derivatives were moved in H as the linear fit
    carries them: the changes it reports are the ones applied, the shares sum to the linear change,
    actual = linear + residual, the actual change is the pylon command's, and the residual is
    second order (a tenth of the change: about a hundredth of the residual)."""
    from tmflutter.cli import main
    tm = read_transfer_matrix(REFERENCE / "g5_rigid_unsteady.h5")
    ref_path = tmp_path / "ref.h5"
    write_transfer_matrix(ref_path, tm)
    residuals = []
    for scale in (1.0, 0.1):
        applied = {"Cn_theta": 0.01 * scale, "Cm_q": -0.02 * scale, "Cy_theta": 0.004 * scale}
        path = tmp_path / f"changed{scale}.h5"
        write_transfer_matrix(path, with_derivative_changed(tm, applied))
        assert main(["explain", str(path), "--reference", str(ref_path), "--json"]) == 0
        out = json.loads(capsys.readouterr().out)
        for n in ALL_DERIVATIVES:
            assert out["changes"][n] == pytest.approx(applied.get(n, 0.0), abs=1e-12)
        assert sum(out["contributions"].values()) == pytest.approx(out["linear_change"], rel=1e-12)
        assert out["actual_change"] == pytest.approx(out["linear_change"] + out["residual"], abs=1e-12)
        assert out["actual_change"] == pytest.approx(out["value"] - out["reference_value"], abs=1e-12)
        assert main(["pylon", str(path), "--json"]) == 0
        pylon = json.loads(capsys.readouterr().out)
        assert out["value"] == pytest.approx(pylon["omega_stab_rad_s"], rel=1e-9)  # one vertex solve for both
        residuals.append((abs(out["residual"]), abs(out["actual_change"])))
    # a 10 % change of Cn_θ leaves 7 % of Δω_stab to the residual; a 1 % change 0.7 %: second order
    assert residuals[1][0] < 0.01 * residuals[1][1]
    assert residuals[1][0] < 0.03 * residuals[0][0]
    assert main(["explain", str(ref_path), "--plot", str(tmp_path / "bars.png")]) == 0
    assert (tmp_path / "bars.png").stat().st_size > 1000


def test_the_quick_study_report_splits_every_change(quick_study_dir):
    """The README's main job writes the decomposition into report.md: a row per configuration that is
    not a nominal, its actual change the CSV's (ω_stab, V_F against the nominal of its blade model),
    actual = linear + residual."""
    import csv
    out, proc = quick_study_dir
    assert proc.returncode == 0, proc.stderr
    text = (out / "report.md").read_text()
    assert "## Why: the changes split into the derivatives' shares" in text
    rows = {(r["variant"], r["blades"]): r for r in csv.DictReader((out / "sensitivity.csv").open())}
    table = [line.split("|")[1:-1] for line in text.splitlines()
             if line.startswith("| ") and line.count("|") == 11 and "variant" not in line]
    table = [[c.strip() for c in cells] for cells in table]
    assert len(table) == sum(1 for k in rows if k[0] != "nominal")
    for cells in table:
        variant, blades = cells[0], cells[1]
        nominal, row = rows[("nominal", blades)], rows[(variant, blades)]
        actual = float(row["omega_stab_rad_s"]) - float(nominal["omega_stab_rad_s"])
        assert float(cells[2]) == pytest.approx(actual, rel=1e-3, abs=1e-6)
        assert float(cells[2]) == pytest.approx(float(cells[3]) + float(cells[4]), rel=1e-2, abs=2e-3)
        if cells[6] != "—":
            actual = float(row["V_F_m_s"]) - float(nominal["V_F_m_s"])
            assert float(cells[6]) == pytest.approx(actual, rel=1e-3, abs=1e-6)


def test_explain_refuses_what_it_cannot_explain(tmp_path, capsys):
    """One line and exit 2: an aircraft from one airspeed, an operating point the file does not hold,
    a plot path of an unknown type (nothing written), a reference flown at another density or
    airspeed (the split would credit the blades with a change of flight condition)."""
    from tmflutter.cli import main
    path = REFERENCE / "g5_rigid_unsteady.h5"
    tm = read_transfer_matrix(path)
    thin, fast = tmp_path / "thin.h5", tmp_path / "fast.h5"
    write_transfer_matrix(thin, replace(tm, density_kg_m3=0.9 * tm.density_kg_m3))
    write_transfer_matrix(fast, replace(tm, airspeed_m_s=tm.airspeed_m_s + 1.0))
    for argv, message in (([str(path), "--model", "aircraft"], "two or more airspeeds"),
                          ([str(path), "--op", "2"], "--op 2 is out of range"),
                          ([str(path), "--plot", str(tmp_path / "bars.xyz")], "must end in .png, .pdf or .svg"),
                          ([str(path), "--reference", str(thin)], "at density 1.225 kg/m^3, the reference"),
                          ([str(fast), "--reference", str(path)], "at airspeed 143 m/s, the reference")):
        assert main(["explain", *argv]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and message in err[0], err
    assert not (tmp_path / "bars.xyz").exists()


@pytest.mark.parametrize("entry", ["H[My,theta]", "H[Mz,theta]", "H[Fz,theta]"])
def test_the_gradient_with_an_entry_of_h_against_finite_differences(entry):
    """The first-order change depends on H at the critical frequency only: ∂ω_stab/∂(Re, Im) H_ij
    equals the central difference of the vertex re-solved with H_ij moved by δ (real, constant in ω)
    and by iδ ω/ω_c (imaginary at the critical ω_c, zero at ω = 0 as a real system's must be), to
    1 % — two perturbations that differ everywhere but at ω_c."""
    from tmflutter.analysis.explain import ENTRY_NAMES
    tm = read_transfer_matrix(REFERENCE / "g5_rigid_unsteady.h5")
    model = PylonModel.from_toml(None)
    g = pylon_gradient(tm, model, 0)
    k = ENTRY_NAMES.index(entry)
    i, j = divmod(k, 6)
    w_c = 2 * math.pi * g.frequency_hz
    step = 1e-3 * np.max(np.abs(tm.H[0][:, i, j]))
    for part, shape in ((0, np.ones_like(tm.omega_rad_s)), (1, 1j * tm.omega_rad_s / w_c)):
        w = []
        for s in (1.0, -1.0):
            H = tm.H.copy()
            H[0][:, i, j] += s * step * shape
            w.append(find_f_stab(replace(tm, H=H), model, 0).omega_stab_rad_s)
        fd = (w[0] - w[1]) / (2 * step)
        assert g.entries[entry][part] == pytest.approx(fd, rel=0.01, abs=1e-4 * abs(fd) + 1e-12), (entry, part)
