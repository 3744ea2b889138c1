"""Windmilling trim against closed-form collectives."""

from dataclasses import replace

import pytest

from tmflutter.errors import TrimError
from tmflutter.model.trim import steady_hub_loads, trim_rotor
from tmflutter.units import DEG_TO_RAD

from support import case


@pytest.mark.parametrize("aero_model", ["quasi-steady", "unsteady"])
def test_g5_trims_at_thirty_degrees(g5, aero_model):
    """docs/models.md#g5-the-reference-propeller: the twist puts every section at zero angle of attack at +30° collective."""
    prop, settings = g5
    trim = trim_rotor(case(prop, settings, "rigid", aero_model))
    assert trim.collective_rad == pytest.approx(30 * DEG_TO_RAD, abs=1e-9)
    assert abs(trim.torque_Nm) <= settings.trim.tolerance * trim.torque_per_degree_Nm


@pytest.mark.parametrize("cl0", [-0.5, 0.5])
def test_constant_lift_offset_shifts_collective_by_cl0_over_cla(g5, cl0):
    """A constant CL0 is cancelled exactly by α = −CL0/CLa at every section (no drag, no inflow)."""
    prop, settings = g5
    p = replace(prop, airfoil=replace(prop.airfoil, CL0=cl0))
    trim = trim_rotor(case(p, settings, "rigid", "quasi-steady"))
    assert trim.collective_rad == pytest.approx(30 * DEG_TO_RAD - cl0 / prop.airfoil.CLa_per_rad, abs=1e-7)


def test_drag_gives_negative_thrust_and_zero_torque(g5):
    """With drag the windmilling rotor must produce some lift to cancel the drag torque; the
    result is a retarding force on the nacelle (Fx < 0)."""
    prop, settings = g5
    p = replace(prop, airfoil=replace(prop.airfoil, CD0=0.015))
    c = case(p, settings, "rigid", "unsteady")
    trim = trim_rotor(c)
    loads = steady_hub_loads(c, trim.collective_rad).loads
    assert abs(loads[3]) <= settings.trim.tolerance * trim.torque_per_degree_Nm
    assert trim.thrust_N < -100.0


def test_root_outside_window_is_an_error(g5):
    prop, settings = g5
    narrow = replace(settings, trim=replace(settings.trim, collective_min_rad=0.0, collective_max_rad=10 * DEG_TO_RAD))
    with pytest.raises(TrimError, match="outside the window"):
        trim_rotor(case(prop, narrow, "rigid", "quasi-steady"))
