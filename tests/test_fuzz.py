"""Property-based fuzz of every input the command line reads — propeller, variants and pylon TOML;
transfer-matrix and aircraft HDF5 files; the options — against the contract of docs/cli.md#conventions: exit 2 with
one line on stderr, no traceback, nothing on stdout and no output file; or exit 0 with a result
identical to the unmodified input's (a removed field whose default is the file's value, an integer
written as a float).  The mutations are the survey's kinds: fields removed, retyped, set non-finite or
out of range, tables dropped, files truncated.  A fixed seed (derandomized); more examples with -m slow."""

import contextlib
import io
import json
import math
import os
import shutil
import tempfile
import tomllib
from dataclasses import replace
from pathlib import Path

import h5py
import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings, strategies as st

from tmflutter.cli import main
from tmflutter.io.hdf5 import read_aircraft_model, write_aircraft_model, write_transfer_matrix

from support import AIRCRAFT_MODEL, G5, ROOT, VARIANTS, cases
from support.helpers.toml_writer import dumps

PYLON = ROOT / "aircraft" / "pylon.toml"
QUICK, LONG = 60, 600  # examples per family: the default run, and -m slow


def fuzz(examples):
    return settings(max_examples=examples, derandomize=True, deadline=None, database=None,
                    suppress_health_check=list(HealthCheck))


# ---- running the command line and the contract ------------------------------------------------------

def run(argv, cwd):
    """(exit status, stdout, stderr) of the command line run in ``cwd``."""
    out, err = io.StringIO(), io.StringIO()
    previous = os.getcwd()
    os.chdir(cwd)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main([str(a) for a in argv])
    finally:
        os.chdir(previous)
    return code, out.getvalue(), err.getvalue()


def holds_the_contract(argv, cwd, outputs, baseline, result):
    """Exit 2 with one error line and no output; or 0 with ``result()`` equal to ``baseline``."""
    code, out, err = run(argv, cwd)
    assert "Traceback" not in err and "internal error" not in err, err
    assert not (Path(cwd) / "MUJOCO_LOG.TXT").exists()
    if code == 2:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("tmflutter") and ": error: " in lines[0], err
        assert out == ""
        assert not [p for p in outputs if Path(p).exists()], "an output was written for a refused input"
        event("refused")
        return "refused"
    assert code == 0, (code, err)
    assert result(out) == baseline, f"a changed input gave another result: {argv}"
    event("accepted, the same result")
    return "same"


def strict_json(text):
    return json.loads(text, parse_constant=lambda c: (_ for _ in ()).throw(AssertionError(f"{c} in JSON")))


@pytest.fixture(scope="module")
def space(tmp_path_factory):
    """The files the families mutate: G5 and its variants, the pylon model, a transfer matrix of G5
    at two airspeeds, an aircraft model of the generic turboprop's 12 lowest modes."""
    from tmflutter.identify import identify
    from tmflutter.inputs.propeller import load_propeller
    base = tmp_path_factory.mktemp("fuzz")
    for source in (G5, VARIANTS, PYLON):
        shutil.copy(source, base / source.name)
    prop, s = load_propeller(G5)
    s = replace(s, record_s=0.3, df_hz=0.5)
    ops = [replace(prop.reference, airspeed_m_s=v) for v in (120.0, 142.0)]
    write_transfer_matrix(base / "h.h5", identify(cases(prop, s, "rigid", "quasi-steady", ops)))
    m, n = read_aircraft_model(AIRCRAFT_MODEL), 12
    small = replace(m, frequency_hz=m.frequency_hz[:n], labels=m.labels[:n], rigid=m.rigid[:n],
                    damping_ratio=m.damping_ratio[:n], Q_gen=m.Q_gen[:, :n, :n], hub_shapes=m.hub_shapes[:, :, :n],
                    gyroscopic=m.gyroscopic[:n, :n])
    write_aircraft_model(base / "aircraft.h5", small)
    return base


def _example_dir(space):
    return Path(tempfile.mkdtemp(dir=space))


# ---- TOML families ---------------------------------------------------------------------------------

BAD_VALUES = st.sampled_from([math.nan, math.inf, -math.inf, 1e300, -1e300, "text", True, [], [1.0, "x"],
                              {"x": 1.0}, 10**400])


