"""The sensitivity study: its bookkeeping against hand-computed changes, caching and resume, and
identical results from every way of running it."""

import csv
import json
import math
import os
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from tmflutter.derivatives import PITCH_DERIVATIVES
from tmflutter.errors import InputError
from tmflutter.identify import identify, inputs_digest
from tmflutter.inputs.case import Case
from tmflutter.study.definition import Configuration, Study
from tmflutter.study.evaluate import ConfigurationResult
from tmflutter.study.kinds.sensitivity import paper_study, quick_study
from tmflutter.study.outputs import render_report, write_outputs
from tmflutter.study.run import plan_study, run_study
from tmflutter.study.table import SensitivityTable
from tmflutter.study.tasks import IdentificationTask
from tmflutter.transfer_matrix import combine_operating_points

from support import ROOT, assert_same_csv, cases
from support.helpers.tiny_study import PYLON, run_tiny, tiny_inputs, tiny_study, tiny_tasks

@pytest.fixture(scope="module")
def tiny_serial(tmp_path_factory):
    out = tmp_path_factory.mktemp("tiny_serial")
    return out, run_tiny(out)


# ---- bookkeeping, on results made up by hand ---------------------------------------------------

def _result(variant, blades, omega, V_F, scale=1.0, V_max=170.4):
    base = {"Cy_theta": -0.04, "Cz_theta": -0.32, "Cm_theta": 0.01, "Cn_theta": 0.1, "Cy_q": 0.2, "Cz_q": -0.04,
            "Cm_q": -0.09, "Cn_q": 0.016}
    return ConfigurationResult(variant, blades, omega, "backward", V_F, 4.0, "mode", V_max,
                               {k: v * scale for k, v in base.items()}, 30.0, 1e-3, 1e-6, "x")


def report(table, context) -> str:
    """The report.md text of a table made up by hand."""
    return render_report(table, context, [], Path("."))


def _table(results):
    configs = tuple(Configuration(r.variant, r.blades) for r in results)
    return SensitivityTable.from_results(Study("hand", configs), {Configuration(r.variant, r.blades): r for r in results},
                                         {})


def test_changes_against_the_nominal_of_the_same_blade_model():
    table = _table([_result("nominal", "rigid", 50.0, 140.0), _result("X_plus", "rigid", 52.0, 137.5, scale=1.1),
                    _result("nominal", "elastic", 40.0, 160.0), _result("X_plus", "elastic", 39.0, 161.0, scale=0.8)])
    r = table.row("X_plus", "rigid")
    assert r.d_omega_stab == pytest.approx(0.04)          # (52 − 50)/50, positive = less stable
    assert r.dV_F_m_s == pytest.approx(-2.5)              # 137.5 − 140
    for n in PITCH_DERIVATIVES:                            # every derivative scaled by 1.1: +10 %
        assert r.d_derivatives[n] == pytest.approx(0.1)
    e = table.row("X_plus", "elastic")
    assert e.d_omega_stab == pytest.approx(-0.025) and e.dV_F_m_s == pytest.approx(1.0)
    assert e.d_derivatives["Cz_theta"] == pytest.approx(-0.2)
    assert table.row("nominal", "elastic").d_omega_stab == 0.0


def test_no_flutter_in_range_gives_a_lower_bound_not_a_number():
    table = _table([_result("nominal", "rigid", 50.0, 160.0), _result("X_plus", "rigid", 49.0, math.nan)])
    r = table.row("X_plus", "rigid")
    assert math.isnan(r.dV_F_m_s) and r.dV_F_bound_m_s == pytest.approx(10.4)
    lines = table.to_csv().splitlines()
    cells = dict(zip(lines[0].split(","), lines[2].split(",")))
    assert cells["V_F_m_s"] == "" and cells["dV_F_m_s"] == "" and float(cells["V_max_m_s"]) == 170.4
    assert "> 170.4" in report(table, {}) and "> +10.40" in report(table, {})


def test_a_nominal_derivative_at_rounding_level_has_no_relative_change():
    """Quasi-steady rigid Cyθ and Cmθ are zero to ~1e-10: dividing by them would chart 1e9 %."""
    nominal = _result("nominal", "rigid", 50.0, 140.0)
    nominal = replace(nominal, derivatives=dict(nominal.derivatives, Cm_theta=-5e-11))
    variant = _result("X_plus", "rigid", 50.5, 140.0)
    table = _table([nominal, replace(variant, derivatives=dict(variant.derivatives, Cm_theta=9e-4))])
    r = table.row("X_plus", "rigid")
    assert math.isnan(r.d_derivatives["Cm_theta"]) and r.d_derivatives["Cz_theta"] == 0.0
    assert "| n/a |" in report(table, {})


