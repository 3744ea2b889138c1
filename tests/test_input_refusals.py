"""Inputs that were accepted although something in them was wrong — a radial table checked only at
sampled radii or extrapolated beyond its stations, an operating point beyond the aerodynamics' Mach
limit, study option lists with empty or repeated items, a study option that let work start — each
refused in one line with exit 2, and nothing left behind."""

from pathlib import Path

import pytest

from tmflutter.cli import main
from tmflutter.inputs.propeller import load_propeller
from tmflutter.limits import MACH_LIMIT

from support import G5, VARIANTS

GJ = ("GJ_N_m2 = { r_m = [0.3, 0.5, 0.7, 0.9, 1.1, 1.3, 1.5], "
      "values = [4706.94, 3665.47, 2807.21, 2109.30, 1550.40, 1110.69, 771.90] }")
EI = ("EI_oop_N_m2 = { r_m = [0.3, 0.5, 0.7, 0.9, 1.1, 1.3, 1.5], "
      "values = [69200.6, 53889.1, 41271.1, 31010.5, 22793.7, 16329.2, 11348.3] }")


def refused(capsys, argv, message, cwd=None):
    """Exit 2, one line naming the problem."""
    status = main([str(a) for a in argv])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1 and message in err[0], err


def propeller(tmp_path, old: str, new: str) -> Path:
    """G5 with one line changed (the variants file beside it)."""
    text = G5.read_text()
    assert old in text
    path = tmp_path / "p.toml"
    path.write_text(text.replace(old, new))
    (tmp_path / "variants.toml").write_text(VARIANTS.read_text())
    return path


def test_the_shipped_tables_reach_from_root_to_tip():
    """The check's own answer: G5's tables start at its root and end at its tip, and pass."""
    prop, _ = load_propeller(G5)
    assert prop.blade.elastic.GJ_N_m2.r_m[0] == prop.blade.root_radius_m
    assert prop.blade.elastic.GJ_N_m2.r_m[-1] == prop.radius_m


@pytest.mark.parametrize("value", ["0.0", "-5e4"])
def test_a_station_between_the_samples_is_checked(tmp_path, capsys, value):
    """A GJ station of 0 (or negative) at 0.905 m, between the radii a sampled check would look at
    (every 0.012 m from the root): the table is checked at its own stations."""
    path = propeller(tmp_path, GJ, GJ.replace("0.9, 1.1", "0.9, 0.905, 1.1").replace("2109.30, 1550.40",
                                                                                      f"2109.30, {value}, 1550.40"))
    refused(capsys, ["modes", path, "--json"], "blade.elastic GJ_N_m2 must lie in")


@pytest.mark.parametrize("old, new, end", [
    (EI, EI.replace("[0.3, 0.5,", "[0.5,").replace("[69200.6, 53889.1,", "[53889.1,"), "0.5–1.5 m"),
    (EI, EI.replace(", 1.3, 1.5]", ", 1.3]").replace(", 16329.2, 11348.3]", ", 16329.2]"), "0.3–1.3 m"),
    (GJ, GJ.replace("[0.3, 0.5,", "[0.5,").replace("[4706.94, 3665.47,", "[3665.47,"), "0.5–1.5 m"),
])
def test_a_table_that_does_not_reach_the_blades_ends_is_refused(tmp_path, capsys, old, new, end):
    """A stiffness table from 0.5 m (the root is at 0.3 m) or to 1.3 m (the tip at 1.5 m) would be
    extrapolated from its end segment: refused, naming the stations it covers."""
    path = propeller(tmp_path, old, new)
    refused(capsys, ["modes", path, "--json"], f"its stations cover {end}, not the blade from the root")


def test_an_operating_point_beyond_the_mach_limit_is_refused(tmp_path, capsys):
    """A speed of sound of 150 m/s puts G5's tip at helical Mach 1.92: identify refuses it before
    any run and writes nothing."""
    path = propeller(tmp_path, "speed_of_sound_m_s = 340.3", "speed_of_sound_m_s = 150.0")
    out = tmp_path / "h.h5"
    refused(capsys, ["identify", path, "--quiet", "-o", out], f"beyond {MACH_LIMIT:g}")
    assert not out.exists()


