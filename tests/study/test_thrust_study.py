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
from tmflutter.study.definition import Configuration, Study
from tmflutter.study.kinds.thrust import THRUST_AERO_MODELS, THRUST_COLUMNS, THRUST_POWERS_W, thrust_study
from tmflutter.study.run import plan_study, run_study

from support.helpers.studies import FAST


@pytest.fixture(scope="module")
def inputs(study_inputs):
    return study_inputs


def test_the_thrust_study_spans_powers_models_and_blades(inputs):
    study = thrust_study()
    assert len(study.configurations) == len(THRUST_POWERS_W) * len(THRUST_AERO_MODELS) * 2
    assert len(THRUST_POWERS_W) >= 6 and THRUST_POWERS_W[0] == 0.0 and THRUST_POWERS_W[-1] == 1e6
    plan = plan_study(study, inputs)
    assert not plan.failures
    for config, jobs in plan.tasks.items():
        kinds = {t.case.operating_point.trim for t in jobs}
        assert kinds == {"windmilling" if config.point.trim[1] is None else "power"}
        assert {t.case.aero_model for t in jobs} == {config.point.aero_model}
        assert len({t.case.operating_point.trim_target for t in jobs}) == 1  # the power held along the sweep


def test_thrust_study_csv_against_direct_identification_and_rerun(thrust_run, inputs):
    """Rows equal a direct identification's vertex and derivatives; each airspeed is trimmed to
    the configuration's power; a rerun computes nothing."""
    tmp_path, study, table = thrust_run
    configs = study.configurations
    assert not table.failures and len(table.rows) == 2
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
    assert float(row["omega_stab_rad_s"]) == pytest.approx(vertex.omega_stab_rad_s, rel=1e-12)
    assert float(row["thrust_N"]) == pytest.approx(direct.thrust_N[ref], rel=1e-12)
    assert float(row["Cn_theta"]) == pytest.approx(direct.derivatives()["Cn_theta"][ref], rel=1e-12)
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
    plain = plan_study(base, inputs).tasks
    powered = plan_study(replace(base, trim=("thrust", 2000.0)), inputs).tasks
    (a,), (b,) = plain.values(), powered.values()
    assert a[0].key != b[0].key
    assert b[0].case.operating_point.trim == "thrust" and b[0].case.operating_point.trim_target == 2000.0
    assert a[0].case.operating_point.trim == "windmilling" and a[0].case.operating_point.trim_target is None