def test_a_failed_configuration_keeps_its_row():
    results = [_result("nominal", "rigid", 50.0, 140.0)]
    configs = (Configuration("nominal", "rigid"), Configuration("X_plus", "rigid"))
    table = SensitivityTable.from_results(Study("hand", configs), {configs[0]: results[0]},
                                          {"X_plus-rigid": "identification at V = 35.5 m/s: trim, no root"})
    rows = list(csv.reader(table.to_csv().splitlines()))
    assert [r[0] for r in rows[1:]] == ["nominal", "X_plus"]
    assert rows[2][-1] == "failed: identification at V = 35.5 m/s: trim, no root" and rows[2][2] == ""
    assert rows[1][-1] == "ok"


def test_antisymmetry_flags_only_the_nonlinear_pair():
    table = _table([_result("nominal", "rigid", 50.0, 140.0),
                    _result("A_plus", "rigid", 51.0, 141.0), _result("A_minus", "rigid", 49.02, 139.0),  # linear
                    _result("B_plus", "rigid", 51.0, 140.0), _result("B_minus", "rigid", 50.5, 140.0)])  # both up
    flags = table.antisymmetry_flags()
    assert [(f.parameter, f.quantity) for f in flags] == [("B", "d_omega_stab")]
    assert flags[0].asymmetry == pytest.approx(1.5)   # |2 % + 1 %| / 2 %
    assert "| B | rigid | d_omega_stab |" in report(table, {})


def test_csv_has_the_spec_columns_and_round_trips():
    table = _table([_result("nominal", "rigid", 50.0, 140.0), _result("X_plus", "rigid", 52.0, 137.5, scale=1.1)])
    lines = table.to_csv().splitlines()
    head = lines[0].split(",")
    assert head[:6] == ["variant", "blades", "omega_stab_rad_s", "d_omega_stab", "V_F_m_s", "dV_F_m_s"]
    assert head[6:22] == list(PITCH_DERIVATIVES) + [f"d_{n}" for n in PITCH_DERIVATIVES]
    cells = dict(zip(head, lines[2].split(",")))
    assert float(cells["omega_stab_rad_s"]) == 52.0 and float(cells["d_Cm_q"]) == pytest.approx(0.1, rel=1e-12)


def test_studies(variants):
    from tmflutter.study.registry import kind_named
    paper = paper_study(variants)
    blades = [c.blades for c in paper.configurations]
    # the variants of docs/models.md#blade-parameter-variants and the geometric sweep's two rows
    assert blades.count("rigid") == 17 and blades.count("elastic") == 23
    assert paper.airspeed_factors == (0.25, 0.5, 0.75, 1.0, 1.2) and paper.reference_index == 3
    quick = quick_study(variants)
    assert set(quick.configurations) < set(paper.configurations) and quick.settings_overrides
    with pytest.raises(InputError, match="unknown study"):
        kind_named("full")
    with pytest.raises(InputError, match="nominal rigid blade"):
        plan_study(Study("x", (Configuration("CMa_const_plus", "rigid"),)), tiny_inputs())
    with pytest.raises(InputError, match="reference airspeed factor"):
        Study("x", (Configuration("nominal", "rigid"),), airspeed_factors=(0.5, 1.2))


def test_cache_key_follows_every_input(g5, variants):
    prop, settings = g5
    base = Case(prop, prop.reference, "rigid", "unsteady", settings)
    task = IdentificationTask(Configuration("nominal", "rigid"), base)
    same = IdentificationTask(Configuration("nominal", "rigid"),
                              Case(prop, replace(prop.reference), "rigid", "unsteady", replace(settings)))
    assert task.key == same.key
    other_prop = variants["CMa_const_plus"].apply(prop, "rigid")
    changed = [replace(task, case=replace(base, propeller=other_prop)),
               replace(task, case=replace(base, aero_model="quasi-steady")),
               replace(task, case=base.at(replace(prop.reference, airspeed_m_s=100.0))),
               replace(task, case=replace(base, settings=replace(settings, record_s=0.9))),
               replace(task, configuration=Configuration("nominal", "elastic"),
                       case=replace(base, blades="elastic"))]
    keys = {t.key for t in changed}
    assert len(keys) == len(changed) and task.key not in keys


