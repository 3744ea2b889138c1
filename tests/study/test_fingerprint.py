"""The study cache's code fingerprint covers exactly the code that computes a result: every package
module the identification and the evaluation import (read from the source), and it changes when
any of them changes."""

import json
import shutil
import subprocess
import sys

import pytest

from tmflutter.study import fingerprint
from tmflutter.study.fingerprint import EVALUATION_ENTRIES, IDENTIFICATION_ENTRIES

from support import ROOT
from support.references import import_graph

PACKAGE_DIR = ROOT / "tmflutter"


@pytest.mark.parametrize("entries", [IDENTIFICATION_ENTRIES, EVALUATION_ENTRIES], ids=["identification", "evaluation"])
def test_fingerprint_modules_are_the_import_closure(entries):
    """The fingerprint's modules (ast) equal the closure of the bytecode reader of the tests, less
    the presentation (plots and progress bars: they import nothing of the science)."""
    independent = import_graph.closure(import_graph.edges(PACKAGE_DIR), entries)
    presentation = {m for m in independent if m.startswith("tmflutter.present")}
    assert presentation  # the identification shows a progress bar and a transfer matrix can plot itself
    assert set(fingerprint.imported_closure(entries)) == independent - presentation


def test_the_identification_covers_every_module_of_its_package():
    """Every module of ``tmflutter/identify/`` (the recipe, the plan, the runs, the assembly) and the
    worker plumbing and matrix pencil below it are in the identification's closure: a change to any
    of them recomputes the identifications."""
    package = {name for name in import_graph.modules(PACKAGE_DIR) if name.split(".")[:2] == ["tmflutter", "identify"]}
    assert {"tmflutter.identify", "tmflutter.identify.plan", "tmflutter.identify.run",
            "tmflutter.identify.assemble"} <= package
    closure = set(fingerprint.imported_closure(IDENTIFICATION_ENTRIES))
    assert package <= closure
    assert {"tmflutter.workers", "tmflutter.modal_fit"} <= closure


# A child process that runs an identification and an evaluation and reports which package modules
# each had loaded: what the computation really imports, functions included.
_CHILD = """
import json, sys
from dataclasses import replace
from tmflutter.identify import identify
from tmflutter.inputs.case import Case
from tmflutter.inputs.propeller import load_propeller
prop, settings = load_propeller("g5")
settings = replace(settings, record_s=0.3, df_hz=0.5)
ops = [replace(prop.reference, airspeed_m_s=v) for v in (130.0, 142.0)]
tm = identify([Case(prop, op, "rigid", "quasi-steady", settings) for op in ops])
after_identify = sorted(m for m in sys.modules if m.startswith("tmflutter"))
from tmflutter.inputs.pylon import PylonModel
from tmflutter.io.hdf5 import read_aircraft_model, write_transfer_matrix
from tmflutter.io.cache import read_cached_transfer_matrix
from tmflutter.study.evaluate import evaluate_configuration
write_transfer_matrix(sys.argv[1], tm)
read_cached_transfer_matrix(sys.argv[1], tm.inputs_sha256)
evaluate_configuration(tm, PylonModel.from_toml(), read_aircraft_model(), 1, 4.0)
print(json.dumps({"identify": after_identify, "evaluate": sorted(m for m in sys.modules if m.startswith("tmflutter"))}))
"""


def test_fingerprint_covers_every_module_the_computation_loads(tmp_path):
    proc = subprocess.run([sys.executable, "-c", _CHILD, str(tmp_path / "h.h5")], capture_output=True, text=True,
                          cwd=tmp_path, timeout=600)
    assert proc.returncode == 0, proc.stderr
    loaded = json.loads(proc.stdout)
    identification = set(fingerprint.imported_closure(IDENTIFICATION_ENTRIES))
    evaluation = set(fingerprint.imported_closure(EVALUATION_ENTRIES))
    # left out: the shipped-model packages the child reads its inputs from (the keys hold inputs by
    # their digests) and the presentation (its progress bar)
    ignored = {"tmflutter.propeller_models", "tmflutter.aircraft_models", "tmflutter.present",
               "tmflutter.present.progress"}
    assert set(loaded["identify"]) - ignored <= identification
    assert set(loaded["evaluate"]) - ignored <= evaluation
    assert "tmflutter.analysis.aircraft.flutter" in evaluation and "tmflutter.model.kernels" in identification


@pytest.fixture(scope="module")
def package_copy(tmp_path_factory):
    copy = tmp_path_factory.mktemp("package") / "tmflutter"
    shutil.copytree(PACKAGE_DIR, copy, ignore=shutil.ignore_patterns("__pycache__"))
    return copy


@pytest.mark.parametrize("entries", [IDENTIFICATION_ENTRIES, EVALUATION_ENTRIES], ids=["identification", "evaluation"])
def test_fingerprint_changes_with_any_module_it_covers(package_copy, entries):
    base = fingerprint.fingerprint_of(entries, package_copy)
    assert base == fingerprint.code_fingerprint(entries)  # the copy is this code
    covered = fingerprint.imported_closure(entries, package_copy)
    for name in covered:
        path = fingerprint.module_path(name, package_copy)
        original = path.read_text()
        path.write_text(original + "\n# edited\n")
        try:
            assert fingerprint.fingerprint_of(entries, package_copy) != base, name
        finally:
            path.write_text(original)
    # and not with a module the computation does not import
    for name in ("tmflutter.cli", "tmflutter.validation.timedomain", "tmflutter.study.outputs"):
        assert name not in covered
        path = fingerprint.module_path(name, package_copy)
        original = path.read_text()
        path.write_text(original + "\n# edited\n")
        try:
            assert fingerprint.fingerprint_of(entries, package_copy) == base, name
        finally:
            path.write_text(original)