def test_the_mach_limit_against_the_tip_speed_by_hand():
    """The check's numbers: G5's tip at the reference point, √(142² + (1600 rpm · 1.5 m)²)/340.3 =
    0.848 (accepted without a warning), and the airspeed at which it reaches the limit."""
    import math
    from dataclasses import replace
    from tmflutter.identify import check_operating_points
    from support import cases
    prop, settings = load_propeller(G5)
    tip = 1600 * math.pi / 30 * 1.5
    assert math.hypot(142.0, tip) / 340.3 == pytest.approx(0.8483, abs=1e-4)
    assert check_operating_points(cases(prop, settings)) == []
    limit = math.sqrt((MACH_LIMIT * 340.3) ** 2 - tip**2)
    below, above = (replace(prop.reference, airspeed_m_s=v) for v in (limit - 1.0, limit + 1.0))
    assert len(check_operating_points(cases(prop, settings, operating_points=[below]))) == 1  # a warning
    from tmflutter.errors import InputError
    with pytest.raises(InputError, match="no transonic model"):
        check_operating_points(cases(prop, settings, operating_points=[above]))


@pytest.mark.parametrize("option, value, message", [
    ("--collective-offsets", ",,", "an item is empty"),
    ("--nacelle-scales", "", "an item is empty"),
    ("--nacelle-scales", "0.3,", "an item is empty"),
    ("--nacelle-scales", "1,1", "twice"),
    ("--rpm-fractions", "0.9,0.9", "twice"),
    ("--rpm-fractions", "1e-9", "rpm fraction 1e-09: operating point rotor_speed_rpm must lie in"),
    ("--scheduler", "", "--scheduler needs the address"),
    ("--scheduler", "tcp://127.0.0.1:1", "cannot connect to the Dask scheduler"),
])
def test_study_options_are_checked_before_any_directory(tmp_path, capsys, option, value, message):
    """Each refused in one line — and before the output directory (and its cache) is made."""
    out = tmp_path / "study"
    refused(capsys, ["sensitivity", "--study", "wingtip", option, value, "--quiet", "-o", out], message)
    assert not out.exists()


@pytest.mark.parametrize("argv, message", [
    (["--study", "interactions", "--pairs", "CLa:sweep,"], "an item is empty"),
    (["--study", "interactions", "--pairs", "CLa:sweep,CLa:sweep"], "twice"),
    (["--study", "morris", "--parameters", "CLa,,sweep"], "an item is empty"),
    (["--study", "morris", "--parameters", "CLa,CLa"], "twice"),
])
def test_screening_option_lists_are_strict(tmp_path, capsys, argv, message):
    out = tmp_path / "study"
    refused(capsys, ["sensitivity", *argv, "-o", out], message)
    assert not out.exists()


@pytest.mark.parametrize("speeds, message", [
    ("0:500:50", "the sweep reaches 0 m/s"),        # no free stream: below the airspeed limit
    ("100:500:50", "the sweep reaches 450 m/s"),    # beyond the airspeed limit
    ("100:310:10", "the sweep reaches Mach 0.911"),  # 310 m/s / 340.3 m/s: past the doublet lattice's limit
])
def test_a_sweep_beyond_the_airspeed_and_mach_limits_is_refused(tmp_path, capsys, speeds, message):
    """The p-k sweep a user asks for stays where the aerodynamics hold, with or without H
    extrapolated in airspeed: the doublet lattice is subsonic (Mach 0.9 at sea level: 306.3 m/s)."""
    from tmflutter.analysis.aircraft.flutter import check_sweep_speeds
    from tmflutter.limits import DOUBLET_LATTICE_MACH
    from tmflutter.units import SEA_LEVEL_SPEED_OF_SOUND_M_S
    ref = Path(__file__).parent / "reference" / "g5_rigid_unsteady.h5"
    refused(capsys, ["aircraft", ref, "--speeds", speeds, "--allow-extrapolation", "--f06", tmp_path / "x.f06"],
            message)
    assert not any(tmp_path.iterdir())
    edge = DOUBLET_LATTICE_MACH * SEA_LEVEL_SPEED_OF_SOUND_M_S
    check_sweep_speeds([1.0, 0.999 * edge])  # just inside both limits: accepted
    with pytest.raises(Exception, match="Mach"):
        check_sweep_speeds([1.0, 1.001 * edge])
