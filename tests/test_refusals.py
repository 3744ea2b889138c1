"""Refusals of the exchange commands (docs/exchange.md, docs/cli.md#conventions): an import TOML without
its unit system or its propeller, two hubs at one grid, a steady Q_hh(0) with a damping part, an
OUTPUT4 column given twice or an unknown form code; export names that leave the output directory,
two outputs that are one file, exports refused after their directory would have been made; an origin
the CORD2R cannot print, --debug's exit status, a user's newline in a message.  Each one: exit 2, one
line on stderr naming the problem, and nothing left behind in the folder it ran in."""

import re
import shutil

import numpy as np
import pytest

from tmflutter.cli import main
from tmflutter.io.hdf5 import read_aircraft_model
from tmflutter.io.output4 import read_output4

from support import AIRCRAFT_MODEL, ROOT
from support.references import output4_reference as ref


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
