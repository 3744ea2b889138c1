"""Study kinds are objects behind one registry: the machinery and the command line name none of
them (no comparison of a kind's name anywhere else), and a new kind needs one module and one
registry entry — the toy kind of support/helpers/toy_kind.py runs through ``tmflutter sensitivity``
with its own option, the common outputs and the cache."""

import ast
import csv
import json

import pytest

from tmflutter.cli import main
from tmflutter.study import registry

from support import ROOT
from support.helpers import toy_kind

PACKAGE = ROOT / "tmflutter"


def _names_a_study_kind(node) -> bool:
    """``study.kind``, ``self.study.kind``, ``plan.study.kind`` or ``args.study``: a study's kind."""
    if not isinstance(node, ast.Attribute):
        return False
    if node.attr == "study":
        return True
    inner = node.value
    return node.attr == "kind" and ((isinstance(inner, ast.Name) and "study" in inner.id)
                                    or (isinstance(inner, ast.Attribute) and inner.attr == "study"))


def _kind_comparisons(path, root=ROOT) -> list[str]:
    """Comparisons (``==``, ``!=``, ``in``) of a study's kind, or of a string that is a registered
    kind's name with anything study-like (the other kinds of the code — a variant's, a trim's, an
    aircraft's — are other concepts, each validated in its own module)."""
    names = set(registry.KINDS)
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if not isinstance(node, ast.Compare):
            continue
        sides = (node.left, *node.comparators)
        if any(_names_a_study_kind(side) for side in sides):
            found.append(f"{path.relative_to(root)}:{node.lineno}")
        elif any(isinstance(side, ast.Constant) and side.value in names - {"thrust", "flap"} for side in sides):
            found.append(f"{path.relative_to(root)}:{node.lineno}")
    return found


def test_no_module_outside_the_kinds_compares_a_study_kind():
    own = {PACKAGE / "study" / "registry.py", *(PACKAGE / "study" / "kinds").glob("*.py")}
    found = [f for p in sorted(PACKAGE.rglob("*.py")) if p not in own for f in _kind_comparisons(p)]
    assert found == []


@pytest.mark.parametrize("line", ['if study.kind == "wingtip":', 'if self.study.kind in KINDS:',
                                  'if args.study in ("interactions", "morris"):', 'if name == "wingtip":',
                                  'if plan.study.kind != other:'])
def test_the_check_sees_a_planted_comparison(tmp_path, line):
    """The test of the test: each way of branching on a study kind is found."""
    planted = tmp_path / "planted.py"
    planted.write_text(f"def f(study, name, args, plan, other):\n    {line}\n        return 1\n")
    assert _kind_comparisons(planted, tmp_path) == ["planted.py:2"]


def test_a_toy_kind_needs_one_module_and_one_registry_entry(tmp_path, monkeypatch, capsys):
    """Registered, the toy kind is a ``--study`` choice with its own option (documented in --help,
    refused for another kind), runs on the study machinery and writes the common outputs; its
    ω_stab is the pylon vertex of the transfer matrix it wrote; a rerun comes from the cache."""
    monkeypatch.setitem(registry.KINDS, "toy", toy_kind.KIND)
    out = tmp_path / "toy"
    assert main(["sensitivity", "--study", "toy", "--toy-factor", "1.0", "--quiet", "-o", str(out)]) == 0
    err = capsys.readouterr().err
    assert "1 identifications computed" in err
    for name in ("toy.csv", "toy.json", "report.md", "transfer_matrices/nominal-rigid.h5"):
        assert (out / name).stat().st_size > 0, name
    report = (out / "report.md").read_text()
    for heading in ("# Toy study", "## Results", "## Self-checks", "## Run"):
        assert heading in report
    from tmflutter.analysis.pylon import find_f_stab
    from tmflutter.inputs.pylon import PylonModel
    from tmflutter.io.hdf5 import read_transfer_matrix
    tm = read_transfer_matrix(out / "transfer_matrices" / "nominal-rigid.h5")
    vertex = find_f_stab(tm, PylonModel.from_toml(None))
    row, = csv.DictReader((out / "toy.csv").read_text().splitlines())
    assert float(row["omega_stab_rad_s"]) == vertex.omega_stab_rad_s
    assert json.loads((out / "toy.json").read_text())["rows"][0]["critical_whirl"] == vertex.critical_whirl
    assert main(["sensitivity", "--study", "toy", "--quiet", "-o", str(out)]) == 0
    assert "0 identifications computed, 1 reused; 0 evaluations computed, 1 reused" in capsys.readouterr().err
    assert main(["sensitivity", "--study", "quick", "--toy-factor", "1", "-o", str(tmp_path / "q")]) == 2
    assert "--toy-factor belongs to the toy study (--study toy)" in capsys.readouterr().err
    assert main(["sensitivity", "--help"]) == 0
    assert "--toy-factor" in capsys.readouterr().out
