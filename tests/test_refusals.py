"""Refusals of the exchange commands (docs/exchange.md, docs/cli.md#conventions): an import TOML without
its unit system or its propeller, two hubs at one grid, a steady Q_hh(0) with a damping part, an
OUTPUT4 column given twice or an unknown form code; export names that leave the output directory,
two outputs that are one file, exports refused after their directory would have been made; an origin
the CORD2R cannot print, --debug's exit status, a user's newline in a message.  Each one: exit 2, one
line on stderr naming the problem, and nothing left behind in the folder it ran in."""

import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

from tmflutter.cli import main
from tmflutter.io.hdf5 import read_aircraft_model
from tmflutter.io.output4 import read_output4

from support import AIRCRAFT_MODEL, REFERENCE, ROOT
from support.references import output4_reference as ref
from support.references.bulk_data_reader import cards

RIGID_BODY_HZ = 0.05  # docs/exchange.md: modes below 0.05 Hz are rigid-body modes


def _tree(folder):
    """Every file and directory under ``folder``, hidden ones too."""
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


def _refused(capsys, folder, argv, message):
    """``argv`` exits 2 with one line on stderr that holds ``message``, and ``folder`` is as it was."""
    before = _tree(folder)
    assert main([str(a) for a in argv]) == 2
    err = capsys.readouterr().err
    lines = err.splitlines()
    assert len(lines) == 1 and re.match(r"tmflutter( [a-z-]+)?: error: ", lines[0]), err
    assert message in lines[0], lines[0]
    assert _tree(folder) == before
    return lines[0]


@pytest.fixture
def example(tmp_path, monkeypatch):
    """aircraft/examples (twin12.toml with its binary twin12.op4) copied to a folder of its own, the
    working directory."""
    folder = tmp_path / "examples"
    shutil.copytree(ROOT / "aircraft" / "examples", folder)
    monkeypatch.chdir(tmp_path)
    return folder


def _edit_toml(folder, pattern, replacement):
    toml = folder / "twin12.toml"
    text = toml.read_text()
    edited = re.sub(pattern, replacement, text, count=1, flags=re.M)
    assert edited != text
    toml.write_text(edited)
    return toml


def _ascii_op4(folder, change=None, edit=None):
    """twin12.op4 rewritten in ASCII by the tests' own writer (every column whole, form 2), its
    matrices changed by ``change`` and its text by ``edit``."""
    op4 = folder / "twin12.op4"
    matrices = read_output4(op4)
    if change:
        matrices = change(matrices)
    ref.write_ascii(op4, matrices)
    if edit:
        op4.write_text(edit(op4.read_text()))


def _with_steady_imaginary(share):
    def change(m):
        Q = m["QHHL"].copy()
        Q[:, :12] += 1j * share * np.max(np.abs(Q[:, :12]))  # the k = 0 block: the first 12 columns
        return dict(m, QHHL=Q)
    return change


def _column_1_twice(text):
    """MHH's column 2 given again as a second column 1 (12 rows: a record line and 4 value lines)."""
    lines = text.splitlines()
    head = next(i for i, line in enumerate(lines) if line[32:40].strip() == "MHH")
    column_2 = lines[head + 6:head + 11]
    assert [int(column_2[0][k:k + 8]) for k in (0, 8, 16)] == [2, 1, 12]
    duplicate = [f"{1:8d}" + column_2[0][8:]] + column_2[1:]
    return "\n".join(lines[:head + 11] + duplicate + lines[head + 11:]) + "\n"


def _form_99(text):
    lines = text.splitlines()
    head = next(i for i, line in enumerate(lines) if line[32:40].strip() == "MHH")
    lines[head] = lines[head][:16] + f"{99:8d}" + lines[head][24:]
    return "\n".join(lines) + "\n"