def test_evaluation_key_follows_every_input():
    from tmflutter.inputs.pylon import PylonModel
    from tmflutter.study.evaluate import evaluation_key
    base = ("a" * 64, PylonModel(), "b" * 64, 3, 1.0)
    key = evaluation_key(*base)
    assert evaluation_key(*base) == key
    variants = [("c" * 64,) + base[1:], (base[0], PylonModel(pivot_distance_m=1.2)) + base[2:],
                base[:2] + ("d" * 64,) + base[3:], base[:3] + (2, 1.0), base[:4] + (2.0,)]
    keys = {evaluation_key(*v) for v in variants}
    assert len(keys) == len(variants) and key not in keys


def test_combined_operating_points_equal_one_identification(g5):
    """The study identifies each operating point on its own; combined, they must be what one
    identification of all of them gives (the slower obvious way)."""
    prop, settings = g5
    settings = replace(settings, record_s=0.4, df_hz=0.5)
    ops = [replace(prop.reference, airspeed_m_s=v) for v in (120.0, 142.0)]
    at_once = identify(cases(prop, settings, "rigid", "unsteady", ops))
    parts = [identify(cases(prop, settings, "rigid", "unsteady", [op])) for op in ops]
    combined = combine_operating_points(parts, inputs_digest(cases(prop, settings, "rigid", "unsteady", ops)))
    for name in ("H", "H_inertial", "collective_rad", "thrust_N", "linearity_error", "isotropy_error", "airspeed_m_s"):
        np.testing.assert_array_equal(getattr(combined, name), getattr(at_once, name))
    assert combined.inputs_sha256 == at_once.inputs_sha256
    assert combined.polar_inertia_kg_m2 == at_once.polar_inertia_kg_m2


# ---- running the study --------------------------------------------------------------------------

def test_tiny_study_results_and_outputs(tiny_serial, g5):
    out, table = tiny_serial
    assert not table.failures
    assert table.statistics["identifications_computed"] == 6 and table.statistics["identifications_reused"] == 0
    # the pylon vertex and the derivatives of the study's nominal row are those of its own H
    from tmflutter.analysis.pylon import find_f_stab
    from tmflutter.inputs.pylon import PylonModel
    from tmflutter.io.hdf5 import read_transfer_matrix
    tm = read_transfer_matrix(out / "transfer_matrices" / "nominal-rigid.h5")
    nominal = table.row("nominal", "rigid").result
    assert nominal.omega_stab_rad_s == find_f_stab(tm, PylonModel.from_toml(PYLON), 1).omega_stab_rad_s
    assert nominal.derivatives["Cz_theta"] == tm.derivatives().values["Cz_theta"][1]
    # against the full settings' values (docs/results.md): coarse settings move ω_stab < 0.1 %, V_F < 0.5 m/s
    assert nominal.omega_stab_rad_s == pytest.approx(56.174, rel=1e-3)
    assert nominal.V_F_m_s == pytest.approx(142.70, abs=0.5)
    # CMa only moves the section moment: the lift derivatives stay, the pitching moment follows
    r = table.row("CMa_const_plus", "rigid")
    assert abs(r.d_derivatives["Cz_theta"]) < 1e-6 and abs(r.d_derivatives["Cy_q"]) < 1e-6
    assert r.d_derivatives["Cm_theta"] > 0.01
    paths = write_outputs(table, out, {"propeller": "g5"})
    assert all(p.stat().st_size > 0 for p in paths)
    assert json.loads((out / "sensitivity.json").read_text())["rows"][1]["variant"] == "CMa_const_plus"


def test_rerun_reuses_everything_and_a_damaged_entry_is_recomputed(tiny_serial, tmp_path):
    import shutil
    out, table = tiny_serial
    copy = tmp_path / "study"
    shutil.copytree(out, copy)
    victim = sorted((copy / "cache" / "identify").glob("*.h5"))[0]
    victim.write_bytes(victim.read_bytes()[:1000])  # a truncated file, as a full disk would leave
    again = run_tiny(copy)
    st = again.statistics
    assert (st["identifications_computed"], st["identifications_reused"]) == (1, 5)
    _assert_same_results(again, table)


def _child_env():
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT / "tests"), env.get("PYTHONPATH", "")])
    return env


