"""The thrust study on the study machinery: its configurations, its CSV against a direct
identification, the power held along the airspeed sweep, a rerun from the cache, and a study-wide
trim that keys the cache."""

import csv
from dataclasses import replace

import pytest

from tmflutter.analysis.pylon import find_f_stab
from tmflutter.conventions import shaft_power
from tmflutter.identify import identify
from tmflutter.inputs.case import Case
from tmflutter.io.hdf5 import read_transfer_matrix
from tmflutter.study.definition import (THRUST_AERO_MODELS, THRUST_POWERS_W, Configuration, Study, StudyInputs)
from tmflutter.study.run import run_study
from tmflutter.study.thrust import THRUST_COLUMNS, write_thrust_outputs
from tmflutter.study.tasks import study_tasks

from support import AIRCRAFT_MODEL, G5, ROOT, VARIANTS

FAST = {"rigid": {"record_s": 0.5, "df_hz": 0.5}}


@pytest.fixture(scope="module")
def inputs():
    return StudyInputs.from_files(G5, VARIANTS, ROOT / "aircraft" / "pylon.toml", AIRCRAFT_MODEL)


def test_the_thrust_study_spans_powers_models_and_blades(inputs):
    study = Study.named("thrust", inputs.variants)
    assert len(study.configurations) == len(THRUST_POWERS_W) * len(THRUST_AERO_MODELS) * 2
    assert len(THRUST_POWERS_W) >= 6 and THRUST_POWERS_W[0] == 0.0 and THRUST_POWERS_W[-1] == 1e6
    tasks, failures = study_tasks(study, inputs)
    assert not failures
    for config, jobs in tasks.items():
        kinds = {t.case.operating_point.trim for t in jobs}
        assert kinds == {"windmilling" if config.trim[1] is None else "power"}
        assert {t.case.aero_model for t in jobs} == {config.aero_model}
        assert len({t.case.operating_point.trim_target for t in jobs}) == 1  # the power held along the sweep


def test_thrust_study_csv_against_direct_identification_and_rerun(tmp_path, inputs):
    """Rows equal a direct identification's vertex and derivatives; each airspeed is trimmed to
    the configuration's power; a rerun computes nothing."""
    configs = (Configuration("nominal", "rigid", aero_model="unsteady-inflow", trim=("power", 400e3)),
               Configuration("nominal", "rigid", aero_model="unsteady", trim=("windmilling", None)))
    study = Study("thrust", configs, "unsteady", airspeed_factors=(0.75, 1.0), aircraft=False, kind="thrust",
                  settings_overrides=FAST)
    table = run_study(study, inputs, tmp_path)
    assert not table.failures and len(table.rows) == 2
    write_thrust_outputs(table, tmp_path, {"propeller": "g5"})
    rows = list(csv.DictReader((tmp_path / "thrust_study.csv").open()))
    assert tuple(rows[0]) == THRUST_COLUMNS
    prop = inputs.propeller
    settings = study.settings(inputs.settings, "rigid")
    # both airspeeds identified together, as the study's file holds them: a file has one rotor
    # inertia, the first operating point's, and the power trim changes the collective (and I_x, by
    # 3e-4) between them — ω_stab at the reference point moves 2e-5 with it
    ops = [replace(prop.reference, airspeed_m_s=f * prop.reference.airspeed_m_s, trim="power", trim_target=400e3)
           for f in study.airspeed_factors]
    direct = identify([Case(prop, op, "rigid", "unsteady-inflow", settings) for op in ops])
    ref = list(study.airspeed_factors).index(1.0)
    vertex = find_f_stab(direct, inputs.pylon, ref)
    row = next(r for r in rows if r["aero"] == "unsteady-inflow")
    assert float(row["omega_stab_rad_s"]) == pytest.approx(vertex.omega_stab_rad_s, rel=1e-9)  # CSV: 10 digits
    assert float(row["thrust_N"]) == pytest.approx(direct.thrust_N[ref], rel=1e-9)
    assert float(row["Cn_theta"]) == pytest.approx(direct.derivatives()["Cn_theta"][ref], rel=1e-9)
    assert row["trim"] == "power" and float(row["target"]) == 400e3
    merged = read_transfer_matrix(tmp_path / "transfer_matrices" / f"{configs[0].name}.h5")
    power = shaft_power(merged.torque_Nm, merged.rotor_speed_rad_s, prop.spin_sign)
    assert merged.trim == "power" and power == pytest.approx([400e3, 400e3], rel=1e-6)
    windmill = next(r for r in rows if r["aero"] == "unsteady")
    assert windmill["target"] == "" and abs(float(windmill["torque_Nm"])) < 1e-3
    again = run_study(study, inputs, tmp_path)
    assert again.statistics["identifications_computed"] == 0 and again.statistics["evaluations_computed"] == 0


def test_a_study_wide_trim_keys_the_cache(tmp_path, inputs):
    """The same configuration with and without a study-wide trim are different identifications."""
    base = Study("t", (Configuration("nominal", "rigid"),), "unsteady", airspeed_factors=(1.0,), aircraft=False,
                 settings_overrides=FAST)
    plain = study_tasks(base, inputs)[0]
    powered = study_tasks(replace(base, trim=("thrust", 2000.0)), inputs)[0]
    (a,), (b,) = plain.values(), powered.values()
    assert a[0].key != b[0].key
    assert b[0].case.operating_point.trim == "thrust" and b[0].case.operating_point.trim_target == 2000.0
    assert a[0].case.operating_point.trim == "windmilling" and a[0].case.operating_point.trim_target is None