# ---- 1. no silent defaults in import-model ------------------------------------------------------
@pytest.mark.parametrize("toml_edit, op4_edit, message", [
    ((r'^units = "SI"\n', ""), None, "[model] of twin12.toml needs units = \"SI\", \"mm-t-s\" or \"in-slinch-s\""),
    ((r'^propeller = "g5"\n', ""), None, "[rotor] of twin12.toml needs propeller = \"g5\""),
    ((r"^grid = 1002", "grid = 1001"), None, "hubs hubR and hubL are both at grid 1001"),
    (None, {"change": _with_steady_imaginary(1e-3)}, "matrix QHHL: Q_hh at k = 0 has an imaginary part"),
    (None, {"edit": _column_1_twice}, "matrix 'MHH': column 1 is given twice"),
    (None, {"edit": _form_99}, "matrix 'MHH' has form 99, none of the forms tmflutter reads"),
], ids=["no units", "no propeller", "two hubs at one grid", "Q(0) imaginary", "column twice", "form 99"])
def test_import_model_refuses_what_it_used_to_default_or_accept(example, capsys, toml_edit, op4_edit, message):
    if toml_edit:
        _edit_toml(example, *toml_edit)
    if op4_edit:
        _ascii_op4(example, **op4_edit)
    _refused(capsys, example.parent, ["import-model", example / "twin12.toml", "-o", example.parent / "out.h5"],
             message)


def test_a_steady_block_real_to_rounding_imports_as_real(example, capsys):
    """An imaginary part of 1e-9 of the k = 0 block's largest entry is rounding: dropped, and the
    model is the twin's first 12 modes (the shipped example's own reference) to 1e-12."""
    _ascii_op4(example, change=_with_steady_imaginary(1e-9))
    assert main(["import-model", str(example / "twin12.toml"), "-o", str(example / "twin12.h5")]) == 0
    model = read_aircraft_model(example / "twin12.h5")
    twin = read_aircraft_model(AIRCRAFT_MODEL)
    assert np.max(np.abs(model.Q_gen[0].imag)) == 0.0
    Q = twin.Q_gen[:, :12, :12]
    assert np.max(np.abs(model.Q_gen - Q)) <= 1e-12 * np.max(np.abs(Q))


LOADS_KERNEL_TOML = """[model]
name = "two-DOF wing"

[loads_kernel]
file = "model.hdf5"

[aerodynamics]
mach = 0.3

[[hub]]
name = "hub"
grid = 7
axes = [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]

[rotor]
propeller = "g5"
"""


def test_a_loads_kernel_import_needs_its_units_too(tmp_path, capsys):
    from support.references.loads_kernel import write_two_dof_wing_model
    write_two_dof_wing_model(tmp_path / "model.hdf5")
    (tmp_path / "wing.toml").write_text(LOADS_KERNEL_TOML)
    _refused(capsys, tmp_path, ["import-model", tmp_path / "wing.toml", "-o", tmp_path / "wing.h5"],
             "[model] of wing.toml needs units = \"SI\"")


def test_export_model_writes_units_and_propeller_and_imports_back(tmp_path, capsys):
    """The import TOML export-model writes states its unit system and its propeller (--propeller's
    default g5 written out), and imports back to the exported modes (1e-12)."""
    assert main(["export-model", "generic_turboprop", "--modes", "8", "--units", "mm-t-s", "-o",
                 str(tmp_path / "out")]) == 0
    text = (tmp_path / "out" / "model.toml").read_text()
    assert re.search(r'^units = "mm-t-s"$', text, re.M) and re.search(r'^propeller = "g5"$', text, re.M)
    assert main(["import-model", str(tmp_path / "out" / "model.toml"), "-o", str(tmp_path / "m.h5")]) == 0
    model, twin = read_aircraft_model(tmp_path / "m.h5"), read_aircraft_model(AIRCRAFT_MODEL)
    Q = twin.Q_gen[:, :8, :8]
    assert np.max(np.abs(model.Q_gen - Q)) <= 1e-12 * np.max(np.abs(Q))
    assert np.max(np.abs(model.frequency_hz - twin.frequency_hz[:8])) <= 1e-12 * twin.frequency_hz[7]


# ---- 2. paths ------------------------------------------------------------------------------------
@pytest.mark.parametrize("name, message", [
    ("../escape", "--name '../escape' holds a path separator"),
    ("a/b", "--name 'a/b' holds a path separator"),
    ("", "--name '' is empty"),
    (".hidden", "--name '.hidden' starts with a dot"),
    ("..", "--name '..' holds '..'"),
])
def test_export_names_stay_in_the_output_directory(tmp_path, capsys, name, message):
    """Refused before anything is made: neither the files (inside or outside -o) nor -o itself."""
    _refused(capsys, tmp_path, ["export-model", "generic_turboprop", "--modes", "8", "--name", name, "-o",
                                tmp_path / "work" / "out"], message)