def test_killed_study_resumes_without_redoing_finished_work(tiny_serial, tmp_path):
    """SIGKILL a study after its second identification, start it again: the finished ones are
    reused untouched, nothing is half-written, the results equal an uninterrupted run."""
    out = tmp_path / "killed"
    child = subprocess.Popen([sys.executable, "-c", f"from support.helpers.tiny_study import run_tiny; run_tiny({str(out)!r})"],
                             env=_child_env(), cwd=ROOT, stderr=subprocess.PIPE, start_new_session=True)
    cache = out / "cache" / "identify"
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and child.poll() is None:
        if cache.is_dir() and len(list(cache.glob("*.h5"))) >= 2:
            break
        time.sleep(0.05)
    os.killpg(child.pid, signal.SIGKILL)
    child.wait()
    before = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in cache.glob("*.h5")}
    assert 2 <= len(before) < 6, f"the child finished too soon or too late ({len(before)} identifications)"
    # what a kill during a write, or a full disk, leaves: a temporary file and a truncated entry
    (cache / ".junk.h5.part").write_bytes(b"\x89HDF half")
    keys = [t.key for _, tasks in tiny_tasks() for t in tasks]
    damaged = next(k for k in keys if f"{k}.h5" not in before)
    (cache / f"{damaged}.h5").write_bytes(b"\x89HDF\r\n\x1a\n" + bytes(200))
    events = []
    table = run_tiny(out, on_identified=lambda task, reused: events.append((task.key, reused)))
    reused = {k for k, r in events if r}
    computed = [k for k, r in events if not r]
    assert {f"{k}.h5" for k in reused} == set(before)                  # everything finished was reused ...
    assert len(computed) == 6 - len(before) and not reused & set(computed)  # ... and nothing redone
    assert damaged in computed                                          # the damaged entry was not trusted
    for p in cache.glob("*.h5"):
        if p.name in before:
            assert (p.stat().st_ino, p.stat().st_mtime_ns) == before[p.name]
    assert not list(out.rglob("*.part"))
    _assert_same_results(table, tiny_serial[1])


def test_ctrl_c_keeps_what_the_workers_finish(tiny_serial, tmp_path):
    """Interrupted with two worker processes busy, the study caches the identifications that were
    running; the restart computes only the rest."""
    out = tmp_path / "interrupted"
    state = {"n": 0}

    def interrupt(task, reused):
        state["n"] += 1
        if state["n"] == 2:
            raise KeyboardInterrupt
    with pytest.raises(KeyboardInterrupt):
        run_tiny(out, jobs=2, on_identified=interrupt)
    cached = len(list((out / "cache" / "identify").glob("*.h5")))
    assert cached >= 3  # the two finished and at least the one running on the other worker
    table = run_tiny(out)
    assert (table.statistics["identifications_reused"], table.statistics["identifications_computed"]) == \
        (cached, 6 - cached)
    _assert_same_results(table, tiny_serial[1])


def test_a_configuration_that_cannot_be_made_fails_alone(tmp_path):
    """Elastic blades of a propeller without stiffness data: that configuration's row says why,
    the rigid ones run."""
    inputs = tiny_inputs()
    prop = inputs.propeller
    inputs = replace(inputs, propeller=replace(prop, blade=replace(prop.blade, elastic=None)))
    study = replace(tiny_study(), configurations=(Configuration("nominal", "rigid"), Configuration("nominal", "elastic")),
                    airspeed_factors=(1.0, 1.2))
    table = run_study(study, inputs, tmp_path / "s")
    assert list(table.failures) == ["nominal-elastic"] and "[blade.elastic]" in table.failures["nominal-elastic"]
    assert math.isfinite(table.row("nominal", "rigid").result.omega_stab_rad_s)
    assert "failed: identification: elastic blades need" in table.to_csv().splitlines()[2]


def test_one_study_per_directory(tmp_path):
    from tmflutter.io.files import directory_lock
    with directory_lock(tmp_path):
        with pytest.raises(InputError, match="another tmflutter study is running"):
            run_tiny(tmp_path)


def _cached_H(out):
    from tmflutter.io.hdf5 import read_transfer_matrix
    return {p.name: read_transfer_matrix(p).H for p in sorted((Path(out) / "cache" / "identify").glob("*.h5"))}


def test_two_processes_and_a_dask_cluster_give_identical_results(tiny_serial, tmp_path):
    distributed = pytest.importorskip("distributed")
    out1, serial = tiny_serial
    pool = run_tiny(tmp_path / "jobs2", jobs=2)
    # a LocalCluster's nannies set OMP_NUM_THREADS=1 (and the like) in this process's environment for
    # their workers and leave them there: every later subprocess of the session would run on one BLAS
    # thread (the wingtip notebook took 34 s instead of 17 s)
    environment = dict(os.environ)
    try:
        with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                      dashboard_address=None) as cluster:
            dask = run_tiny(tmp_path / "dask", scheduler=cluster.scheduler_address)
    finally:
        os.environ.clear()
        os.environ.update(environment)
    assert dask.statistics["workers"].startswith("Dask cluster") and pool.statistics["workers"] == "2 local processes"
    reference = _cached_H(out1)
    for table, out in ((pool, tmp_path / "jobs2"), (dask, tmp_path / "dask")):
        _assert_same_results(table, serial)
        H = _cached_H(out)
        # The workers' single BLAS thread sums the transforms in another order (1e-14 of H with the
        # full method); the fast method's tail fit (an SVD of a Hankel matrix, run on one thread
        # everywhere) amplifies those roundings by its conditioning: 6e-12 measured in a clean-clone
        # CI run (3.6e-11 before the fit was held to one thread), so 1e-10 here.
        for name in H:
            assert np.max(np.abs(H[name] - reference[name])) <= 1e-10 * np.max(np.abs(reference[name]))