def _paths(d, prefix=()):
    """Every key path of a parsed TOML document: tables and leaves."""
    for k, v in d.items():
        yield prefix + (k,)
        if isinstance(v, dict):
            yield from _paths(v, prefix + (k,))


@st.composite
def toml_mutation(draw, source: Path):
    """A mutated copy of a TOML file's text (and a label for the report)."""
    text = source.read_text()
    data = tomllib.loads(text)
    kind = draw(st.sampled_from(["remove", "bad value", "retype", "unknown field", "truncate"]))
    if kind == "truncate":
        lines = text.splitlines(keepends=True)
        return "".join(lines[:draw(st.integers(0, len(lines) - 1))])
    path = draw(st.sampled_from(sorted(_paths(data))))
    parent = data
    for key in path[:-1]:
        parent = parent[key]
    key = path[-1]
    if kind == "remove":
        del parent[key]
    elif kind == "bad value":
        parent[key] = draw(BAD_VALUES)
    elif kind == "retype":
        value = parent[key]
        if isinstance(value, bool) or isinstance(value, (dict, list)):
            parent[key] = str(value)
        elif isinstance(value, int):
            parent[key] = float(value)
        elif isinstance(value, float):
            parent[key] = int(value) if value.is_integer() else str(value)
        else:
            parent[key] = [value]
    else:
        target = parent[key] if isinstance(parent[key], dict) else parent
        target["misspeled_field"] = 1.0
    return dumps(data)


def _mjcf(folder):
    return lambda out: (Path(folder) / "out.xml").read_text()


class Baselines(dict):
    """The unmodified inputs' results, by family (a short repr for hypothesis' report)."""

    def __repr__(self):
        return f"<baseline results of {len(self)} commands>"


@pytest.fixture(scope="module")
def baselines(space):
    """The unmodified inputs' results."""
    out = Baselines()
    for blades in ("rigid", "elastic"):
        code, _, err = run(["model", "g5.toml", "--blades", blades, "--collective-deg", "30", "--mjcf", "out.xml"], space)
        assert code == 0, err
        out[("propeller", blades)] = (space / "out.xml").read_text()
    for variant in ("CLa_const_plus", "CL0_grad_minus", "sweep_plus", "CD0_const_plus"):
        code, _, err = run(["model", "g5.toml", "--variant", variant, "--collective-deg", "30", "--mjcf", "out.xml"],
                           space)
        assert code == 0, err
        out[("variant", variant)] = (space / "out.xml").read_text()
    code, text, err = run(["pylon", "h.h5", "--model", "pylon.toml", "--at", "5", "5", "--json"], space)
    assert code == 0, err
    out["pylon"] = strict_json(text)
    for name, argv in (("derivatives", ["derivatives", "h.h5", "--json"]),
                       ("pylon at", ["pylon", "h.h5", "--at", "6", "6", "--op", "1", "--json"]),
                       ("aircraft", ["aircraft", "h.h5", "--model", "aircraft.h5", "--speeds", "120:142:11", "--json"])):
        code, text, err = run(argv, space)
        assert code == 0, err
        out[name] = strict_json(text)
    (space / "out.xml").unlink()
    return out


def _propeller(space, baselines, mutation, blades):
    folder = _example_dir(space)
    (folder / "g5.toml").write_text(mutation)
    argv = ["model", "g5.toml", "--blades", blades, "--collective-deg", "30", "--mjcf", "out.xml"]
    holds_the_contract(argv, folder, [folder / "out.xml"], baselines[("propeller", blades)], _mjcf(folder))


def _variants(space, baselines, mutation, variant):
    folder = _example_dir(space)
    shutil.copy(space / "g5.toml", folder / "g5.toml")
    (folder / "variants.toml").write_text(mutation)
    argv = ["model", "g5.toml", "--variant", variant, "--collective-deg", "30", "--mjcf", "out.xml"]
    holds_the_contract(argv, folder, [folder / "out.xml"], baselines[("variant", variant)], _mjcf(folder))


def _pylon(space, baselines, mutation):
    folder = _example_dir(space)
    (folder / "pylon.toml").write_text(mutation)
    argv = ["pylon", space / "h.h5", "--model", "pylon.toml", "--at", "5", "5", "--json"]
    holds_the_contract(argv, folder, [], baselines["pylon"], strict_json)


VARIANT_NAMES = st.sampled_from(["CLa_const_plus", "CL0_grad_minus", "sweep_plus", "CD0_const_plus"])


