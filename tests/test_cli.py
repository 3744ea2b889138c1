"""Command line: JSON on stdout only, and bad input → one clear line, non-zero exit, no file left."""

import json
import shutil

import h5py
import pytest

from tmflutter.cli import main

from support import G5, VARIANTS


@pytest.fixture
def workdir(tmp_path):
    shutil.copy(G5, tmp_path / "g5.toml")
    shutil.copy(VARIANTS, tmp_path / "variants.toml")
    return tmp_path


def _error_line(capsys):
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.startswith("tmflutter: ")]
    assert "Traceback" not in err
    assert len(lines) == 1, err
    return lines[0]


def test_identify_then_derivatives_json(workdir, capsys):
    out = workdir / "H.h5"
    assert main(["identify", str(workdir / "g5.toml"), "--aero", "quasi-steady", "--quiet", "-o", str(out)]) == 0
    capsys.readouterr()
    assert main(["derivatives", str(out), "--json"]) == 0
    captured = capsys.readouterr()
    data = json.loads(captured.out)  # exactly one JSON object on stdout
    assert data["derivatives"]["Cz_theta"][0] < 0 and data["aero_model"] == "quasi-steady"
    assert data["checks"]["linearity_error"][0] < 0.01
    assert main(["derivatives", str(out), "--plot", str(workdir / "bode.png")]) == 0
    assert (workdir / "bode.png").stat().st_size > 10000
    assert main(["model", str(workdir / "g5.toml"), "--mjcf", str(workdir / "g5.xml")]) == 0
    import mujoco
    assert mujoco.MjModel.from_xml_path(str(workdir / "g5.xml")).nbody == 8


BAD_TOML = [
    ("radius_m = 1.5\n", "", "missing field 'radius_m'"),
    ("chord_m = {", "chrod_m = {", "missing field 'chord_m' in [blade] of g5.toml (found 'chrod_m': misspelled?)"),
    ("sweep_m = 0.0", "swep_m = 0.0", "unknown field 'swep_m' in [blade] of g5.toml (did you mean 'sweep_m'?)"),
    ("chord_m = { root = 0.22", "chord_m = { root = -0.22", "chord_m must be at least 0.001 m"),
    ("chord_m = { root = 0.22", "chord_m = { root = nan", "must be finite"),
    ("radius_m = 1.5", "radius_m = 0.25", "must exceed the blade root_radius_m"),
    ("n_blades = 5", "n_blades = 0", "n_blades must be an integer from 3 to 12"),
    ("[airfoil]", "[airfoil", "not valid TOML"),
]


@pytest.mark.parametrize("old, new, message", BAD_TOML)
def test_bad_propeller_file(workdir, capsys, old, new, message):
    toml = workdir / "g5.toml"
    text = toml.read_text()
    assert old in text
    toml.write_text(text.replace(old, new, 1))
    out = workdir / "H.h5"
    assert main(["identify", str(toml), "--quiet", "-o", str(out)]) == 2
    assert message in _error_line(capsys)
    assert sorted(p.name for p in workdir.iterdir()) == ["g5.toml", "variants.toml"]


def test_unknown_variant(workdir, capsys):
    assert main(["identify", str(workdir / "g5.toml"), "--variant", "CLa_plus", "--quiet",
                 "-o", str(workdir / "H.h5")]) == 2
    assert "unknown variant 'CLa_plus'" in _error_line(capsys)
    assert not (workdir / "H.h5").exists()


def test_trim_that_cannot_converge(workdir, capsys):
    toml = workdir / "g5.toml"
    toml.write_text(toml.read_text() + "\n[trim]\ncollective_min_deg = 0.0\ncollective_max_deg = 10.0\n")
    assert main(["identify", str(toml), "--quiet", "-o", str(workdir / "H.h5")]) == 2
    assert "windmilling trim did not converge" in _error_line(capsys)
    assert sorted(p.name for p in workdir.iterdir()) == ["g5.toml", "variants.toml"]