def test_export_mode_counts_name_the_range(tmp_path, capsys):
    """--modes below the first elastic mode or beyond the model: the range the model allows (its
    first modes below 0.05 Hz are rigid-body), and no -o directory."""
    twin = read_aircraft_model(AIRCRAFT_MODEL)
    first = int(np.sum(twin.frequency_hz < RIGID_BODY_HZ)) + 1
    assert first == 7 and twin.n_modes == 50
    for n in (1, first - 1, 100000):
        line = _refused(capsys, tmp_path, ["export-model", "generic_turboprop", "--modes", n, "-o", tmp_path / "out"],
                        f"--modes {n} ")
        assert line.endswith(f"give {first} to {twin.n_modes}")
    assert main(["export-model", "generic_turboprop", "--modes", str(first), "-o", str(tmp_path / "out")]) == 0


def test_a_failing_export_removes_the_directories_it_made(tmp_path, capsys, monkeypatch):
    """A write that fails once the output directory (and its missing parents) exists: all of them
    removed again, and an existing folder above them untouched."""
    import tmflutter.io.modal_export as modal_export
    from tmflutter.errors import InputError

    def full_disk(*args, **kwargs):
        raise InputError("cannot write model.op4: No space left on device")
    monkeypatch.setattr(modal_export, "output4_bytes", full_disk)
    _refused(capsys, tmp_path, ["export-model", "generic_turboprop", "-o", tmp_path / "a" / "b" / "c"],
             "No space left on device")


def test_an_output_directory_with_a_file_in_the_way_is_refused(tmp_path, capsys):
    (tmp_path / "taken").write_text("")
    _refused(capsys, tmp_path, ["export-model", "generic_turboprop", "-o", tmp_path / "taken" / "out"],
             "taken is not a directory")
    _refused(capsys, tmp_path, ["export-model", "generic_turboprop", "-o", tmp_path / "taken"],
             "a file is in the way")


@pytest.mark.parametrize("plot, f06", [("x.png", "x.png"), ("x.png", "./x.png"), ("x.png", "{tmp}/x.png")])
def test_two_outputs_of_one_command_may_not_be_one_file(tmp_path, capsys, monkeypatch, plot, f06):
    monkeypatch.chdir(tmp_path)
    _refused(capsys, tmp_path, ["aircraft", "--no-propeller", "--speeds", "100:110:5", "--plot", plot,
                                "--f06", f06.format(tmp=tmp_path)], "--plot and --f06 name one file")


def test_two_outputs_hard_linked_are_one_file(tmp_path, capsys):
    (tmp_path / "x.png").write_bytes(b"")
    (tmp_path / "y.f06").hardlink_to(tmp_path / "x.png")
    _refused(capsys, tmp_path, ["aircraft", "--no-propeller", "--speeds", "100:110:5", "--plot", tmp_path / "x.png",
                                "--f06", tmp_path / "y.f06"], "--plot and --f06 name one file")


# ---- 3. messages and exit codes ------------------------------------------------------------------
H_ONE_AIRSPEED = REFERENCE / "g5_rigid_unsteady.h5"


@pytest.mark.parametrize("origin, message", [
    (["nan", "0", "0"], "argument --origin: 'nan' is not a finite number"),
    (["0", "inf", "0"], "argument --origin: 'inf' is not a finite number"),
    (["1e30", "0", "0"], "--origin 1e+30 0 0: each coordinate must lie within ±10000 m"),
    (["0", "0", "-10000.5"], "--origin 0 0 -10000.5: each coordinate must lie within ±10000 m"),
])
def test_export_nastran_refuses_origins_its_cord2r_cannot_print(tmp_path, capsys, origin, message):
    _refused(capsys, tmp_path, ["export-nastran", H_ONE_AIRSPEED, "--grid", "1", "--coord", "2", "--origin", *origin,
                                "-o", tmp_path / "p.bdf"], message)