@fuzz(QUICK)
@given(mutation=toml_mutation(G5), blades=st.sampled_from(["rigid", "elastic"]))
def test_propeller_file(space, baselines, mutation, blades):
    _propeller(space, baselines, mutation, blades)


@fuzz(QUICK)
@given(mutation=toml_mutation(VARIANTS), variant=VARIANT_NAMES)
def test_variants_file(space, baselines, mutation, variant):
    _variants(space, baselines, mutation, variant)


@fuzz(QUICK)
@given(mutation=toml_mutation(PYLON))
def test_pylon_file(space, baselines, mutation):
    _pylon(space, baselines, mutation)


# ---- HDF5 families ---------------------------------------------------------------------------------

def _members(path):
    """(name, is_attribute) of every dataset and attribute of an HDF5 file (groups' attributes too)."""
    out = []
    with h5py.File(path, "r") as f:
        out += [(f"@{k}", True) for k in f.attrs]

        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                out.append((name, False))
            for k in obj.attrs:
                out.append((f"{name}@{k}", True))
        f.visititems(visit)
    return sorted(out)


# Attributes whose value is free text (a name, provenance): another text is not damage.
FREE_TEXT = {"@propeller", "@variant", "@created_utc", "@inputs_sha256", "@software_version", "@name",
             "@parameters_toml"}
BAD_ATTRIBUTES = st.sampled_from([math.nan, -1.0, 0.0, 1e300, "bogus", np.array([1, 1]), b"\xff\xfe", True])


@st.composite
def hdf5_mutation(draw, source: Path):
    """A function that damages a copy of the HDF5 file ``source`` in one of the survey's ways."""
    kind = draw(st.sampled_from(["remove", "bad attribute", "retype", "non-finite", "out of range", "group",
                                 "truncate"]))
    if kind == "truncate":
        return Damage(kind, "", cut=draw(st.integers(0, source.stat().st_size - 1)))
    members = _members(source)
    attributes = [m for m, a in members if a]
    datasets = [m for m, a in members if not a]
    name = draw(st.sampled_from(attributes if kind == "bad attribute" else
                                [m for m, _ in members] if kind == "remove" else datasets))
    value = draw(BAD_ATTRIBUTES)
    if name in FREE_TEXT and isinstance(value, str):
        value = math.nan  # any name is a valid name: a damaged name is a name of another type
    fraction = draw(st.floats(0.0, 1.0))
    big = draw(st.sampled_from([1e300, -1e300]))  # beyond every field's range (a plausible value is not damage)
    return Damage(kind, name, value, fraction, big)


class Damage:
    """One damage to an HDF5 file (its repr says which, for the report of a failing example)."""

    def __init__(self, kind, name, value=None, fraction=0.0, big=0.0, cut=None):
        self.kind, self.name, self.value, self.fraction, self.big, self.cut = kind, name, value, fraction, big, cut

    def __repr__(self):
        return f"Damage({self.kind!r}, {self.name!r}, value={self.value!r}, at={self.fraction:.3f}, big={self.big})"

    def __call__(self, path):
        kind, name, value, fraction, big = self.kind, self.name, self.value, self.fraction, self.big
        if kind == "truncate":
            path.write_bytes(path.read_bytes()[:self.cut])
            return
        with h5py.File(path, "a") as f:
            if "@" in name:
                where, attr = name.split("@")
                obj = f[where] if where else f
                if kind == "remove":
                    del obj.attrs[attr]
                else:
                    obj.attrs[attr] = value
                return
            data = f[name][()]
            del f[name]
            if kind == "remove":
                return
            if kind == "group":
                f.create_group(name)
                return
            array = np.array(data)
            if kind == "retype":
                if array.dtype.kind == "c":
                    f[name] = array.real
                elif array.dtype.kind in "fi":
                    f[name] = array.astype("S8")
                else:
                    f[name] = np.arange(float(max(array.size, 1)))
                return
            if array.dtype.kind not in "fc" or array.size == 0:
                f[name] = array
                return
            flat = array.reshape(-1)
            k = min(int(fraction * flat.size), flat.size - 1)
            flat[k] = np.nan if kind == "non-finite" else big
            f[name] = flat.reshape(array.shape)


