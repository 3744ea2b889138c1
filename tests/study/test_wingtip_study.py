"""The wingtip study on a reduced grid from the command line (tests/study/conftest.py): every output
written, the rows consistent with the trims that made them, a rerun answered from the cache, a lost
cache entry recomputed alone — and the grid and its pitch rows as the study defines them."""

import csv
import math

import numpy as np
import pytest

from tmflutter.cli import main
from tmflutter.io.hdf5 import read_transfer_matrix
from tmflutter.study.definition import Study
from tmflutter.study.kinds.wingtip import (WINGTIP_COLLECTIVE_OFFSETS_DEG, WINGTIP_COLUMNS, WINGTIP_NACELLE_SCALES,
                                           WINGTIP_RPM_FRACTIONS, wingtip_configurations, wingtip_study)

from support.helpers.studies import WINGTIP_GRID as GRID

# the columns of docs/studies.md#wingtip-study that come first
FIRST_COLUMNS = ("nacelle_stiffness_scale", "rpm_fraction", "trim", "collective_deg", "V_F_m_s", "flutter_frequency_hz",
                 "critical_mode", "min_damping_ratio_at_cruise")


def test_the_study_grid_is_the_documented_one():
    study = wingtip_study()
    configs = study.configurations
    assert WINGTIP_NACELLE_SCALES == (1.0, 0.18, 0.15, 0.12, 0.05)
    assert WINGTIP_RPM_FRACTIONS == (1.0, 0.9, 0.81, 0.75, 0.66, 0.5)
    assert min(WINGTIP_COLLECTIVE_OFFSETS_DEG) == -4.0 and max(WINGTIP_COLLECTIVE_OFFSETS_DEG) == 12.0
    # the weakened mount's full-rpm windmilling row is the mount row itself (once)
    assert len(configs) == len(set(configs)) == 5 + 5 + 5
    speeds = [f * 77.2 for f in study.airspeed_factors]
    assert min(speeds) == pytest.approx(0.25 * 77.2) and max(speeds) == pytest.approx(1.5 * 77.2)
    assert any(math.isclose(v, 110.0) for v in speeds)
    assert wingtip_configurations((1.0,), (), (), 0.05) == configs[:1]


@pytest.fixture(scope="module")
def study_dir(wingtip_run):
    return wingtip_run


def _rows(out):
    return list(csv.DictReader((out / "wingtip_study.csv").open()))


def test_the_study_writes_every_output(study_dir):
    for name in ("wingtip_study.csv", "report.md", "wingtip_vg_nacelle.png", "wingtip_vg_rpm.png",
                 "wingtip_vg_collective.png"):
        assert (study_dir / name).stat().st_size > 0, name
    rows = _rows(study_dir)
    assert tuple(rows[0])[:len(FIRST_COLUMNS)] == FIRST_COLUMNS and tuple(rows[0]) == WINGTIP_COLUMNS
    assert [(float(r["nacelle_stiffness_scale"]), float(r["rpm_fraction"]), r["trim"]) for r in rows] == [
        (1.0, 1.0, "windmilling"), (0.05, 1.0, "windmilling"), (0.05, 0.75, "windmilling"), (0.05, 1.0, "collective")]
    report = (study_dir / "report.md").read_text()
    assert "wingtip_vg_rpm.png" in report and "| 5 % | 75 % | windmilling |" in report


