"""No behaviour change from the study kinds becoming objects: every kind's cache keys on its full
default grid, and a reduced grid's CSV, JSON and files, against what the code wrote before the
change (tests/reference/studies/README.md) — the keys exactly (with the code fingerprint held at a
constant, so that they depend on the inputs alone), every number to 1e-12 of its column's largest
value (the older CSV files of the flap, thrust, wingtip, interaction and Morris tables held 10
significant digits: their numbers are compared with the full-precision JSON of the same run)."""

import csv
import json
import math
from types import SimpleNamespace

import pytest

import tmflutter.study.evaluate as evaluate_module
import tmflutter.study.run as run_module
import tmflutter.study.tasks as tasks_module
from tmflutter.identify import inputs_digest
from tmflutter.study.kind import StudyRequest
from tmflutter.study.kinds.flap import HubSetting, flap_study
from tmflutter.study.kinds.thrust import thrust_configurations, thrust_study
from tmflutter.study.outputs import context_of, write_outputs
from tmflutter.study.registry import kind_named
from tmflutter.study.run import plan_study, run_plan

from support import REFERENCE

STUDIES = REFERENCE / "studies"
FIXED = "fingerprint-held-constant"  # what the reference's keys were computed with
RTOL = 1e-12
# the modules that look the code fingerprint up
FINGERPRINTED = (tasks_module, evaluate_module, run_module)
# the reference script's own files, not the study's
SCRIPT_FILES = {"stdout.json", "exit_code"}


@pytest.fixture
def fixed_fingerprint(monkeypatch):
    """Cache keys that depend on the inputs alone (the code fingerprint held at the reference's)."""
    for module in FINGERPRINTED:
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
    kind = kind_named(kind_name)
    study, inputs = kind.make(StudyRequest(options=options))
    assert keys_of(plan_study(study, inputs)) == json.loads((STUDIES / "keys" / f"{name}.json").read_text())


def _rows(path) -> list[dict]:
    return list(csv.DictReader(path.read_text().splitlines()))


def _assert_close(new, old, scale, what):
    """``new`` equals ``old``: numbers to RTOL of ``scale`` (their column's largest), text exactly."""
    if isinstance(old, bool) or not isinstance(old, (int, float)):
        assert new == old, what
        return
    assert isinstance(new, (int, float)) and not isinstance(new, bool), what
    assert abs(new - old) <= RTOL * max(scale, abs(old)), (what, new, old)


def _number(text: str):
    if text == "":
        return None
    try:
        return float(text)
    except ValueError:
        return {"True": True, "False": False}.get(text, text)


def assert_same_table(new_rows: list[dict], old_rows: list[dict], what: str) -> None:
    """Two tables of dicts with the same keys and rows, equal as ``_assert_close`` says."""
    assert len(new_rows) == len(old_rows), what
    assert [list(r) for r in new_rows] == [list(r) for r in old_rows], what
    for key in old_rows[0] if old_rows else ():
        scale = max((abs(r[key]) for r in old_rows if isinstance(r[key], (int, float))
                     and not isinstance(r[key], bool)), default=0.0)
        for i, (a, b) in enumerate(zip(new_rows, old_rows)):
            _assert_close(a[key], b[key], scale, (what, i, key))


def assert_same_json(new, old, what="") -> None:
    """Two JSON trees equal, their numbers to RTOL of each list's largest (a row's own column)."""
    if isinstance(old, dict):
        assert isinstance(new, dict) and set(new) == set(old), (what, set(new) ^ set(old))
        for k in old:
            assert_same_json(new[k], old[k], f"{what}/{k}")
    elif isinstance(old, list):
        assert isinstance(new, list) and len(new) == len(old), what
        if old and all(isinstance(x, dict) for x in old):
            for i, (a, b) in enumerate(zip(new, old)):
                assert_same_json(a, b, f"{what}[{i}]")
            return
        numbers = [abs(x) for x in old if isinstance(x, (int, float)) and not isinstance(x, bool)]
        for i, (a, b) in enumerate(zip(new, old)):
            if isinstance(b, (dict, list)):
                assert_same_json(a, b, f"{what}[{i}]")
            else:
                _assert_close(a, b, max(numbers, default=0.0), f"{what}[{i}]")
    else:
        _assert_close(new, old, 0.0, what)