def _assert_same_results(a, b):
    """Same rows, same text cells, numbers equal to floating-point noise."""
    assert_same_csv(a.to_csv(), b.to_csv(), rel=1e-9, abs_=1e-9)


def test_unreachable_scheduler_is_one_clear_error(tmp_path):
    pytest.importorskip("distributed")
    with pytest.raises(InputError, match="cannot connect to the Dask scheduler"):
        run_tiny(tmp_path / "x", scheduler="tcp://127.0.0.1:9")


# ---- the command line ---------------------------------------------------------------------------

def test_quick_study_from_the_readme_command(quick_study_dir):
    out, proc = quick_study_dir
    assert proc.returncode == 0, proc.stderr
    for name in ("sensitivity.csv", "derivatives.png", "pylon.png", "aircraft.png", "report.md", "sensitivity.json"):
        assert (out / name).stat().st_size > 0, name
    for name in ("derivatives.png", "pylon.png", "aircraft.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"]({name})" in (out / "report.md").read_text()
    rows = list(csv.reader((out / "sensitivity.csv").read_text().splitlines()))
    assert len(rows) == 1 + 7
    cells = {(r[0], r[1]): dict(zip(rows[0], r)) for r in rows[1:]}
    nominal = cells[("nominal", "rigid")]
    assert float(nominal["omega_stab_rad_s"]) == pytest.approx(56.174, rel=1e-3)  # full settings, docs/results.md
    assert float(nominal["V_F_m_s"]) == pytest.approx(142.70, abs=0.5)
    # a small constant change of CMa moves the rigid rotor's vertex antisymmetrically
    up, down = (float(cells[(f"CMa_const_{s}", "rigid")]["d_omega_stab"]) for s in ("plus", "minus"))
    assert up * down < 0 and abs(up + down) < 0.05 * abs(up)
    assert (out / "transfer_matrices" / "sweep_plus-rigid.h5").exists()


@pytest.mark.parametrize("argv, message", [
    (["--study", "full"], "invalid choice"),
    (["--aircraft-model", "missing.h5"], "aircraft model file missing.h5 not found"),
    (["--propeller", "tests/conftest.py"], "conftest.py"),
    (["--jobs", "0"], "must be at least 1"),
])
def test_bad_sensitivity_arguments(argv, message, tmp_path):
    proc = subprocess.run([sys.executable, "-m", "tmflutter.cli", "sensitivity", *argv, "-o", str(tmp_path / "o")],
                          capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 2 and message in proc.stderr and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert not (tmp_path / "o" / "sensitivity.csv").exists()


def test_output_directory_that_is_a_file(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    proc = subprocess.run([sys.executable, "-m", "tmflutter.cli", "sensitivity", "--study", "quick", "-o", str(blocker)],
                          capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 2 and "a file is in the way" in proc.stderr, proc.stderr


def test_one_omega_stab_for_one_file(quick_study_dir, capsys):
    """The study's CSV and report, ``pylon --json`` and ``explain --json`` on the study's own transfer
    matrix give the same ω_stab (to 1e-9): one vertex solve for all of them."""
    from tmflutter.cli import main
    out, proc = quick_study_dir
    assert proc.returncode == 0, proc.stderr
    rows = {(r["variant"], r["blades"]): r for r in csv.DictReader((out / "sensitivity.csv").read_text().splitlines())}
    report = (out / "report.md").read_text()
    for variant, blades in (("nominal", "rigid"), ("CMa_const_plus", "elastic")):
        tm = out / "transfer_matrices" / f"{variant}-{blades}.h5"
        study = float(rows[(variant, blades)]["omega_stab_rad_s"])
        assert main(["pylon", str(tm), "--op", "3", "--json"]) == 0
        pylon = json.loads(capsys.readouterr().out)["omega_stab_rad_s"]
        assert main(["explain", str(tm), "--op", "3", "--json"]) == 0
        explain = json.loads(capsys.readouterr().out)["value"]
        assert pylon == pytest.approx(study, rel=1e-9) and explain == pytest.approx(study, rel=1e-9)
        assert f"| {variant} | {blades} | {study:.4f} |" in report
