"""Every bad input of a survey of the command line: exit 2, one line naming the problem, no traceback, no file
written or replaced — or, where the input is valid after all, the same result as the canonical one."""

import json
import os
import shutil
from dataclasses import replace

import h5py
import numpy as np
import pytest

from tmflutter.cli import main
from tmflutter.io.hdf5 import write_transfer_matrix

from support import AIRCRAFT_MODEL, G5, VARIANTS, cases


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    """A directory with copies of G5 and its variants, as the working directory."""
    shutil.copy(G5, tmp_path / "g5.toml")
    shutil.copy(VARIANTS, tmp_path / "variants.toml")
    monkeypatch.chdir(tmp_path)
    return tmp_path


def refused(capsys, argv, message, workdir=None):
    """Run the command line: exit 2, exactly one line on stderr that contains ``message``, nothing on
    stdout, no traceback, and (with ``workdir``) no file added to it or changed in it."""
    before = _snapshot(workdir) if workdir else None
    assert main([str(a) for a in argv]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    # "tmflutter: error: …", or argparse's "tmflutter identify: error: argument …"
    assert len(lines) == 1 and lines[0].startswith("tmflutter") and ": error: " in lines[0], captured.err
    assert message in lines[0], lines[0]
    assert "Traceback" not in captured.err and captured.out == ""
    if workdir:
        assert _snapshot(workdir) == before
        assert not (workdir / "MUJOCO_LOG.TXT").exists()
    return lines[0]


def _snapshot(folder):
    return {p.name: (p.stat().st_size, p.stat().st_mtime_ns) for p in folder.iterdir()}


def _toml_with(workdir, text):
    path = workdir / "g5.toml"
    path.write_text(path.read_text() + "\n" + text + "\n")
    return path


@pytest.fixture(scope="module")
def two_speeds(g5):
    """Rigid G5, quasi-steady, identified at 120 and 142 m/s with short records (for the aircraft)."""
    from tmflutter.identify import identify
    prop, settings = g5
    settings = replace(settings, record_s=0.3, df_hz=0.5)
    ops = [replace(prop.reference, airspeed_m_s=v) for v in (120.0, 142.0)]
    return identify(cases(prop, settings, "rigid", "quasi-steady", ops))


@pytest.fixture
def h5_file(tmp_path, g5_quasi_steady):
    """A fresh copy of a G5 transfer-matrix file to damage."""
    path = tmp_path / "h.h5"
    write_transfer_matrix(path, g5_quasi_steady)
    return path


def _attr(path, name, value):
    with h5py.File(path, "a") as f:
        f.attrs[name] = value
    return path


def _dataset(path, name, value):
    with h5py.File(path, "a") as f:
        del f[name]
        f[name] = value
    return path


# ---- example 1: pulse amplitudes below what the identification resolves ---------------------------

@pytest.mark.parametrize("field", ["rotation_amplitude_rad", "translation_amplitude_m"])
def test_a_vanishing_pulse_amplitude_is_refused(workdir, capsys, field):
    toml = _toml_with(workdir, f"[identification]\n{field} = 1e-300")
    refused(capsys, ["identify", toml, "--quiet", "-o", workdir / "H.h5"], f"{field} must lie in [1e-08", workdir)


def test_an_all_zero_response_fails_the_resolution_check(g5_quasi_steady):
    """The self-check that cannot pass on a degenerate result: an H of zeros."""
    from tmflutter.transfer_matrix import RESOLUTION_LIMIT, response_resolution
    assert response_resolution(g5_quasi_steady)[0] > 1e-3  # G5: 2e-2
    zero = replace(g5_quasi_steady, H=np.zeros_like(g5_quasi_steady.H))
    assert not response_resolution(zero)[0] >= RESOLUTION_LIMIT
    silent = replace(zero, H_inertial=np.zeros_like(zero.H))
    assert not response_resolution(silent)[0] >= RESOLUTION_LIMIT


# ---- example 2: the rotation attribute of a file --------------------------------------------------

@pytest.mark.parametrize("value", ["Clockwise", "bogus", 5])
def test_a_misspelled_rotation_sense_is_refused(h5_file, capsys, value):
    _attr(h5_file, "rotation", value)
    refused(capsys, ["pylon", h5_file, "--json"], "rotation must be one of clockwise, counterclockwise")


# ---- example 3: non-physical numbers in a file ----------------------------------------------------

@pytest.mark.parametrize("name, value, message", [
    ("radius_m", np.nan, "radius_m must lie in"),
    ("polar_inertia_kg_m2", -13.7, "polar_inertia_kg_m2 must lie in"),
])
def test_non_physical_attributes_are_refused(h5_file, capsys, name, value, message):
    _attr(h5_file, name, value)
    refused(capsys, ["derivatives", h5_file, "--json"], message)


@pytest.mark.parametrize("name, value, message", [
    ("airspeed_m_s", [np.nan], "airspeed_m_s[0] must lie in"),
    ("density_kg_m3", [0.0], "density_kg_m3[0] must lie in [0.01, 5]"),
    ("density_kg_m3", [-1.225], "density_kg_m3[0] must lie in"),
    ("density_kg_m3", [np.nan], "density_kg_m3[0] must lie in"),
    ("rotor_speed_rad_s", [-167.55], "rotor_speed_rad_s[0] must lie in"),
])
def test_non_physical_operating_points_are_refused(h5_file, capsys, name, value, message):
    _dataset(h5_file, name, np.array(value))
    refused(capsys, ["derivatives", h5_file, "--json"], message)


def test_a_real_H_is_refused(h5_file, capsys):
    with h5py.File(h5_file, "a") as f:
        real = f["H"][()].real
    _dataset(h5_file, "H", real)
    refused(capsys, ["derivatives", h5_file], "H must be a complex array")


def test_reversed_base_frequencies_are_refused(h5_file, capsys):
    with h5py.File(h5_file, "a") as f:
        omega = f["omega_rad_s"][()]
    _dataset(h5_file, "omega_rad_s", omega[::-1].copy())
    refused(capsys, ["derivatives", h5_file, "--json"], "omega_rad_s must start at 0 and increase")


def test_the_aircraft_with_a_bad_density_or_chord_is_refused(tmp_path, two_speeds, capsys):
    h = tmp_path / "h.h5"
    write_transfer_matrix(h, two_speeds)
    _dataset(h, "density_kg_m3", np.array([-1.225, 1.225]))
    refused(capsys, ["aircraft", h, "--speeds", "120:142:11", "--json"], "density_kg_m3[0] must lie in")
    model = tmp_path / "model.h5"
    shutil.copy(AIRCRAFT_MODEL, model)
    _attr(model, "reference_chord_m", 0.0)
    write_transfer_matrix(h, two_speeds)
    refused(capsys, ["aircraft", h, "--model", model, "--speeds", "120:142:11", "--json"],
            "reference_chord_m must be a number in [0.001, 100] m")


# ---- example 4: radial tables and magnitudes ------------------------------------------------------

@pytest.mark.parametrize("element, message", [
    ("true", "must be a list of numbers, got an element True"),
    ('"1e4"', "must be a list of numbers, got an element '1e4'"),
    ("1e300", "EI_oop_N_m2 must lie in [1e-06, 1e+11] N m^2"),
])
def test_radial_tables_hold_numbers_within_range(workdir, capsys, element, message):
    """G5's out-of-plane stiffness table with every value replaced by ``element``."""
    text = (workdir / "g5.toml").read_text()
    start = text.index("EI_oop_N_m2")
    end = text.index("\n", start)
    line = text[start:end]
    values = line[line.index("values"):line.rindex("]") + 1]
    n = values.count(",") + 1
    (workdir / "g5.toml").write_text(text[:start] + line.replace(values, f"values = [{', '.join([element] * n)}]")
                                     + text[end:])
    refused(capsys, ["modes", workdir / "g5.toml", "--json"], message, workdir)


@pytest.mark.parametrize("section, line, message", [
    ("[hub]", "mass_kg = 1e300", "hub mass_kg must lie in"),
    ("[operating_point]", "rotor_speed_rpm = 1e-300", "rotor_speed_rpm must lie in [1, 100000] rpm"),
    ("[operating_point]", "airspeed_m_s = 1e-4", "airspeed_m_s must lie in [1, 400] m/s"),
])
def test_inputs_that_used_to_fail_a_self_check_are_refused_outright(workdir, capsys, section, line, message):
    text = (workdir / "g5.toml").read_text()
    key = line.split(" = ")[0]
    start = text.index(section)
    at = text.index(f"\n{key} ", start) + 1
    end = text.index("\n", at)
    (workdir / "g5.toml").write_text(text[:at] + line + text[end:])
    refused(capsys, ["identify", workdir / "g5.toml", "--quiet", "-o", workdir / "H.h5"], message, workdir)


# ---- example 5: options ----------------------------------------------------------------------------

def test_an_airspeed_twice_is_refused(workdir, capsys):
    refused(capsys, ["identify", "g5.toml", "--airspeed", "100", "100", "--quiet", "-o", "H.h5"],
            "lists an airspeed twice", workdir)


def test_jobs_are_bounded_by_the_machine(workdir, capsys):
    n = len(os.sched_getaffinity(0))
    refused(capsys, ["identify", "g5.toml", "--jobs", str(n + 1), "-o", "H.h5"], f"exceed the {n} CPUs")
    refused(capsys, ["sensitivity", "--jobs", "40", "-o", "study"], "CPUs of this machine")


def test_mode_count_is_bounded(workdir, capsys):
    refused(capsys, ["modes", "g5.toml", "--n-modes", "1000000"], "at most 100")


# ---- example 6: what used to be an internal error ---------------------------------------------------

def test_aircraft_json_without_a_file(capsys):
    refused(capsys, ["aircraft", "--json"], "give the transfer-matrix file of the propeller, or --no-propeller")


def test_a_5000_digit_integer(workdir, capsys):
    refused(capsys, ["identify", "g5.toml", "--jobs", "9" * 5000, "-o", "H.h5"], "is not an integer")
    toml = workdir / "g5.toml"
    text = toml.read_text()
    toml.write_text(text.replace("n_blades = 5", "n_blades = " + "5" * 5000))
    refused(capsys, ["identify", toml, "-o", "H.h5"], "integer of more than 4300 digits", workdir)


def test_a_deeply_nested_array(workdir, capsys):
    toml = _toml_with(workdir, "[identification]\nrecord_s = " + "[" * 5000 + "]" * 5000)
    refused(capsys, ["identify", toml, "-o", "H.h5"], "nests its arrays or tables too deeply", workdir)


def test_schema_version_must_be_one_integer(h5_file, capsys):
    _attr(h5_file, "schema_version", [1, 1])
    refused(capsys, ["derivatives", h5_file], "schema_version must be one integer")


def test_settings_must_be_a_table(h5_file, capsys):
    _attr(h5_file, "settings_json", "[]")
    refused(capsys, ["derivatives", h5_file], "settings must be a table (a JSON object)")


def test_H_stored_as_a_group(h5_file, capsys):
    with h5py.File(h5_file, "a") as f:
        del f["H"]
        f.create_group("H")
    refused(capsys, ["pylon", h5_file], "H is not a dataset")


def test_a_nan_airspeed_in_a_multi_speed_file(tmp_path, two_speeds, capsys):
    h = tmp_path / "h.h5"
    write_transfer_matrix(h, two_speeds)
    _dataset(h, "airspeed_m_s", np.array([120.0, np.nan]))
    refused(capsys, ["aircraft", h, "--json"], "airspeed_m_s[1] must lie in")


def test_a_300_character_file_name(workdir, capsys):
    refused(capsys, ["identify", "g5.toml", "-o", "x" * 300 + ".h5"], "the file name is longer than", workdir)


def test_a_section_without_inertia(workdir, capsys):
    toml = workdir / "g5.toml"
    toml.write_text(toml.read_text().replace("torsion_radius_of_gyration_over_chord = 0.25",
                                             "torsion_radius_of_gyration_over_chord = 1e-9"))
    refused(capsys, ["identify", toml, "--blades", "elastic", "-o", "H.h5"],
            "torsion_radius_of_gyration_over_chord must lie in [0.01, 1]", workdir)


# ---- example 8: where outputs go ------------------------------------------------------------------

def test_the_output_must_not_be_the_input(workdir, capsys, h5_file):
    refused(capsys, ["model", "g5.toml", "--collective-deg", "30", "--mjcf", "g5.toml"], "it is an input", workdir)
    refused(capsys, ["derivatives", h5_file, "--plot", h5_file], "it is an input")
    refused(capsys, ["pylon", h5_file, "--model", "g5.toml", "--plot", "g5.toml"], "it is an input", workdir)


@pytest.mark.parametrize("kind", ["fifo", "symlink", "device"])
def test_outputs_never_replace_a_fifo_a_link_or_a_device(workdir, capsys, kind):
    target = workdir / "out.xml"
    if kind == "fifo":
        os.mkfifo(target)
        message = "not a regular file"
    elif kind == "symlink":
        (workdir / "elsewhere.xml").write_text("keep me")
        target.symlink_to(workdir / "elsewhere.xml")
        message = "it is a symbolic link"
    else:
        target = "/dev/null"
        message = "not a regular file"
    refused(capsys, ["model", "g5.toml", "--collective-deg", "30", "--mjcf", target], message, workdir)
    if kind == "symlink":
        assert (workdir / "elsewhere.xml").read_text() == "keep me"


# ---- JSON -----------------------------------------------------------------------------------------

def test_json_never_holds_nan():
    from tmflutter.cli.common import json_text
    from tmflutter.errors import InputError
    with pytest.raises(InputError, match="non-finite"):
        json_text({"x": float("nan")})
    assert json.loads(json_text({"x": None, "y": 1.5})) == {"x": None, "y": 1.5}


# ---- found by the review of the change ------------------------------------------------------------

def test_a_file_read_without_being_named_is_no_output_either(workdir, capsys):
    """The variants file beside the propeller is read by every command, and the shipped models are
    package data: neither may be an output."""
    refused(capsys, ["model", "g5.toml", "--collective-deg", "30", "--mjcf", "variants.toml"], "it is an input",
            workdir)
    from tmflutter.io.shipped import locate
    shipped = locate("pylon", "pylon")
    before = shipped.read_bytes()
    refused(capsys, ["model", "g5.toml", "--collective-deg", "30", "--mjcf", shipped], "it is an input")
    assert shipped.read_bytes() == before


def test_devices_fifos_and_empty_names_are_no_input_files(workdir, capsys):
    refused(capsys, ["model", "/dev/zero", "--collective-deg", "30", "--mjcf", "m.xml"], "not a regular file", workdir)
    os.mkfifo(workdir / "fifo.toml")
    refused(capsys, ["model", "g5.toml", "--variants", "fifo.toml", "--collective-deg", "30", "--mjcf", "m.xml"],
            "not a regular file")
    refused(capsys, ["derivatives", ""], "no file name given")


def test_a_read_only_output_is_not_replaced(workdir, capsys):
    locked = workdir / "m.xml"
    locked.write_text("keep")
    locked.chmod(0o444)
    refused(capsys, ["model", "g5.toml", "--collective-deg", "30", "--mjcf", locked], "it is read-only")
    assert locked.read_text() == "keep"


def test_a_file_that_failed_its_self_checks_is_for_inspection_only(tmp_path, two_speeds, capsys):
    """A zero H (e.g. from a pulse below the rounding of the loads) shows in `derivatives` with exit 1
    and is refused by the analyses, as is a stored failed linearity check."""
    h = tmp_path / "h.h5"
    write_transfer_matrix(h, replace(two_speeds, H=np.zeros_like(two_speeds.H)))
    assert main(["derivatives", str(h), "--json"]) == 1
    captured = capsys.readouterr()
    assert json.loads(captured.out)["derivatives"]["Cz_theta"] == [0.0, 0.0]
    assert "failed its self-checks: the aerodynamic response is 0 of the inertial one" in captured.err
    refused(capsys, ["pylon", h, "--op", "1"], "failed its self-checks")
    refused(capsys, ["aircraft", h, "--speeds", "120:142:11"], "not for the aircraft")
    good = tmp_path / "good.h5"
    write_transfer_matrix(good, two_speeds)
    refused(capsys, ["pylon", good, "--op", "1", "--plot", tmp_path / "map.png", "--overlay", h], "failed its self-checks")
    assert not (tmp_path / "map.png").exists()
    write_transfer_matrix(h, replace(two_speeds, linearity_error=np.array([0.5, 0.0])))
    refused(capsys, ["pylon", h], "linearity 50.00 % > 1 %")


@pytest.mark.parametrize("change, message", [
    (lambda f: f["hub_shapes"].__setitem__(..., 0.0), "hub hubR does not move in any elastic mode"),
    (lambda f: f["rigid"].__setitem__(..., True), "has no elastic mode"),
    (lambda f: f["frequency_hz"].__setitem__(7, 0.0), "rigid must mark exactly the modes below 0.05 Hz"),
    (lambda f: f["damping_ratio"].__setitem__(..., 0.99), "damping_ratio must be 50 numbers in [0, 0.3]"),
])
def test_degenerate_aircraft_models_are_refused(tmp_path, two_speeds, capsys, change, message):
    h, model = tmp_path / "h.h5", tmp_path / "model.h5"
    write_transfer_matrix(h, two_speeds)
    shutil.copy(AIRCRAFT_MODEL, model)
    with h5py.File(model, "a") as f:
        change(f)
    refused(capsys, ["aircraft", h, "--model", model, "--speeds", "120:142:11"], message)


def test_duplicate_hub_names_are_refused(tmp_path, two_speeds, capsys):
    h, model = tmp_path / "h.h5", tmp_path / "model.h5"
    write_transfer_matrix(h, two_speeds)
    shutil.copy(AIRCRAFT_MODEL, model)
    with h5py.File(model, "a") as f:
        del f["hub_names"]
        f["hub_names"] = np.array(["hub", "hub"], dtype=h5py.string_dtype())
    refused(capsys, ["aircraft", h, "--model", model, "--speeds", "120:142:11"], "each once")


def test_settings_hold_no_nan(h5_file, capsys):
    with h5py.File(h5_file, "a") as f:
        f.attrs["settings_json"] = f.attrs["settings_json"].replace('"record_s": 1.0', '"record_s": NaN')
    refused(capsys, ["derivatives", h5_file], "settings hold a non-finite number")


@pytest.mark.parametrize("section, old, new, message", [
    ("fuselage", "x_m = [-9.0, -7.0,", "x_m = [-9.0, -9.0,", "fuselage x_m must increase strictly"),
    ("horizontal_tail", "tip_le_m = [", "tip_le_m = [13.2, 0.0, 1.0] #", "tip_le_m must lie outboard of root_le_m"),
    ("horizontal_tail", "tip_le_m = [", "tip_le_m = [0, 0, 0] #", "tip_le_m must lie outboard of root_le_m"),
    ("horizontal_tail", "mass_kg_m = ", "mass_kg_m = 1e15 #", "mass_kg_m' in [horizontal_tail]"),
    ("engine", "y_m = ", "y_m = 40.0 #", "engine y_m (40 m) must lie on the wing"),
    ("engine", "mount_pitch_frequency_hz = ", "mount_pitch_frequency_hz = 1e-300 #", "must lie in [0.1, 200] Hz"),
])
def test_aircraft_parameter_files_describe_an_aircraft(tmp_path, monkeypatch, capsys, section, old, new, message):
    from support import AIRCRAFT_PARAMETERS
    monkeypatch.chdir(tmp_path)
    text = AIRCRAFT_PARAMETERS.read_text()
    start = text.index(f"[{section}]")
    at = text.index(old, start)
    (tmp_path / "a.toml").write_text(text[:at] + new + text[at + len(old):])
    refused(capsys, ["build-aircraft", "a.toml", "-o", "a.h5"], message, tmp_path)


def test_a_variant_that_breaks_the_blade_is_named(workdir, capsys):
    variants = workdir / "variants.toml"
    variants.write_text(variants.read_text().replace("value = 7.2483", "value = 1e300"))
    refused(capsys, ["model", "g5.toml", "--variant", "CLa_const_plus", "--collective-deg", "30", "--mjcf", "m.xml"],
            "variant CLa_const_plus: airfoil lift slope CLa exceeds 4π", workdir)


def test_small_and_large_rotors_are_within_range(workdir):
    """A 65 mm drone propeller and a 100 m rotor load (the ranges are physical, not G5's)."""
    import tomllib

    from tmflutter.inputs.propeller import Propeller
    data = tomllib.loads((workdir / "g5.toml").read_text())
    rigid_blade = {k: v for k, v in data["blade"].items() if k != "elastic"}
    small = {**data, "propeller": {**data["propeller"], "radius_m": 0.0325}}
    small["blade"] = {**rigid_blade, "root_radius_m": 0.006, "chord_m": {"root": 0.006, "tip": 0.004},
                      "mass_per_length_kg_m": {"root": 0.02, "tip": 0.01}}
    small["hub"] = {"mass_kg": 0.002, "polar_inertia_kg_m2": 1e-7, "diametral_inertia_kg_m2": 1e-7}
    assert Propeller.from_dict(small, "small.toml").radius_m == 0.0325
    large = {**data, "propeller": {**data["propeller"], "radius_m": 50.0}}
    large["blade"] = {**rigid_blade, "root_radius_m": 2.0, "chord_m": {"root": 4.0, "tip": 1.0},
                      "mass_per_length_kg_m": {"root": 800.0, "tip": 50.0}}
    large["hub"] = {"mass_kg": 5e4, "polar_inertia_kg_m2": 5e4, "diametral_inertia_kg_m2": 5e4}
    assert Propeller.from_dict(large, "large.toml").radius_m == 50.0


ARTICULATED_HUB = """type = "articulated"
hinge_radius_m = 0.12
flap_spring_N_m_per_rad = 3777.0
"""


@pytest.mark.parametrize("hub, message", [
    ('type = "articulated"\nhinge_radius_m = 0.3', "hinge_radius_m (0.3 m) must lie inside the blade root radius"),
    ('type = "articulated"\nhinge_radius_m = 0.45', "hinge_radius_m (0.45 m) must lie inside the blade root radius"),
    ('type = "articulated"\nhinge_radius_m = -0.01', "hub hinge_radius_m must lie in [0, 50] m, got -0.01"),
    ('type = "articulated"', "an articulated hub needs hinge_radius_m"),
    (ARTICULATED_HUB.replace("3777.0", "-10.0"), "hub flap_spring_N_m_per_rad must lie in [0, 1e+10] N m/rad, got -10"),
    (ARTICULATED_HUB + "flap_damping_N_m_s_per_rad = -1.0", "hub flap_damping_N_m_s_per_rad must lie in [0, 1e+08]"),
    (ARTICULATED_HUB + "delta3_deg = 80.0", "hub delta3_deg must lie in (-80, 80) deg, got 80"),
    (ARTICULATED_HUB + "delta3_deg = -85.0", "hub delta3_deg must lie in (-80, 80) deg, got -85"),
    (ARTICULATED_HUB + "precone_deg = 25.0", "hub precone_deg must lie in [-20, 20] deg, got 25"),
    ('type = "gimbal"\nhinge_radius_m = 0.05', "a gimbal hub has no flap hinges (its gimbal turns about the hub centre)"),
    ('type = "teetering"', "hub type must be one of 'rigid', 'articulated', 'gimbal', got 'teetering'"),
    ("flap_spring_N_m_per_rad = 100.0", "a rigid hub has no flap freedom"),
    ('type = "articulated"\nhinge_radius_m = 0.1\nflap_sprnig_N_m_per_rad = 1.0', "unknown field 'flap_sprnig_N_m_per_rad'"),
])
def test_bad_flapping_hubs_are_refused(workdir, capsys, hub, message):
    """one line naming the field, exit 2, no file."""
    path = workdir / "g5.toml"
    path.write_text(path.read_text().replace("diametral_inertia_kg_m2 = 0.7\n", "diametral_inertia_kg_m2 = 0.7\n" + hub + "\n"))
    refused(capsys, ["identify", path, "-o", workdir / "H.h5"], message, workdir)


def test_two_blades_are_refused_with_the_reason(workdir, capsys):
    path = workdir / "g5.toml"
    path.write_text(path.read_text().replace("n_blades = 5", "n_blades = 2"))
    refused(capsys, ["identify", path, "-o", workdir / "H.h5"],
            "a two-bladed rotor has periodic coefficients in the fixed frame", workdir)


def test_a_flap_spring_beyond_the_time_step_is_refused(workdir, capsys):
    """A spring so stiff that the explicit step cannot hold it (ω Δt = 14 for 1e10 N m/rad on a
    1.94 kg m² blade at 2e-4 s): refused before any run."""
    path = workdir / "g5.toml"
    path.write_text(path.read_text().replace("diametral_inertia_kg_m2 = 0.7\n", "diametral_inertia_kg_m2 = 0.7\n"
                                             + ARTICULATED_HUB.replace("3777.0", "1e10") + "\n"))
    refused(capsys, ["identify", path, "-o", workdir / "H.h5"], "too stiff for the 0.0002 s time step", workdir)


# ---- powered operating points ----------------------------------------------------------------

@pytest.mark.parametrize("trim, message", [
    ("bogus", "unknown trim 'bogus': use windmilling, collective:DEG, thrust:N or power:W"),
    ("thrust:abc", "--trim thrust needs a number after the colon"),
    ("windmilling:3", "--trim windmilling takes no target"),
    ("collective:95", "operating point collective_deg must lie in [-90, 90] deg, got 95"),
    ("thrust:1e6", "the most thrust it makes before a section reaches the airfoil's alpha_limit_deg = 15 deg (stall) "
                   "is 35710 N"),
    ("power:5e7", "the most shaft power it makes before a section reaches the airfoil's alpha_limit_deg = 15 deg"),
    ("power:-5e7", "the least shaft power it makes before a section reaches"),
])
def test_bad_or_unreachable_trims_are_refused(workdir, capsys, trim, message):
    """One line naming the trim or the limit it runs into, exit 2, no file."""
    refused(capsys, ["identify", workdir / "g5.toml", "--trim", trim, "--aero", "unsteady-inflow",
                     "-o", workdir / "H.h5"], message, workdir)


@pytest.mark.parametrize("fields, message", [
    ('trim = "thrust"', "missing field 'thrust_N' in [operating_point]"),
    ('trim = "power"\nshaft_power_W = 4e5\nthrust_N = 3000.0', "thrust_N is the target of a thrust trim, but trim = 'power'"),
    ("collective_deg = 30.0", "collective_deg is the target of a collective trim, but trim = 'windmilling'"),
    ('trim = "cruise"', "operating point trim must be one of 'windmilling', 'collective', 'thrust', 'power'"),
    ('trim = "thrust"\nthrust_N = 1e300', "operating point thrust_N must lie in [-1e+08, 1e+08] N"),
])
def test_bad_trims_in_the_propeller_file_are_refused(workdir, capsys, fields, message):
    path = workdir / "g5.toml"
    path.write_text(path.read_text().replace("speed_of_sound_m_s = 340.3\n", "speed_of_sound_m_s = 340.3\n" + fields + "\n"))
    refused(capsys, ["identify", path, "-o", workdir / "H.h5"], message, workdir)


def test_an_alpha_limit_out_of_range_is_refused(workdir, capsys):
    toml = workdir / "g5.toml"
    toml.write_text(toml.read_text().replace("CD0 = 0.0\n", "CD0 = 0.0\nalpha_limit_deg = 90.0\n"))
    refused(capsys, ["identify", toml, "-o", workdir / "H.h5"], "airfoil alpha_limit_deg must lie in [1, 45] deg", workdir)


def test_a_version_1_file_with_a_version_2_field_is_refused(h5_file, capsys):
    _attr(h5_file, "schema_version", 1)
    refused(capsys, ["derivatives", h5_file], "trim is a version-2 field, but the file says version 1")


def test_a_version_1_file_of_the_inflow_model_is_refused(h5_file, capsys):
    with h5py.File(h5_file, "a") as f:
        f.attrs["schema_version"] = 1
        del f.attrs["trim"]
        del f["trim_target"]
        f.attrs["aero_model"] = "unsteady-inflow"
    refused(capsys, ["pylon", h5_file], "a version-1 file cannot hold aero_model 'unsteady-inflow'")


@pytest.mark.parametrize("argv, message", [
    (["--nacelle-scales", "1,0"], "nacelle stiffness scale must lie in (0, 100], got 0"),
    (["--nacelle-scales", "-0.1"], "nacelle stiffness scale must lie in (0, 100], got -0.1"),
    (["--weakened-scale", "0"], "the nacelle stiffness scale must lie in (0, 100], got 0"),
    (["--rpm-fractions", "0.5,0"], "rpm fraction must lie in (0, 1.5], got 0"),
    (["--rpm-fractions", "1.6"], "rpm fraction must lie in (0, 1.5], got 1.6"),
    (["--rpm-fractions", "nan"], "rpm fraction must lie in (0, 1.5], got nan"),
    (["--collective-offsets", "x"], "'x' in 'x' is not a number"),
    (["--nacelle-scales", "1", "--rpm-fractions", "1", "--collective-offsets", "20", "--weakened-scale", "0.05"],
     "collective offset +20° (blade collective 54.16°, windmilling 34.16° at 110 m/s)"),
])
def test_bad_wingtip_grids_are_refused(workdir, capsys, argv, message):
    """a mount scale ≤ 0, an rpm fraction outside (0, 1.5] and a
    pitch that stalls the linear polar at 110 m/s — one line, exit 2, no file (the output directory
    is not even made)."""
    line = refused(capsys, ["sensitivity", "--study", "wingtip", *argv, "-o", "study"], message, workdir)
    assert not (workdir / "study").exists()
    if "collective offset" in message:
        assert "stall" in line or "linear polar" in line


def test_wingtip_options_belong_to_the_wingtip_study(workdir, capsys):
    refused(capsys, ["sensitivity", "--study", "quick", "--rpm-fractions", "0.9", "-o", "study"],
            "--rpm-fractions belongs to the wingtip study (--study wingtip)", workdir)