def test_the_cord2r_at_the_bound_still_gives_the_basic_axes(tmp_path):
    """At ±1e4 m, the card's printed points A, B = A + e_z, C = A + e_x, read back by the tests' own
    bulk-data reader, give the basic z and x axes to 1.5e-5 (10 digits: ±0.5e-5 on each of two points)."""
    bdf = tmp_path / "p.bdf"
    assert main(["export-nastran", str(H_ONE_AIRSPEED), "--grid", "1", "--coord", "2", "--origin", "10000", "-10000.0",
                 "9999.99999", "-o", str(bdf)]) == 0
    fields = next(f for name, f in cards(bdf.read_text()) if name == "CORD2R")
    A, B, C = (np.array([float(x) for x in fields[k:k + 3]]) for k in (2, 5, 8))
    assert np.max(np.abs(A - [1e4, -1e4, 9999.99999])) <= 0.5e-5
    assert np.max(np.abs((B - A) - [0.0, 0.0, 1.0])) <= 1.5e-5
    assert np.max(np.abs((C - A) - [1.0, 0.0, 0.0])) <= 1.5e-5


def test_debug_keeps_the_exit_status_of_a_refusal(tmp_path):
    """As a process: --debug prints the traceback and then the error's line, and exits 2 — not
    Python's 1 for an uncaught exception, which tmflutter documents as "written, self-check failed"."""
    proc = subprocess.run([sys.executable, "-m", "tmflutter.cli", "--debug", "export-model", "generic_turboprop",
                           "--modes", "1", "-o", str(tmp_path / "out")], cwd=ROOT, capture_output=True, text=True,
                          timeout=120)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2, proc.stderr
    assert lines[0] == "Traceback (most recent call last):" and lines[-1].startswith("tmflutter: error: --modes 1 ")
    assert _tree(tmp_path) == []


def test_debug_keeps_the_exit_status_of_an_internal_error(tmp_path, capsys, monkeypatch):
    import tmflutter.io.modal_export as modal_export

    def broken(*args):
        raise ZeroDivisionError("a bug")
    monkeypatch.setattr(modal_export, "kept_modes", broken)
    argv = ["export-model", "generic_turboprop", "-o", str(tmp_path / "out")]
    assert main(argv) == 3
    assert capsys.readouterr().err.splitlines() == [
        "tmflutter: internal error: ZeroDivisionError: a bug (run with --debug for the traceback)"]
    assert main(["--debug"] + argv) == 3
    lines = capsys.readouterr().err.splitlines()
    assert lines[0] == "Traceback (most recent call last):"
    assert lines[-1] == "tmflutter: internal error: ZeroDivisionError: a bug"
    assert _tree(tmp_path) == []


@pytest.mark.parametrize("argv, message", [
    (["identify", "g5", "--variant", "a\nb", "-o", "{tmp}/h.h5"], r"unknown variant 'a\nb'"),
    (["export-model", "generic_turboprop", "--name", "a\nb", "-o", "{tmp}/out"], r"--name 'a\nb' holds a character"),
    (["derivatives", "{tmp}/no\nsuch.h5"], r"file not found: {tmp}/no\nsuch.h5"),
    (["identify", "g\n5", "-o", "{tmp}/h.h5"], r"no propeller file 'g\n5' here"),
    (["derivatives", "{tmp}/x.h5", "--x\ny"], r"unrecognized arguments: --x\ny"),
    (["import-model", "{tmp}/key.toml", "-o", "{tmp}/m.h5"], r"unknown field 'a\nb' in [model] of key.toml"),
], ids=["variant", "export name", "path", "propeller", "argument", "toml key"])
def test_a_users_newline_stays_escaped_on_the_one_line(tmp_path, capsys, argv, message):
    """A newline in a user's text is shown as \\n, on the error's one line."""
    (tmp_path / "key.toml").write_text((ROOT / "aircraft" / "examples" / "twin12.toml").read_text()
                                       .replace("[model]\n", '[model]\n"a\\nb" = 1\n'))
    _refused(capsys, tmp_path, [a.format(tmp=tmp_path) for a in argv], message.format(tmp=tmp_path))
