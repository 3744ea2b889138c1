"""No behaviour change from the study kinds becoming objects: every kind's cache keys on its full
default grid, and a reduced grid's CSV, JSON and files, against what the code wrote before the
change (tests/reference/studies/README.md) — the keys exactly (with the code fingerprint held at a
constant, so that they depend on the inputs alone), every number to 1e-12 of the largest of its
column (the older CSV files of the flap, thrust, wingtip, interaction and Morris tables held 10
significant digits: their numbers are compared with the full-precision JSON of the same run)."""

import csv
import json
from types import SimpleNamespace

import pytest

import tmflutter.study.evaluate as evaluate_module
import tmflutter.study.tasks as tasks_module
from tmflutter.identify import inputs_digest
from tmflutter.study.kind import StudyRequest
from tmflutter.study.registry import kind_named
from tmflutter.study.run import plan_study

from support import REFERENCE

STUDIES = REFERENCE / "studies"
FIXED = "fingerprint-held-constant"  # what the reference's keys were computed with
RTOL = 1e-12
SCRIPT_FILES = {"stdout.json", "exit_code"}  # the reference script's own files, not the study's
VOLATILE = {"statistics"}  # run times and tallies


@pytest.fixture
def fixed_fingerprint(monkeypatch):
    """Cache keys that depend on the inputs alone (the code fingerprint held at the reference's)."""
    for module in (tasks_module, evaluate_module):
        monkeypatch.setattr(module, "code_fingerprint", lambda entries: FIXED)


REQUESTS = {"paper": ("paper", {}), "quick": ("quick", {}), "flap": ("flap", {}), "thrust": ("thrust", {}),
            "wingtip": ("wingtip", {}), "interactions": ("interactions", {}), "morris": ("morris", {}),
            "interactions_rigid_quick": ("interactions", {"blades": "rigid", "quick": True}),
            "morris_rigid_quick": ("morris", {"blades": "rigid", "quick": True})}


def keys_of(plan) -> dict:
    """The configurations' names, the identification keys and each configuration's evaluation key."""
    evaluations = {}
    for config, tasks in plan.tasks.items():
        if tasks:
            tm = SimpleNamespace(inputs_sha256=inputs_digest([t.case for t in tasks]))
            evaluations[config.name] = plan.kind.evaluation(plan.study, plan.inputs, config, tm).key
    return {"configurations": [c.name for c in plan.study.configurations],
            "identify": sorted({t.key for tasks in plan.tasks.values() for t in tasks}), "evaluate": evaluations,
            "failures": plan.failures}


@pytest.mark.parametrize("name", sorted(REQUESTS))
def test_every_kinds_cache_keys_are_unchanged(name, fixed_fingerprint):
    kind_name, options = REQUESTS[name]
    study, inputs = kind_named(kind_name).make(StudyRequest(options=options))
    assert keys_of(plan_study(study, inputs)) == json.loads((STUDIES / "keys" / f"{name}.json").read_text())


# ---- comparing tables --------------------------------------------------------------------------

def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _assert_close(new, old, scale: float, what) -> None:
    """``new`` is ``old``: a number to RTOL of ``scale`` (or of itself), anything else exactly."""
    if not _is_number(old):
        assert new == old, (what, new, old)
        return
    assert _is_number(new) and abs(new - old) <= RTOL * max(scale, abs(old)), (what, new, old)


def assert_same_json(new, old, what: str = "") -> None:
    """Two JSON trees equal, the numbers of a list (a column of rows: a list of dicts compares key
    by key) to RTOL of the list's largest."""
    if isinstance(old, dict):
        assert isinstance(new, dict) and set(new) == set(old), (what, set(new) ^ set(old))
        for k in old:
            assert_same_json(new[k], old[k], f"{what}/{k}")
    elif isinstance(old, list):
        assert isinstance(new, list) and len(new) == len(old), what
        if old and all(isinstance(x, dict) for x in old):
            scales = {k: max((abs(r[k]) for r in old if _is_number(r.get(k))), default=0.0) for k in old[0]}
            for i, (a, b) in enumerate(zip(new, old)):
                assert isinstance(a, dict) and set(a) == set(b), (what, i)
                for k in b:
                    if isinstance(b[k], (dict, list)):
                        assert_same_json(a[k], b[k], f"{what}[{i}]/{k}")
                    else:
                        _assert_close(a[k], b[k], scales.get(k, 0.0), f"{what}[{i}]/{k}")
            return
        scale = max((abs(x) for x in old if _is_number(x)), default=0.0)
        for i, (a, b) in enumerate(zip(new, old)):
            if isinstance(b, (dict, list)):
                assert_same_json(a, b, f"{what}[{i}]")
            else:
                _assert_close(a, b, scale, f"{what}[{i}]")
    else:
        _assert_close(new, old, 0.0, what)