VOLATILE = {"statistics"}  # run times and tallies


def assert_same_outputs(out, kind: str, csv_names, rows_key=None):
    """The run in ``out`` wrote what the reference run of ``kind`` wrote: the same files (and cache
    entries), the same CSV tables and JSON."""
    ref = STUDIES / kind
    old_files = set(ref.joinpath("files.txt").read_text().split()) - SCRIPT_FILES
    new_files = {str(p.relative_to(out)) for p in out.rglob("*") if p.is_file()}
    # added by the one output scaffold: every kind's table as JSON
    assert new_files - old_files <= {f"{kind}_study.json"} and old_files <= new_files, new_files ^ old_files
    new_json = json.loads((out / table_json_name(out)).read_text())
    old_json = json.loads(ref.joinpath("table.json").read_text())
    assert_same_json({k: v for k, v in new_json.items() if k not in VOLATILE},
                     {k: v for k, v in old_json.items() if k not in VOLATILE}, kind)
    for name in csv_names:
        new = [{k: _number(v) for k, v in r.items()} for r in _rows(out / name)]
        old_text = [{k: _number(v) for k, v in r.items()} for r in _rows(ref / name)]
        assert [list(r) for r in new] == [list(r) for r in old_text], name  # the same columns in the same order
        if rows_key is not None:  # the old file's numbers were rounded: the JSON's full precision instead
            old = [{k: (row.get(k) if k in row else text[k]) for k in text}
                   for row, text in zip(rows_key(old_json), old_text)]
        else:
            old = old_text
        assert_same_table(new, old, name)


def table_json_name(out):
    names = [p.name for p in out.glob("*.json")]
    assert len(names) == 1, names
    return names[0]


def run_reduced(study, inputs, out):
    plan = plan_study(study, inputs)
    table = run_plan(plan, out)
    write_outputs(table, out, context_of(plan.study, plan.inputs, "g5"))
    return table


REDUCED_FLAP = (HubSetting("articulated", 0.12, 1.1, 0.0), HubSetting("articulated", 0.0, None, 0.05),
                HubSetting("gimbal", 0.0, 1.3, 0.1, delta3_deg=15.0))


def test_the_flap_study_writes_what_it_wrote(tmp_path, fixed_fingerprint):
    _, inputs = kind_named("flap").make(StudyRequest())
    run_reduced(flap_study(hubs=REDUCED_FLAP), inputs, tmp_path)
    assert_same_outputs(tmp_path, "flap", ["flap_study.csv"], lambda j: j["rows"])


def test_the_thrust_study_writes_what_it_wrote(tmp_path, fixed_fingerprint):
    _, inputs = kind_named("thrust").make(StudyRequest())
    configs = thrust_configurations(powers_W=(0.0, 400e3), blades=("rigid",))
    configs = tuple(c for c in configs if (c.point.aero_model == "unsteady") == (c.point.trim[1] is None))
    run_reduced(thrust_study(configurations=configs, airspeed_factors=(0.75, 1.0)), inputs, tmp_path)
    assert_same_outputs(tmp_path, "thrust", ["thrust_study.csv"], lambda j: j["rows"])


def test_the_wingtip_study_writes_what_it_wrote(tmp_path, fixed_fingerprint):
    options = {"nacelle_scales": (0.15,), "rpm_fractions": (0.9,), "collective_offsets": (4.0,),
               "weakened_scale": 0.05}
    study, inputs = kind_named("wingtip").make(StudyRequest(options=options))
    run_reduced(study, inputs, tmp_path)
    assert_same_outputs(tmp_path, "wingtip", ["wingtip_study.csv"], lambda j: j["rows"])


