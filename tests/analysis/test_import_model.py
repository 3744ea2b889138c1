"""A user's modal model in (docs/exchange.md): the generic twin written as OUTPUT4 matrices and imported
back — the same matrices and flutter speed, in SI and in mm-t-s, ASCII and binary; the same aircraft
given in non-unit, coupled generalized coordinates; the shipped example; bad imports refused."""

import math
import re
import shutil
from dataclasses import replace

import numpy as np
import pytest

from tmflutter.analysis.aircraft.flutter import aircraft_flutter
from tmflutter.analysis.aircraft.imported import import_modal_model
from tmflutter.cli import main
from tmflutter.identify import identify
from tmflutter.inputs.modal_model import ModalModelSpec
from tmflutter.io.hdf5 import read_aircraft_model
from tmflutter.io.modal_export import export_modal_model, modal_model_matrices
from tmflutter.io.output4 import read_output4, write_output4
from tmflutter.model.trim import rotor_properties

from support import AIRCRAFT_MODEL, ROOT, cases

SPEEDS = np.arange(100.0, 160.01, 2.5)


@pytest.fixture(scope="module")
def twin():
    return read_aircraft_model(AIRCRAFT_MODEL)


@pytest.fixture(scope="module")
def g5_around_flutter(g5):
    """G5 rigid, quasi-steady, short records, at 100–160 m/s: the twin flutters at 120 m/s with it."""
    prop, settings = g5
    ops = [replace(prop.reference, airspeed_m_s=v) for v in (100.0, 120.0, 140.0, 160.0)]
    return identify(cases(prop, replace(settings, record_s=0.5, df_hz=0.5), "rigid", "quasi-steady", ops), jobs=2)


@pytest.fixture(scope="module")
def rotor(g5):
    return rotor_properties(*g5)


@pytest.fixture(scope="module")
def twin_V_F(twin, g5_around_flutter):
    result = aircraft_flutter(twin, SPEEDS, g5_around_flutter)
    assert 100.0 < result.V_F_m_s < 160.0 and not result.sweep.unstable_at_start()
    return result