def _cells(path) -> list[dict]:
    """A CSV file's rows, numbers as floats, empty cells as None."""
    def value(text):
        if text == "":
            return None
        if text in ("True", "False"):
            return text == "True"
        try:
            return float(text)
        except ValueError:
            return text
    return [{k: value(v) for k, v in r.items()} for r in csv.DictReader(path.read_text().splitlines())]


def _study_files(out) -> set:
    """The files a study wrote, the cache apart (its names carry the code fingerprint)."""
    return {str(p.relative_to(out)) for p in out.rglob("*") if p.is_file() and p.relative_to(out).parts[0] != "cache"}


def assert_unchanged(out, kind: str, json_name: str, csv_rows: dict) -> None:
    """The run in ``out`` wrote the files of the reference run of ``kind`` (and its table as JSON, new
    for some kinds), the same JSON, and CSV tables with the same columns and — against the
    reference's full precision (``csv_rows``: file name → the rows' full-precision values in the old
    JSON, or None where the old CSV held them) — the same values."""
    ref = STUDIES / kind
    old_files = {f for f in ref.joinpath("files.txt").read_text().split() if not f.startswith("cache/")}
    assert _study_files(out) - {json_name} == old_files - SCRIPT_FILES - {json_name}
    old_json = json.loads(ref.joinpath("table.json").read_text())
    new_json = json.loads((out / json_name).read_text())
    assert_same_json({k: v for k, v in new_json.items() if k not in VOLATILE},
                     {k: v for k, v in old_json.items() if k not in VOLATILE}, kind)
    for name, full in csv_rows.items():
        new, old = _cells(out / name), _cells(ref / name)
        assert [list(r) for r in new] == [list(r) for r in old], name  # the same columns, the same rows
        if full is not None:
            old = [{k: row.get(k, cells[k]) for k in cells} for row, cells in zip(full(old_json), old)]
        assert_same_json(new, old, name)


def test_the_quick_studys_csv_equals_its_reference(quick_study_dir):
    """The README's main job writes the quick study's CSV of before the change."""
    out, proc = quick_study_dir
    assert proc.returncode == 0, proc.stderr
    assert_unchanged(out, "quick", "sensitivity.json", {"sensitivity.csv": None})


def test_the_flap_study_writes_what_it_wrote(flap_run):
    assert_unchanged(flap_run[0], "flap", "flap_study.json", {"flap_study.csv": lambda j: j["rows"]})


def test_the_thrust_study_writes_what_it_wrote(thrust_run):
    assert_unchanged(thrust_run[0], "thrust", "thrust_study.json", {"thrust_study.csv": lambda j: j["rows"]})


def test_the_wingtip_study_writes_what_it_wrote(wingtip_run):
    assert_unchanged(wingtip_run, "wingtip", "wingtip_study.json", {"wingtip_study.csv": lambda j: j["rows"]})


def test_the_interaction_maps_write_what_they_wrote(screening_runs):
    maps, proc, _, _ = screening_runs
    assert proc.returncode == 0, proc.stderr
    cells = lambda j: [c for pair in j["pairs"] for c in pair["cells"]]  # noqa: E731
    assert_unchanged(maps, "interactions", "interactions.json", {"interactions.csv": cells})


def test_the_morris_screening_writes_what_it_wrote(screening_runs):
    _, _, morris, proc = screening_runs
    assert proc.returncode == 0, proc.stderr

    def effects(j):  # the effect rows in morris.csv's order: output (Δω_stab, V_F), then parameter
        rows = [j["effects"][output]["parameters"][name] for output in ("d_omega_stab_pct", "V_F_m_s")
                for name in j["parameters"]]
        return [dict(mu_star=p["mu_star"], mu=p["mu"], sigma=p["sigma"], sigma_over_mu_star=p["sigma"] / p["mu_star"])
                for p in rows]
    assert_unchanged(morris, "morris", "morris.json", {"morris_runs.csv": lambda j: j["runs"], "morris.csv": effects})