def _hdf5(space, baselines, damage, source_name, argv, baseline_name):
    folder = _example_dir(space)
    for name in ("h.h5", "aircraft.h5"):
        shutil.copy(space / name, folder / name)
    damage(folder / source_name)
    holds_the_contract(argv, folder, [], baselines[baseline_name], strict_json)


TRANSFER_MATRIX_COMMANDS = {"derivatives": ["derivatives", "h.h5", "--json"],
                            "pylon at": ["pylon", "h.h5", "--at", "6", "6", "--op", "1", "--json"]}
AIRCRAFT_COMMAND = ["aircraft", "h.h5", "--model", "aircraft.h5", "--speeds", "120:142:11", "--json"]


def _transfer_matrix(space, baselines, data):
    damage = data.draw(hdf5_mutation(space / "h.h5"))
    which = data.draw(st.sampled_from(sorted(TRANSFER_MATRIX_COMMANDS)))
    _hdf5(space, baselines, damage, "h.h5", TRANSFER_MATRIX_COMMANDS[which], which)


def _aircraft(space, baselines, data):
    _hdf5(space, baselines, data.draw(hdf5_mutation(space / "aircraft.h5")), "aircraft.h5", AIRCRAFT_COMMAND,
          "aircraft")


@fuzz(QUICK)
@given(data=st.data())
def test_transfer_matrix_file(space, baselines, data):
    _transfer_matrix(space, baselines, data)


