"""Powered operating points through the chain (docs/operating-points.md): the collective trim at the windmilling
collective is the windmilling identification; files record the trim (schema version 2) and the
analyses take them; every hub, rotation sense and blade model with induced inflow mirrors."""

import json
import math
from dataclasses import replace

import h5py
import numpy as np
import pytest

from support import cases, checked
from tmflutter.cli import main
from tmflutter.identify import identify
from tmflutter.inputs.propeller import load_propeller
from tmflutter.transfer_matrix import ISOTROPY_LIMIT, LINEARITY_LIMIT
from tmflutter.units import DEG_TO_RAD

FLIPS = {"y": -1, "z": 1, "m": 1, "n": -1}
WRT = {"theta": 1, "q": 1, "psi": -1, "r": -1}
# The full method mirrors the rotor to 1e-9; the fast one fits each run's response tail on its own
# (a fit near its residual limit may take another decimation for the mirrored run), which moved the
# gimbal's Cn_θ by 1.2e-6 (quasi-steady, precone and δ3; 4.6e-8 for the clockwise rotor against the
# full method) — two orders inside the fast method's acceptance (0.2 % of a derivative group).
MIRROR_RTOL = 1e-5


def _with_trim(prop, kind, target):
    return replace(prop, reference=replace(prop.reference, trim=kind, trim_target=target))


def test_collective_trim_at_the_windmilling_collective_is_windmilling(g5, g5_quasi_steady):
    """H to rounding, and the file says which trim made it."""
    prop, settings = g5
    beta = float(g5_quasi_steady.collective_rad[0])
    tm = identify(cases(_with_trim(prop, "collective", beta), settings, "rigid", "quasi-steady"))
    scale = np.abs(g5_quasi_steady.H).max()
    assert np.abs(tm.H - g5_quasi_steady.H).max() <= 1e-9 * scale
    assert tm.trim == "collective" and tm.trim_target[0] == beta
    assert g5_quasi_steady.trim == "windmilling" and np.isnan(g5_quasi_steady.trim_target[0])


def test_identify_with_inflow_end_to_end(tmp_path, capsys):
    """``identify --trim thrust:… --aero unsteady-inflow`` writes a version-2 file that records
    the trim; derivatives and pylon read it; the thrust is the target."""
    out = tmp_path / "H.h5"
    assert main(["identify", "g5", "--trim", "thrust:4000", "--aero", "unsteady-inflow", "--quiet", "-o", str(out)]) == 0
    with h5py.File(out, "r") as f:
        assert f.attrs["schema_version"] == 2 and f.attrs["trim"] == "thrust"
        assert f["trim_target"][0] == 4000.0 and f["thrust_N"][0] == pytest.approx(4000.0, rel=1e-6)
        assert f.attrs["aero_model"] == "unsteady-inflow"
    capsys.readouterr()
    assert main(["derivatives", str(out), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["aero_model"] == "unsteady-inflow" and d["derivatives"]["Cz_theta"][0] < 0.0
    assert main(["pylon", str(out), "--json"]) == 0
    p = json.loads(capsys.readouterr().out)
    assert math.isfinite(p["omega_stab_rad_s"]) and p["critical_whirl"] in ("backward", "forward")


@pytest.fixture(scope="module")
def hubs():
    from support import ROOT
    return {h: checked(load_propeller(ROOT / "propeller_models" / f"{name}.toml"))
            for h, name in (("rigid", "g5"), ("articulated", "g5_articulated"), ("gimbal", "g5_gimbal"))}


CONFIGURATIONS = [(hub, rotation) for hub in ("rigid", "articulated", "gimbal")
                  for rotation in ("clockwise", "counterclockwise")]


@pytest.mark.parametrize("hub, rotation", CONFIGURATIONS)
def test_every_hub_with_inflow_and_thrust_mirrors(hubs, hub, rotation):
    """Each hub type, both senses, a thrusting rotor with induced inflow: the self-checks pass and
    the counterclockwise rotor is the clockwise one mirrored (Fy, Mz, ψ change sign)."""
    prop, settings = hubs[hub]
    settings = replace(settings, record_s=0.5, df_hz=0.5)
    prop = _with_trim(prop, "thrust", 3000.0)
    tm = identify(cases(replace(prop, rotation=rotation), settings, "rigid", "unsteady-inflow"))
    assert tm.thrust_N[0] == pytest.approx(3000.0, rel=1e-6)
    assert tm.linearity_error[0] < LINEARITY_LIMIT and tm.isotropy_error[0] < ISOTROPY_LIMIT
    if rotation == "counterclockwise":
        cw = identify(cases(prop, settings, "rigid", "unsteady-inflow")).derivatives()
        ccw = tm.derivatives()
        for name, value in cw.values.items():
            sign = FLIPS[name[1]] * WRT[name.split("_", 1)[1]]
            assert ccw[name][0] == pytest.approx(sign * value[0], rel=MIRROR_RTOL, abs=1e-9), name


@pytest.mark.slow
def test_elastic_blades_with_inflow_and_power(g5):
    """Elastic blades at 400 kW with induced inflow: the power target is hit, the self-checks pass,
    and the inflow's change of the main derivative has the sign it has for rigid blades."""
    prop, settings = g5
    prop = _with_trim(prop, "power", 400e3)
    elastic = {aero: identify(cases(prop, settings, "elastic", aero), jobs=2) for aero in ("unsteady", "unsteady-inflow")}
    rigid = {aero: identify(cases(prop, settings, "rigid", aero)) for aero in ("unsteady", "unsteady-inflow")}
    for tm in list(elastic.values()) + list(rigid.values()):
        power = -prop.spin_sign * prop.reference.rotor_speed_rad_s * tm.torque_Nm[0]
        assert power == pytest.approx(400e3, rel=1e-6)
        assert tm.linearity_error[0] < LINEARITY_LIMIT and tm.isotropy_error[0] < ISOTROPY_LIMIT

    def change(d):
        return d["unsteady-inflow"].derivatives()["Cz_theta"][0] / d["unsteady"].derivatives()["Cz_theta"][0] - 1
    assert change(elastic) < 0.0 and change(rigid) < 0.0
    assert 10 * DEG_TO_RAD < elastic["unsteady-inflow"].collective_rad[0] < 60 * DEG_TO_RAD


def test_time_domain_with_inflow_agrees_with_the_transfer_matrix(capsys):
    """The nacelle free on the pylon with the Pitt–Peters states integrated in the coupled run: the
    whirl modes from the transient match the TM prediction from H with inflow (damping to 0.002 —
    the time-domain step's known offset, 1.1e-3 with and without inflow at this point — frequency
    to 0.1 %, the same whirl directions)."""
    argv = ["timedomain", "g5", "--f-pitch", "9.5", "--f-yaw", "9.5", "--aero", "unsteady-inflow",
            "--trim", "power:400e3", "--duration", "2", "--jobs", "2", "--json", "--quiet"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    measured, predicted = out["modes"], out["tm_prediction"]["modes"]
    assert len(measured) == len(predicted) == 2
    for m, p in zip(sorted(measured, key=lambda m: m["frequency_hz"]), sorted(predicted, key=lambda m: m["frequency_hz"])):
        assert m["whirl"] == p["whirl"]
        assert m["frequency_hz"] == pytest.approx(p["frequency_hz"], rel=1e-3)
        assert abs(m["damping_ratio"] - p["damping_ratio"]) <= 0.002