def _rel(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


@pytest.mark.parametrize("binary", [False, True])
def test_the_twin_round_trips_through_output4(tmp_path, twin, rotor, g5_around_flutter, twin_V_F, binary):
    """Written and read back, the matrices are the model's to 1e-12 (17 digits in
    ASCII, the bits in binary), the imported model equals the file it came from, and V_F to 1e-9."""
    op4, toml = export_modal_model(twin, tmp_path, "twin", binary=binary)
    written = modal_model_matrices(twin)
    read = read_output4(op4)
    for name, A in written.items():
        assert _rel(read[name], A) <= 1e-12, name
    back = import_modal_model(ModalModelSpec.from_toml(toml), rotor)
    assert _rel(back.frequency_hz, twin.frequency_hz) <= 1e-12
    assert _rel(back.Q_gen, twin.Q_gen) <= 1e-12 and _rel(back.hub_shapes, twin.hub_shapes) <= 1e-12
    assert _rel(back.structural_damping, twin.structural_damping) <= 1e-12
    assert _rel(back.gyroscopic, twin.gyroscopic) <= 1e-12
    assert back.labels == twin.labels and back.hub_names == twin.hub_names
    result = aircraft_flutter(back, SPEEDS, g5_around_flutter)
    assert result.V_F_m_s == pytest.approx(twin_V_F.V_F_m_s, rel=1e-9)
    assert result.critical_label == twin_V_F.critical_label


@pytest.mark.parametrize("units", ["mm-t-s", "in-slinch-s"])
def test_other_unit_systems_give_the_same_flutter_speed(tmp_path, twin, rotor, g5_around_flutter, twin_V_F, units):
    """The same model in mm-t-s (masses ×1e-3 t, lengths ×1e3 mm: M, K ×1e3, Q_hh ×1e9) and in
    in-slinch-s, converted once on import: the same SI model and V_F."""
    _, toml = export_modal_model(twin, tmp_path, "twin", units=units)
    text = toml.read_text()
    assert f'units = "{units}"' in text
    chord = float(re.search(r"^reference_chord = (\S+)", text, re.M).group(1))
    assert chord == pytest.approx(2.2 / (1e-3 if units == "mm-t-s" else 0.0254), rel=1e-12)
    back = import_modal_model(ModalModelSpec.from_toml(toml), rotor)
    assert _rel(back.Q_gen, twin.Q_gen) <= 1e-12 and _rel(back.hub_shapes, twin.hub_shapes) <= 1e-12
    assert back.reference_chord_m == pytest.approx(2.2, rel=1e-12)
    assert aircraft_flutter(back, SPEEDS, g5_around_flutter).V_F_m_s == pytest.approx(twin_V_F.V_F_m_s, rel=1e-9)


def test_non_unit_coupled_generalized_coordinates_give_the_same_aircraft(tmp_path, twin, rotor, g5_around_flutter,
                                                                      twin_V_F):
    """The twin in other generalized coordinates q = T η (T random, non-singular: a non-unit,
    non-diagonal generalized mass Tᵀ T, stiffness Tᵀ K T, damping Tᵀ D T, Q_hh Tᵀ Q T and shapes
    Φ T): the importer solves the modes again — the same frequencies (1e-9), and the same flutter
    point (1e-6, the basis of the p-k is a rotation of the original one)."""
    m = modal_model_matrices(twin)
    n = m["MHH"].shape[0]
    rng = np.random.default_rng(2)
    T = np.eye(n) * rng.uniform(0.5, 2.0, n) + 0.05 * rng.normal(size=(n, n))
    nk = len(twin.k_red)
    Q = m["QHHL"].reshape(n, nk, n).transpose(1, 0, 2)
    coupled = {"MHH": T.T @ m["MHH"] @ T, "KHH": T.T @ m["KHH"] @ T, "BHH": T.T @ m["BHH"] @ T,
               "QHHL": np.concatenate([T.T @ q @ T for q in Q], axis=1), "PHIH": m["PHIH"] @ T}
    _, toml = export_modal_model(twin, tmp_path, "twin")
    write_output4(tmp_path / "twin.op4", coupled, binary=True)
    text = re.sub(r"\[modes\]\nlabels = .*\n", "", toml.read_text())
    toml.write_text(text)
    back = import_modal_model(ModalModelSpec.from_toml(toml), rotor)
    elastic = ~twin.rigid
    assert _rel(back.frequency_hz[elastic], twin.frequency_hz[elastic]) <= 1e-9
    assert back.damping_matrix is not None  # Tᵀ D T in the new modes is diagonal again only to rounding
    result = aircraft_flutter(back, SPEEDS, g5_around_flutter)
    assert result.V_F_m_s == pytest.approx(twin_V_F.V_F_m_s, rel=1e-6)
    assert result.flutter_frequency_hz == pytest.approx(twin_V_F.flutter_frequency_hz, rel=1e-6)


def test_the_shipped_example_imports(tmp_path, capsys):
    """aircraft/examples/twin12: the twin's first 12 modes, exported by `tmflutter export-model
    generic_turboprop --modes 12 --binary --name twin12`, import from the command line."""
    folder = tmp_path / "examples"
    shutil.copytree(ROOT / "aircraft" / "examples", folder)
    assert main(["import-model", str(folder / "twin12.toml"), "-o", str(tmp_path / "twin12.h5")]) == 0
    model = read_aircraft_model(tmp_path / "twin12.h5")
    twin = read_aircraft_model(AIRCRAFT_MODEL)
    assert model.n_modes == 12 and _rel(model.Q_gen, twin.Q_gen[:, :12, :12]) <= 1e-12
    assert model.labels == twin.labels[:12]


def _edited(tmp_path, twin, pattern, replacement, matrices=None):
    _, toml = export_modal_model(twin, tmp_path, "twin", n_modes=10)
    if matrices is not None:
        write_output4(tmp_path / "twin.op4", matrices(modal_model_matrices(twin, n_modes=10)))
    toml.write_text(re.sub(pattern, replacement, toml.read_text(), count=1, flags=re.M))
    return toml


@pytest.mark.parametrize("pattern, replacement, matrices, message", [
    (r'^stiffness = "KHH"', 'stiffness = "KGG"', None, "matrix 'KGG' is not in twin.op4"),
    (r'^units = "SI"', 'units = "furlong-firkin-fortnight"', None, "unknown unit system 'furlong-firkin-fortnight'"),
    (r"^grid = 1001", "grid = 77", None, "hub hubR: grid 77 is not in the shapes"),
    (r"^mach = .*", "mach = 0.3", lambda m: dict(m, KHH=m["KHH"][:9, :9]), "matrix KHH is 9 × 9, the sizes disagree"),
    (r"^mach = .*", "mach = 0.3", lambda m: dict(m, QHHL=m["QHHL"][:, :-10]), "the sizes disagree"),
    (r"^axes = .*", "axes = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]]", None,
     "must be three rows of three numbers"),
    (r"^axes = .*", "axes = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]", None, "right-handed"),
])
def test_bad_imports_are_refused(tmp_path, twin, capsys, pattern, replacement, matrices, message):
    """A matrix name missing from the file, an unknown unit system, a hub grid not in
    the shapes, sizes that disagree between M, K and Q_hh, bad hub axes — one line, exit 2, no
    output file."""
    toml = _edited(tmp_path, twin, pattern, replacement, matrices)
    out = tmp_path / "out.h5"
    assert main(["import-model", str(toml), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0] and "Traceback" not in err[0], err
    assert not out.exists()


def test_a_truncated_matrix_file_is_refused(tmp_path, twin, capsys):
    toml = _edited(tmp_path, twin, r"^mach", "mach")
    op4 = tmp_path / "twin.op4"
    op4.write_bytes(op4.read_bytes()[:-500])
    assert main(["import-model", str(toml), "-o", str(tmp_path / "out.h5")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a readable OUTPUT4 file" in err[0] and "truncated" in err[0]
    assert not (tmp_path / "out.h5").exists()


def test_the_f06_flutter_summary(tmp_path, twin, g5_around_flutter, capsys):
    """`aircraft --f06` writes one FLUTTER SUMMARY block per tracked mode (method PK,
    the model's Mach number, density ratio to 1.225 kg/m³) that the tests' own f06 reader parses;
    its DAMPING is g = 2 Re p / Im p of our roots, sign included (positive where ζ < 0), its KFREQ
    ω c_ref / (2V); `--damping g` gives the JSON in g and names the convention."""
    import json
    from support.references.f06_reader import read_flutter_summary
    from tmflutter.io.hdf5 import write_transfer_matrix
    h5 = tmp_path / "g5.h5"
    write_transfer_matrix(h5, g5_around_flutter)
    f06 = tmp_path / "flutter.f06"
    assert main(["aircraft", str(h5), "--speeds", "100:160:2.5", "--f06", str(f06), "--damping", "g", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["damping_convention"].startswith("g = 2 Re p/Im p")
    result = aircraft_flutter(twin, SPEEDS, g5_around_flutter)
    blocks = read_flutter_summary(f06.read_text())
    assert len(blocks) == len(result.sweep.labels)
    for j, (point, mach, ratio, method, rows) in enumerate(blocks):
        assert point == j + 1 and method == "PK" and mach == pytest.approx(twin.mach)
        assert ratio == pytest.approx(1.225 / 1.225)
        p = result.sweep.p[:, j]
        g = 2 * p.real / np.abs(p.imag)
        assert [r["VELOCITY"] for r in rows] == pytest.approx(list(SPEEDS), rel=1e-4)
        assert [r["DAMPING"] for r in rows] == pytest.approx(list(g), rel=2e-4, abs=2e-5)
        assert all(np.sign(r["DAMPING"]) == -np.sign(z) for r, z in zip(rows, result.sweep.damping_ratio[:, j])
                   if abs(z) > 1e-4)
        assert [r["KFREQ"] for r in rows] == pytest.approx(list(np.abs(p.imag) * twin.reference_chord_m / (2 * SPEEDS)),
                                                           rel=2e-4)
        assert [r["FREQUENCY"] for r in rows] == pytest.approx(list(result.sweep.frequency_hz[:, j]), rel=2e-4)
    critical = next(m for m in out["modes"] if m["label"] == out["label"])
    assert abs(critical["damping"]) < 1e-3  # at V_F
    some = out["modes"][0]
    assert some["damping"] == pytest.approx(-2 * some["damping_ratio"] / math.sqrt(1 - some["damping_ratio"] ** 2),
                                            rel=1e-6)


@pytest.mark.parametrize("rotation", ["clockwise", "counterclockwise"])
def test_dmig_export_rebuilds_the_pylon_vertex(tmp_path, g5, rotation):
    """`export-nastran` writes KPk = −H0, BPk = −H1 per airspeed; read back by the
    tests' own bulk-data reader and put into the pylon problem as H = −K − iω B, they give the
    vertex ω_stab of the same H's linear fit to 1e-6 (10 significant digits on the cards); with
    --gyroscopic the B entries R2–R3 carry ±σ I_x Ω on top."""
    from support.references.bulk_data_reader import cards, dmig_matrices
    from tmflutter.analysis.pylon import find_f_stab
    from tmflutter.conventions import angular_momentum
    from tmflutter.inputs.pylon import PylonModel
    from tmflutter.io.hdf5 import write_transfer_matrix
    prop, settings = g5
    prop = replace(prop, rotation=rotation)
    ops = [replace(prop.reference, airspeed_m_s=v) for v in (100.0, 142.0)]
    tm = identify(cases(prop, replace(settings, record_s=0.5, df_hz=0.5), "rigid", "unsteady", ops), jobs=2)
    h5 = tmp_path / "g5.h5"
    write_transfer_matrix(h5, tm)
    for gyro in (False, True):
        bdf = tmp_path / f"prop{gyro}.bdf"
        assert main(["export-nastran", str(h5), "--grid", "2001", "--coord", "9", "-o", str(bdf)]
                    + (["--gyroscopic"] if gyro else [])) == 0
        text = bdf.read_text()
        assert [c for c in cards(text) if c[0] == "CORD2R"][0][1][:2] == ["9", "0"]
        mats = dmig_matrices(text)
        assert set(mats) == {f"{kind}{k}" for kind in ("KP", "BP") for k in (1, 2)}
        d = tm.derivatives()
        w = tm.omega_rad_s[None, :, None, None]
        fit = replace(tm, H=d.H0[:, None] + 1j * w * d.H1[:, None])
        h = angular_momentum(rotation, tm.polar_inertia_kg_m2, tm.rotor_speed_rad_s[0])
        K = np.array([mats[f"KP{k}"] for k in (1, 2)])
        B = np.array([mats[f"BP{k}"] for k in (1, 2)])
        if gyro:
            assert B[0, 4, 5] - (-d.H1[0, 4, 5]) == pytest.approx(h, rel=1e-9)
            assert B[0, 5, 4] - (-d.H1[0, 5, 4]) == pytest.approx(-h, rel=1e-9)
            B[:, 4, 5] -= h
            B[:, 5, 4] += h
        cards_tm = replace(tm, H=-K[:, None] - 1j * w * B[:, None])
        for op in (0, 1):
            ref = find_f_stab(fit, PylonModel(), op)
            got = find_f_stab(cards_tm, PylonModel(), op)
            assert got.omega_stab_rad_s == pytest.approx(ref.omega_stab_rad_s, rel=1e-6)
            assert got.critical_whirl == ref.critical_whirl


LK_TOML = """[model]
name = "two-DOF wing"
units = "SI"

[loads_kernel]
file = "model.hdf5"
mass = "M1"
aero = "A1"

[aerodynamics]
mach = 0.3

[[hub]]
name = "hub"
grid = 7
axes = [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]

[rotor]
propeller = "g5"
"""


def test_a_loads_kernel_model_file_gives_loads_kernel_s_flutter_point(tmp_path, capsys):
    """A small Loads Kernel model file in its documented layout (written by Loads
    Kernel's own dump_hdf5: a rigid wing on plunge and pitch springs, coupled non-unit mass,
    panelaero AICs) imports from the command line, and our p-k on the imported model gives the flutter
    speed and frequency of Loads Kernel's PKMethodRodden run on the same file (its own reading and
    Qhh assembly) to 0.5 %.  The hub moves in plunge and pitch only, so the rotor adds no
    gyroscopic term that Loads Kernel would not see."""
    from support.references.loads_kernel import loads_kernel_pk_of_file, write_two_dof_wing_model
    write_two_dof_wing_model(tmp_path / "model.hdf5")
    (tmp_path / "wing.toml").write_text(LK_TOML)
    out = tmp_path / "wing.h5"
    assert main(["import-model", str(tmp_path / "wing.toml"), "-o", str(out)]) == 0
    model = read_aircraft_model(out)
    assert model.n_modes == 2 and not model.rigid.any() and np.max(np.abs(model.gyroscopic)) == 0.0
    speeds = np.arange(40.0, 140.0, 2.0)
    ours = aircraft_flutter(model, speeds, None, density_kg_m3=1.225)
    lk = loads_kernel_pk_of_file(tmp_path / "model.hdf5", 1.225, speeds)
    zeta, freq = -lk["damping"], np.abs(lk["freqs"])
    crossings = [(speeds[i] + zeta[i, j] / (zeta[i, j] - zeta[i + 1, j]) * (speeds[i + 1] - speeds[i]),
                  freq[i, j] + zeta[i, j] / (zeta[i, j] - zeta[i + 1, j]) * (freq[i + 1, j] - freq[i, j]))
                 for j in range(zeta.shape[1]) for i in range(len(speeds) - 1) if zeta[i, j] >= 0 > zeta[i + 1, j]]
    V_lk, f_lk = min(crossings)
    assert 40.0 < ours.V_F_m_s < 140.0
    assert ours.V_F_m_s == pytest.approx(V_lk, rel=5e-3)
    assert ours.flutter_frequency_hz == pytest.approx(f_lk, rel=5e-3)


def test_a_loads_kernel_file_without_its_mass_case_is_refused(tmp_path, capsys):
    from support.references.loads_kernel import write_two_dof_wing_model
    write_two_dof_wing_model(tmp_path / "model.hdf5")
    (tmp_path / "wing.toml").write_text(LK_TOML.replace('mass = "M1"', 'mass = "M9"'))
    assert main(["import-model", str(tmp_path / "wing.toml"), "-o", str(tmp_path / "w.h5")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "mass case 'M9' is not in model.hdf5 (it holds M1)" in err[0]
    assert not (tmp_path / "w.h5").exists()


def test_hub_shapes_from_a_csv_file(tmp_path, twin, rotor):
    """The hub shapes as a CSV (grid, component 1–6, one value per mode) instead of an OUTPUT4
    matrix: the same model."""
    _, toml = export_modal_model(twin, tmp_path, "twin", n_modes=12)
    phi = modal_model_matrices(twin, n_modes=12)["PHIH"]
    lines = ["grid,component," + ",".join(f"mode{i + 1}" for i in range(phi.shape[1]))]
    for g, grid in enumerate((1001, 1002)):
        for c in range(6):
            lines.append(f"{grid},{c + 1}," + ",".join(repr(float(x)) for x in phi[6 * g + c]))
    (tmp_path / "shapes.csv").write_text("\n".join(lines) + "\n")
    text = re.sub(r'^matrix = "PHIH"\ngrids = .*$', 'csv = "shapes.csv"', toml.read_text(), flags=re.M)
    toml.write_text(text)
    by_csv = import_modal_model(ModalModelSpec.from_toml(toml), rotor)
    assert np.array_equal(by_csv.hub_shapes, twin.hub_shapes[:, :, :12])