@fuzz(QUICK // 3)
@given(data=st.data())
def test_aircraft_model_file(space, baselines, data):
    _aircraft(space, baselines, data)


# ---- options ----------------------------------------------------------------------------------------

NUMBERS = ["nan", "inf", "-inf", "-1", "0", "1e300", "1e-300", "9" * 5000, "", "abc", "1,2", "5", "142", "0.5"]
PATHS = ["missing.h5", ".", "/dev/null", "fifo", "h.h5", "g5.toml", "x" * 300 + ".png", "sub/", "out.png"]


def _options():
    """(argv, output paths) of one odd command line."""
    number, path = st.sampled_from(NUMBERS), st.sampled_from(PATHS)
    derivatives = st.tuples(st.just(["derivatives", "h.h5"]), st.lists(st.one_of(
        st.tuples(st.just("--band"), number), st.tuples(st.just("--op"), number), st.just(("--json",)),
        st.tuples(st.just("--plot"), path)), max_size=3))
    pylon = st.tuples(st.just(["pylon", "h.h5"]), st.lists(st.one_of(
        st.tuples(st.just("--at"), number, number), st.tuples(st.just("--op"), number), st.just(("--json",)),
        st.tuples(st.just("--model"), path), st.tuples(st.just("--reference"), path),
        st.tuples(st.just("--overlay"), path)), max_size=3))
    aircraft = st.tuples(st.just(["aircraft", "h.h5", "--model", "aircraft.h5"]), st.lists(st.one_of(
        st.tuples(st.just("--speeds"), st.sampled_from(["120:142:11", "0:1e9:1", "142:120:1", "nan:1:1", "1:2"])),
        st.just(("--json",)), st.just(("--no-propeller",)), st.tuples(st.just("--plot"), path)), max_size=3))
    model = st.tuples(st.just(["model", "g5.toml"]), st.lists(st.one_of(
        st.tuples(st.just("--collective-deg"), number), st.tuples(st.just("--variant"), st.sampled_from(
            ["nominal", "nope", "", "GJ_plus"])), st.tuples(st.just("--blades"), st.sampled_from(["rigid", "soft"])),
        st.tuples(st.just("--mjcf"), path), st.tuples(st.just("--rpm"), number)), max_size=4))
    # commands that would run for minutes: each gets one option that must be refused before any work
    long = st.tuples(st.sampled_from([["identify", "g5.toml", "-o", "out.h5"], ["modes", "g5.toml"],
                                      ["timedomain", "g5.toml", "--f-pitch", "5", "--f-yaw", "5"],
                                      ["sensitivity", "--study", "quick", "-o", "study"]]),
                     st.lists(st.sampled_from([("--jobs", "99"), ("--rpm", "1e-300"), ("--density", "0"),
                                               ("--airspeed", "1e-4"), ("--timestep", "1"), ("--jobs", "0"),
                                               ("--n-modes", "1000000"), ("--airspeed", "100", "100")]),
                              min_size=1, max_size=2))
    return st.one_of(derivatives, pylon, aircraft, model, long)


def _odd_options(space, argv_parts):
    head, options = argv_parts
    folder = _example_dir(space)
    for name in ("h.h5", "aircraft.h5", "g5.toml", "variants.toml"):
        shutil.copy(space / name, folder / name)
    os.mkfifo(folder / "fifo")
    argv = list(head) + [x for option in options for x in option]
    before = sorted(p.name for p in folder.iterdir())
    with pytest.MonkeyPatch.context() as mp:
        import tmflutter.cli
        import tmflutter.identify

        def would_run(*args, **kwargs):
            raise AssertionError(f"a long command was accepted with a bad option: {argv}")
        for module, name in ((tmflutter.identify, "identify"), (tmflutter.identify, "trim_rotor")):
            mp.setattr(module, name, would_run)
        import tmflutter.model.rotor_modes
        import tmflutter.study.run
        import tmflutter.validation.timedomain
        mp.setattr(tmflutter.model.rotor_modes, "blade_modes", would_run)
        mp.setattr(tmflutter.study.run, "run_plan", would_run)
        mp.setattr(tmflutter.validation.timedomain, "time_domain_modes", would_run)
        code, out, err = run(argv, folder)
    assert "Traceback" not in err and "internal error" not in err, (argv, err)
    assert code in (0, 1, 2), (argv, code, err)
    event(f"exit {code}")
    after = sorted(p.name for p in folder.iterdir())
    if code == 2:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("tmflutter") and ": error: " in lines[0], (argv, err)
        assert out == "" and after == before, (argv, after)
    elif "--json" in argv:
        strict_json(out)


@fuzz(QUICK)
@given(argv=_options())
def test_command_line_options(space, argv):
    _odd_options(space, argv)


# ---- the long runs ----------------------------------------------------------------------------------

# ---- what a file says against what it holds: one family per kind of silent acceptance ------------

def refused_without_a_trace(argv, cwd, outputs=()):
    """Exit 2, one line on stderr naming the problem, nothing on stdout, no output or directory made."""
    code, out, err = run(argv, cwd)
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and ": error: " in lines[0], (argv, code, err)
    assert out == "" and not [p for p in outputs if Path(p).exists()], (argv, outputs)
    assert not (Path(cwd) / "MUJOCO_LOG.TXT").exists()
    event("refused")


ELASTIC_TABLES = ("EI_oop_N_m2", "EI_ip_N_m2", "GJ_N_m2")


@st.composite
def bad_station(draw):
    """G5 with a stiffness station of a value no blade has (zero, negative, beyond 1e11 N m²) at a
    radius between two of the table's own stations — where a check of sampled radii does not look."""
    data = tomllib.loads(G5.read_text())
    name = draw(st.sampled_from(ELASTIC_TABLES))
    table = data["blade"]["elastic"][name]
    k = draw(st.integers(0, len(table["r_m"]) - 2))
    a, b = table["r_m"][k], table["r_m"][k + 1]
    r = draw(st.floats(a + 1e-4 * (b - a), b - 1e-4 * (b - a)))
    value = draw(st.sampled_from([0.0, -5e4, -1.0, 2e11]))
    table["r_m"].insert(k + 1, r)
    table["values"].insert(k + 1, value)
    return dumps(data)


@st.composite
def short_table(draw):
    """G5 with a radial table that stops short of the blade root or tip by more than the tolerance:
    its first or last stations dropped, or moved inwards."""
    data = tomllib.loads(G5.read_text())
    name = draw(st.sampled_from(ELASTIC_TABLES))
    table = data["blade"]["elastic"][name]
    end = draw(st.sampled_from(["root", "tip"]))
    how = draw(st.sampled_from(["drop", "move"]))
    if how == "drop":
        k = draw(st.integers(1, len(table["r_m"]) - 2))
        sl = slice(k, None) if end == "root" else slice(None, len(table["r_m"]) - k)
        table["r_m"], table["values"] = table["r_m"][sl], table["values"][sl]
    else:
        shift = draw(st.floats(1e-5, 0.15))
        i = 0 if end == "root" else -1
        table["r_m"][i] += shift if end == "root" else -shift
    return dumps(data)


def _blade_refused(space, text):
    folder = _example_dir(space)
    (folder / "g5.toml").write_text(text)
    refused_without_a_trace(["model", "g5.toml", "--blades", "elastic", "--collective-deg", "30", "--mjcf", "out.xml"],
                            folder, [folder / "out.xml"])


@fuzz(QUICK // 3)
@given(text=bad_station())
def test_a_bad_stiffness_station_is_refused(space, text):
    _blade_refused(space, text)


@fuzz(QUICK // 3)
@given(text=short_table())
def test_a_table_short_of_the_blade_is_refused(space, text):
    _blade_refused(space, text)


@fuzz(QUICK // 3)
@given(a=st.floats(100.0, 303.0), v=st.floats(100.0, 200.0))
def test_an_operating_point_beyond_the_mach_limit_is_refused(space, a, v):
    """Speeds of sound and airspeeds that put G5's tip beyond helical Mach 0.95 (√(V² + 251.3²)/a):
    identify refuses before any run."""
    if math.hypot(v, 1600 * math.pi / 30 * 1.5) / a <= 0.951:
        return
    data = tomllib.loads(G5.read_text())
    data["operating_point"].update(speed_of_sound_m_s=a, airspeed_m_s=v)
    folder = _example_dir(space)
    (folder / "g5.toml").write_text(dumps(data))
    refused_without_a_trace(["identify", "g5.toml", "--quiet", "-o", "h.h5"], folder, [folder / "h.h5"])


@st.composite
def bad_list(draw, values):
    """A comma-separated list with an empty item or an item twice."""
    items = [draw(values) for _ in range(draw(st.integers(1, 4)))]
    kind = draw(st.sampled_from(["empty", "twice", "nothing"]))
    if kind == "nothing":
        return draw(st.sampled_from(["", " ", ",", ",,"]))
    if kind == "twice":
        items.insert(draw(st.integers(0, len(items))), draw(st.sampled_from(items)))
    else:
        items.insert(draw(st.integers(0, len(items))), draw(st.sampled_from(["", " "])))
    return ",".join(items)


STUDY_LISTS = [("wingtip", "--nacelle-scales", st.sampled_from(["1", "0.5", "0.15", "0.05"])),
               ("wingtip", "--rpm-fractions", st.sampled_from(["1", "0.9", "0.75", "0.5"])),
               ("wingtip", "--collective-offsets", st.sampled_from(["-4", "0", "4", "8"])),
               ("interactions", "--pairs", st.sampled_from(["CLa:sweep", "CL0:CMa", "sweep:GJ"])),
               ("morris", "--parameters", st.sampled_from(["CLa", "CMa", "sweep", "CD0"]))]


@fuzz(QUICK // 2)
@given(data=st.data())
def test_a_bad_study_option_list_starts_no_work(space, data):
    """An empty item, an item twice or nothing at all in a study's list option: refused, and no
    study directory made."""
    study, option, values = data.draw(st.sampled_from(STUDY_LISTS))
    folder = _example_dir(space)
    refused_without_a_trace(["sensitivity", "--study", study, option, data.draw(bad_list(values)), "--quiet",
                             "-o", "study"], folder, [folder / "study"])


@pytest.mark.slow
@fuzz(LONG)
@given(mutation=toml_mutation(G5), blades=st.sampled_from(["rigid", "elastic"]))
def test_propeller_file_long(space, baselines, mutation, blades):
    _propeller(space, baselines, mutation, blades)


@pytest.mark.slow
@fuzz(LONG)
@given(mutation=toml_mutation(VARIANTS), variant=VARIANT_NAMES)
def test_variants_file_long(space, baselines, mutation, variant):
    _variants(space, baselines, mutation, variant)


@pytest.mark.slow
@fuzz(LONG)
@given(mutation=toml_mutation(PYLON))
def test_pylon_file_long(space, baselines, mutation):
    _pylon(space, baselines, mutation)


@pytest.mark.slow
@fuzz(LONG)
@given(data=st.data())
def test_transfer_matrix_file_long(space, baselines, data):
    _transfer_matrix(space, baselines, data)


@pytest.mark.slow
@fuzz(LONG // 4)
@given(data=st.data())
def test_aircraft_model_file_long(space, baselines, data):
    _aircraft(space, baselines, data)


@pytest.mark.slow
@fuzz(LONG)
@given(argv=_options())
def test_command_line_options_long(space, argv):
    _odd_options(space, argv)