def test_rows_follow_from_their_trims(study_dir):
    """The pitch held at the windmilling one of 110 m/s is windmilling there: the same collective,
    thrust and least damping at 110 m/s as the windmilling row; below 110 m/s it drives the
    propeller (positive thrust), and its range starts where the pitch stays within the polar.  The
    75 % rpm row's transfer matrix turns at 75 % of 2250 rpm, and every X3 identification is
    isotropic (mirrored pulses)."""
    stiff, wind, slow, pitch = _rows(study_dir)
    assert float(pitch["collective_offset_deg"]) == 0.0
    assert float(pitch["collective_deg"]) == pytest.approx(float(wind["collective_deg"]), abs=1e-9)
    assert float(pitch["thrust_N"]) == pytest.approx(float(wind["thrust_N"]), rel=1e-6)
    for column in ("min_damping_ratio_at_110_m_s", "engine_damping_ratio_at_110_m_s"):
        assert float(pitch[column]) == pytest.approx(float(wind[column]), abs=1e-6), column
    assert float(pitch["V_min_m_s"]) == pytest.approx(77.2) and float(wind["V_min_m_s"]) == pytest.approx(19.3)
    tms = {p.name: read_transfer_matrix(p) for p in (study_dir / "transfer_matrices").glob("*.h5")}
    fixed = next(tm for name, tm in tms.items() if "collective" in name)
    assert fixed.trim == "collective" and fixed.thrust_N[0] > 500.0
    assert max(tm.rotor_speed_rad_s[0] for tm in tms.values()) == pytest.approx(2250 * math.pi / 30)
    assert min(tm.rotor_speed_rad_s[0] for tm in tms.values()) == pytest.approx(0.75 * 2250 * math.pi / 30)
    # the fast method measures isotropy on the study's first nominal (and what shares its runs): there
    # to 1e-6; the others' z and ψ columns are made by it (not measured: NaN)
    measured = [name for name, tm in tms.items() if np.isfinite(tm.isotropy_error).all()]
    assert measured and all(float(tms[name].isotropy_error.max()) < 1e-6 for name in measured)
    assert all(np.isnan(tm.isotropy_error).all() for name, tm in tms.items() if name not in measured)
    assert all(tm.settings.get("pulse_pair", "").startswith("H = (H(+a) + H(-a))") for tm in tms.values())
    # the two mount scales share one identification (run once): the same transfer matrix
    same = [tm for name, tm in tms.items() if name.startswith("windmilling-nacelle") and "-rpm1-" in name]
    assert len(same) == 2 and same[0].inputs_sha256 == same[1].inputs_sha256
    assert float(stiff["V_min_m_s"]) == pytest.approx(19.3) and stiff["unstable_from_start"] == "False"
    # the fixed pitch drives the propeller at cruise, the range's first airspeed: its engine pitch
    # mode is unstable there, and V_F is that airspeed as a bound
    assert float(pitch["engine_damping_ratio_at_cruise"]) < 0.0
    assert pitch["unstable_from_start"] == "True" and float(pitch["V_F_m_s"]) == pytest.approx(77.2)
    assert pitch["critical_mode"] == "engine pitch 1"


def test_a_rerun_is_answered_from_the_cache_and_a_lost_entry_recomputed(study_dir, capsys):
    before = (study_dir / "wingtip_study.csv").read_text()
    capsys.readouterr()
    assert main(["sensitivity", "--study", "wingtip", *GRID, "--quiet", "-o", str(study_dir)]) == 0
    assert "0 identifications computed, 18 reused; 0 evaluations computed, 4 reused" in capsys.readouterr().err
    assert (study_dir / "wingtip_study.csv").read_text() == before
    lost = sorted((study_dir / "cache" / "identify").glob("*.h5"))[0]
    lost.unlink()
    for entry in (study_dir / "cache" / "evaluate").glob("*.json"):
        entry.unlink()
    # on two processes as the first run (the pool's workers sum with one BLAS thread: a serial run
    # differs in the last digits of the full-precision CSV)
    assert main(["sensitivity", "--study", "wingtip", *GRID, "--jobs", "2", "--quiet", "-o", str(study_dir)]) == 0
    assert "1 identifications computed, 17 reused; 4 evaluations computed" in capsys.readouterr().err
    assert (study_dir / "wingtip_study.csv").read_text() == before


def test_a_failed_shared_identification_fails_every_configuration_that_shares_it(tmp_path, monkeypatch):
    """Two mount scales share their identifications; one of them fails (a stand-in worker raises at
    1.5 × cruise): both configurations fail with that reason, no identification runs twice (the
    one still queued when both sharers have failed is cancelled), nothing is evaluated."""
    from tmflutter.errors import SimulationError
    from tmflutter.study import run as study_run
    from tmflutter.study.kinds.wingtip import wingtip_inputs
    from tmflutter.study.tasks import run_identification as real
    calls = []

    def worker(task):
        calls.append(task.case.operating_point.airspeed_m_s)
        if task.case.operating_point.airspeed_m_s > 100.0:
            raise SimulationError("the stand-in worker failed")
        return real(task)

    monkeypatch.setattr(study_run, "run_identification", worker)
    inputs = wingtip_inputs()
    configs = wingtip_configurations((1.0, 0.05), (), (), 0.05)
    study = Study("shared", configs, airspeed_factors=(1.0, 1.5), kind="wingtip",
                  settings_overrides={"rigid": {"record_s": 0.3, "df_hz": 0.5}})
    table = study_run.run_study(study, inputs, tmp_path / "out")
    assert len(calls) == len(set(calls)) and any(v > 100.0 for v in calls)  # each shared identification once
    assert table.rows == () and set(table.failures) == {c.name for c in configs}
    assert all("the stand-in worker failed" in why for why in table.failures.values())
    assert table.statistics["evaluations_computed"] == 0
