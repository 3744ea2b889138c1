"""The flap study on the study machinery: its hubs' springs and dampers, the reachable grid, its CSV
against a direct identification, and a rerun from the cache (the reduced grid of conftest.py)."""

import csv
import math
from dataclasses import replace

import pytest

from tmflutter.analysis.pylon import find_f_stab
from tmflutter.identify import identify
from tmflutter.inputs.case import Case
from tmflutter.model.flap import flap_modes
from tmflutter.study.kinds.flap import (FLAP_COLUMNS, FLAP_DAMPING_RATIOS, FLAP_FREQUENCY_RATIOS, HubSetting, apply_hub,
                                        flap_study, lowest_frequency_ratio)
from tmflutter.study.run import plan_study, prepare, run_study
from tmflutter.units import DEG_TO_RAD

from support.helpers.studies import flap_hubs

HUBS = flap_hubs()


@pytest.fixture(scope="module")
def inputs(study_inputs):
    return study_inputs


@pytest.mark.parametrize("setting", HUBS)
def test_hub_settings_give_the_asked_flap_frequency_and_damping(inputs, setting):
    """The spring and damper of a study hub put the model's own ν_β and ζ_β (no air) where asked."""
    prop = apply_hub(inputs.propeller, setting, inputs.settings)
    assert prop.hub.type == setting.type and prop.variant == setting.name
    assert prop.hub.precone_rad == pytest.approx(setting.precone_deg * DEG_TO_RAD)
    modes = flap_modes(prop, inputs.settings, prop.reference.rotor_speed_rad_s, 30 * DEG_TO_RAD)
    nu = setting.frequency_ratio or lowest_frequency_ratio(inputs.propeller, setting, inputs.settings)
    # the spring is set at zero flap about the unskewed axis: precone cones the blades against it
    # and moves ν_β by cos 2β0 (4e-5 at 5°), δ3 adds the sections' pitch inertia to the skewed
    # hinge's (5e-5 at 15°)
    exact = not (setting.precone_deg or setting.delta3_deg)
    assert modes.frequency_ratio == pytest.approx(nu, rel=1e-7 if exact else 1e-3)
    assert modes.damping_ratio == pytest.approx(setting.damping_ratio, rel=1e-6 if exact else 1e-3, abs=1e-9)


def test_the_grid_keeps_only_reachable_ratios(inputs):
    """ν_β below a hub's lowest without a spring is dropped; the lowest itself stays."""
    study, _ = prepare(flap_study(), inputs)
    by_hub = {}
    for c in study.configurations:
        by_hub.setdefault((c.point.type, c.point.hinge_radius_m), set()).add(c.point.frequency_ratio)
    lowest = lowest_frequency_ratio(inputs.propeller, HubSetting("articulated", 0.12, None, 0.0), inputs.settings)
    assert 1.06 < lowest < 1.07
    assert by_hub[("articulated", 0.12)] == {None} | {r for r in FLAP_FREQUENCY_RATIOS if r > lowest}
    assert by_hub[("articulated", 0.0)] == by_hub[("gimbal", 0.0)] == {None} | set(FLAP_FREQUENCY_RATIOS)
    grid = [c for c in study.configurations if c.point.precone_deg == 0 and c.point.delta3_deg == 0]
    assert {c.point.damping_ratio for c in grid} == set(FLAP_DAMPING_RATIOS)
    assert len(study.configurations) == len(grid) + 6  # precone and δ3 one at a time


def test_flap_study_csv_against_direct_identification_and_rerun(flap_run, inputs):
    """The study's rows are what a direct identification and vertex give; a rerun computes nothing."""
    out, study, table = flap_run
    assert not table.failures and len(table.rows) == len(HUBS)
    wide = plan_study(study, inputs).inputs
    rows = list(csv.DictReader((out / "flap_study.csv").open()))
    assert tuple(rows[0]) == FLAP_COLUMNS
    for setting in HUBS:
        prop = apply_hub(inputs.propeller, setting, inputs.settings)
        vertex = find_f_stab(identify(Case(prop, prop.reference, "rigid", "unsteady", inputs.settings)), wide.pylon)
        row = next(r for r in rows if (r["hub"], float(r["precone_deg"]), float(r["delta3_deg"]),
                                       float(r["flap_damping_ratio"])) ==
                   (setting.type, setting.precone_deg, setting.delta3_deg, setting.damping_ratio))
        assert float(row["omega_stab_rad_s"]) == pytest.approx(vertex.omega_stab_rad_s, rel=1e-12)
        assert float(row["f_stab_hz"]) == pytest.approx(vertex.f_stab_hz, rel=1e-12)
        assert row["critical_whirl"] == vertex.critical_whirl
    again = run_study(study, inputs, out)
    assert again.statistics["identifications_computed"] == 0 and again.statistics["evaluations_computed"] == 0
    assert [r.result.to_dict() for r in again.rows] == [r.result.to_dict() for r in table.rows]  # (NaN ≠ NaN)
    assert (out / "report.md").read_text().count("|") > 8 * len(HUBS)


def test_gimbal_is_the_centre_hinged_rotor_in_pitch_and_yaw(inputs):
    """A gimbal differs from an articulated rotor with hinges at the centre only in the coning and
    differential modes, which an isotropic rotor's pitch and yaw do not excite: the same H in the θ
    and ψ columns at the same ν_β and ζ_β, to the constraints' softness (measured 1.9e-5)."""
    import numpy as np
    H = {}
    for kind in ("articulated", "gimbal"):
        prop = apply_hub(inputs.propeller, HubSetting(kind, 0.0, 1.15, 0.05), inputs.settings)
        H[kind] = identify(Case(prop, prop.reference, "rigid", "unsteady", inputs.settings)).H[0][:, :, 4:6]
    assert np.abs(H["gimbal"] - H["articulated"]).max() <= 1e-4 * np.abs(H["articulated"]).max()