def test_diverging_simulation(workdir, capsys, monkeypatch):
    """A pulse run that MuJoCo resets (a diverging simulation) stops the identification cleanly."""
    import tmflutter.identify.plan as plan  # where a run's pulse is made (RunJob.trajectory)
    original = plan.pulse_trajectory

    def blowing_up(*args, **kwargs):
        traj = original(*args, **kwargs)
        traj.acceleration[len(traj.time_s) // 2:] = 1e14
        return traj

    monkeypatch.setattr(plan, "pulse_trajectory", blowing_up)
    assert main(["identify", str(workdir / "g5.toml"), "--quiet", "-o", str(workdir / "H.h5")]) == 2
    assert "diverged: MuJoCo reported bad (diverging) accelerations" in _error_line(capsys)
    assert sorted(p.name for p in workdir.iterdir()) == ["g5.toml", "variants.toml"]


def test_bad_transfer_matrix_files(workdir, capsys):
    junk = workdir / "junk.h5"
    junk.write_bytes(b"not hdf5 at all")
    assert main(["derivatives", str(junk)]) == 2
    assert "is not an HDF5 file" in _error_line(capsys)
    other = workdir / "other.h5"
    with h5py.File(other, "w") as f:
        f.attrs["schema"] = "someone.elses"
    assert main(["derivatives", str(other), "--json"]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and "is not a tmflutter.transfer_matrix file" in captured.err


def test_bad_arguments_exit_non_zero(workdir):
    assert main(["identify", str(workdir / "g5.toml"), "--airspeed", "-5", "-o", "x.h5"]) == 2
    assert main(["--version"]) == 0


def test_debug_shows_the_traceback(workdir, capsys):
    """--debug prints the traceback, then the error's line; the exit status stays 2 (refused), not
    the 1 of an uncaught exception, which means "written, self-check failed"."""
    assert main(["--debug", "identify", str(workdir / "g5.toml"), "--variant", "nope", "-o",
                 str(workdir / "H.h5")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[0] == "Traceback (most recent call last):" and "InputError" in err[-2]
    assert err[-1] == "tmflutter: error: unknown variant 'nope'"
    assert not (workdir / "H.h5").exists()


@pytest.mark.parametrize("argv, message", [
    (["identify", "{toml}", "--airspeed", "-5", "-o", "x.h5"], "must be positive"),
    (["identify", "{toml}", "--jobs", "0", "-o", "x.h5"], "must be at least 1"),
    (["model", "{toml}", "--collective-deg", "nan", "--mjcf", "m.xml"], "between -90 and 90"),
    (["model", "{toml}", "--collective-deg", "inf", "--mjcf", "m.xml"], "between -90 and 90"),
    (["identify", "{toml}", "--aero", "potential", "-o", "x.h5"], "invalid choice"),
])
def test_argument_errors_are_one_line(workdir, capsys, argv, message):
    assert main([a.format(toml=workdir / "g5.toml") for a in argv]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and message in err


@pytest.mark.parametrize("argv, message", [
    (["identify", "{toml}", "--quiet", "-o", "/proc/H.h5"], "cannot write /proc/H.h5"),
    (["identify", "{toml}", "--quiet", "-o", "{dir}/missing/H.h5"], "does not exist"),
    (["identify", "{toml}", "--quiet", "-o", ""], "not a file name"),
    (["model", "{toml}", "--mjcf", "{dir}"], "it is a directory"),
    (["identify", "{toml}", "--quiet", "--rpm", "20000", "-o", "{dir}/H.h5"], "lower the time step"),
    (["identify", "{toml}", "--quiet", "--variants", "{dir}/nope.toml", "-o", "{dir}/H.h5"], "does not exist"),
])
def test_unusable_requests_fail_before_work(workdir, capsys, argv, message):
    assert main([a.format(toml=workdir / "g5.toml", dir=workdir) for a in argv]) == 2
    assert message in _error_line(capsys)
    assert sorted(p.name for p in workdir.iterdir()) == ["g5.toml", "variants.toml"]


def test_derivatives_option_errors(workdir, capsys, g5_quasi_steady):
    from tmflutter.io.hdf5 import write_transfer_matrix
    path = workdir / "H.h5"
    write_transfer_matrix(path, g5_quasi_steady)
    for argv, message in ((["--band", "1000"], "exceeds the highest identified frequency"),
                          (["--plot", str(workdir / "x.xyz")], "must end in .png, .pdf or .svg"),
                          (["--op", "1"], "give --plot too"),
                          (["--op", "3", "--plot", str(workdir / "b.png")], "out of range")):
        assert main(["derivatives", str(path), *argv]) == 2
        assert message in _error_line(capsys)


def test_failed_self_check_exits_one_and_keeps_the_file(workdir, capsys):
    toml = workdir / "g5.toml"
    toml.write_text(toml.read_text() + "\n[identification]\ntranslation_amplitude_m = 0.3\n")
    out = workdir / "H.h5"
    assert main(["identify", str(toml), "--aero", "quasi-steady", "--quiet", "-o", str(out)]) == 1
    err = capsys.readouterr().err
    assert "tmflutter: warning: self-check failed: linearity" in err
    assert out.exists()