@pytest.fixture(scope="module")
def screening_dirs(tmp_path_factory):
    """The reduced interaction maps, then the reduced Morris screening on their cache."""
    with pytest.MonkeyPatch.context() as mp:
        for module in FINGERPRINTED:
            mp.setattr(module, "code_fingerprint", lambda entries: FIXED)
        maps = tmp_path_factory.mktemp("interactions")
        study, inputs = kind_named("interactions").make(StudyRequest(options={
            "blades": "rigid", "quick": True, "pairs": (("CMa", "sweep"),), "levels": 2}))
        run_reduced(study, inputs, maps)
        morris = tmp_path_factory.mktemp("morris")
        import shutil
        shutil.copytree(maps / "cache", morris / "cache")
        study, inputs = kind_named("morris").make(StudyRequest(options={
            "blades": "rigid", "quick": True, "parameters": ("CMa", "sweep"), "trajectories": 2}))
        run_reduced(study, inputs, morris)
    return maps, morris


def test_the_interaction_maps_write_what_they_wrote(screening_dirs):
    maps, _ = screening_dirs
    cells = lambda j: [c for pair in j["pairs"] for c in pair["cells"]]  # noqa: E731
    # (the reference's cache also held the quick study's entries it had reused)
    ref_cache = {f for f in (STUDIES / "interactions" / "files.txt").read_text().split() if f.startswith("cache/")}
    new_cache = {str(p.relative_to(maps)) for p in (maps / "cache").rglob("*") if p.is_file()}
    assert new_cache <= ref_cache
    assert_same_outputs_without_cache(maps, "interactions", ["interactions.csv"], cells)


def test_the_morris_screening_writes_what_it_wrote(screening_dirs):
    _, morris = screening_dirs
    assert_same_outputs_without_cache(morris, "morris", ["morris_runs.csv", "morris.csv"], None)
    # the run rows against the JSON's full precision
    new = json.loads((morris / "morris.json").read_text())["runs"]
    old = json.loads((STUDIES / "morris" / "table.json").read_text())["runs"]
    assert_same_json(new, old, "runs")


def assert_same_outputs_without_cache(out, kind, csv_names, rows_key):
    """As ``assert_same_outputs``, the cache compared apart (a study reusing another's cache)."""
    ref = STUDIES / kind
    old_files = {f for f in ref.joinpath("files.txt").read_text().split() if not f.startswith("cache/")}
    new_files = {str(p.relative_to(out)) for p in out.rglob("*") if p.is_file() and not str(
        p.relative_to(out)).startswith("cache/")}
    assert new_files == old_files - SCRIPT_FILES, new_files ^ (old_files - SCRIPT_FILES)
    new_json = json.loads((out / f"{kind}.json").read_text())
    old_json = json.loads(ref.joinpath("table.json").read_text())
    assert_same_json({k: v for k, v in new_json.items() if k not in VOLATILE},
                     {k: v for k, v in old_json.items() if k not in VOLATILE}, kind)
    for name in csv_names:
        new = [{k: _number(v) for k, v in r.items()} for r in _rows(out / name)]
        old_text = [{k: _number(v) for k, v in r.items()} for r in _rows(ref / name)]
        assert [list(r) for r in new] == [list(r) for r in old_text], name
        old = old_text if rows_key is None else [
            {k: (row.get(k) if k in row else text[k]) for k in text} for row, text in zip(rows_key(old_json), old_text)]
        if rows_key is None:  # 10 significant digits in the old file
            for i, (a, b) in enumerate(zip(new, old)):
                for k in b:
                    if isinstance(b[k], float):
                        assert math.isclose(a[k], b[k], rel_tol=6e-10, abs_tol=1e-12), (name, i, k)
                    else:
                        assert a[k] == b[k], (name, i, k)
        else:
            assert_same_table(new, old, name)


def test_the_quick_studys_csv_equals_its_reference(quick_study_dir):
    """The README's main job writes the quick study's CSV of before the change, to RTOL."""
    out, proc = quick_study_dir
    assert proc.returncode == 0, proc.stderr
    new = [{k: _number(v) for k, v in r.items()} for r in _rows(out / "sensitivity.csv")]
    old = [{k: _number(v) for k, v in r.items()} for r in _rows(STUDIES / "quick" / "sensitivity.csv")]
    assert_same_table(new, old, "sensitivity.csv")
    files = {str(p.relative_to(out)) for p in out.rglob("*") if p.is_file() and not str(p.relative_to(out)).startswith("cache/")}
    old_files = {f for f in (STUDIES / "quick" / "files.txt").read_text().split() if not f.startswith("cache/")}
    assert files == old_files - SCRIPT_FILES
