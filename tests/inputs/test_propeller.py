"""Input files: the shipped G5 and variants, validation of bad fields, a fuzz of the loader."""

import copy
import math
import tomllib

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from tmflutter.errors import InputError
from tmflutter.inputs.propeller import Propeller, load_propeller
from tmflutter.inputs.variants import find_variant

from support import G5


def g5_dict():
    with open(G5, "rb") as fh:
        return tomllib.load(fh)


def test_g5_matches_spec(g5):
    prop, _ = g5
    assert (prop.n_blades, prop.rotation, prop.radius_m, prop.blade.root_radius_m) == (5, "clockwise", 1.5, 0.3)
    assert float(prop.blade.chord_m(0.3)) == pytest.approx(0.22)
    assert float(prop.blade.chord_m(1.5)) == pytest.approx(0.14)
    assert float(prop.blade.mass_per_length_kg_m(0.3)) == 4.0
    assert float(prop.blade.mass_per_length_kg_m(1.5)) == 1.5
    assert prop.blade.n_sections >= 20
    assert prop.airfoil.CLa_per_rad == 6.5894
    ref = prop.reference
    assert (ref.airspeed_m_s, ref.density_kg_m3, ref.speed_of_sound_m_s) == (142.0, 1.225, 340.3)
    assert ref.rotor_speed_rad_s == pytest.approx(1600 * 2 * math.pi / 60)
    # twist: zero angle of attack at +30° collective everywhere
    r = np.linspace(0.3, 1.5, 13)
    np.testing.assert_allclose(prop.blade.twist(r) + math.radians(30), np.arctan(142.0 / (ref.rotor_speed_rad_s * r)))


def test_variants_cover_spec(variants, g5):
    prop, _ = g5
    rigid = [v for v in variants.values() if "rigid" in v.blades]
    elastic = [v for v in variants.values() if "elastic" in v.blades]
    assert (len(rigid), len(elastic)) == (17, 23)  # docs/models.md#blade-parameter-variants: 16 and 22, and the geometric sweep
    names = {f"{p}_{k}_{s}" for p in ("CLa", "CL0", "CMa") for k in ("const", "grad") for s in ("plus", "minus")}
    names |= {"nominal", "CD0_const_plus", "CD0_grad_plus", "sweep_plus", "sweep_geometric_plus"}
    names |= {f"{p}_{s}" for p in ("EIoop", "EIip", "GJ") for s in ("plus", "minus")}
    assert set(variants) == names
    # a radial gradient raises the coefficient outboard: X(r) = X + 2 (r/R − 0.5) dX
    p = variants["CLa_grad_plus"].apply(prop, "rigid")
    c = p.airfoil.coefficients(np.array([0.0, 0.75, 1.5]), 1.5)["CLa"]
    np.testing.assert_allclose(c, [6.5894 - 0.6589, 6.5894, 6.5894 + 0.6589])
    assert variants["CL0_const_minus"].apply(prop, "rigid").airfoil.CL0 == -0.5
    assert variants["sweep_plus"].apply(prop, "rigid").blade.sweep_m == 0.1


def test_unknown_variant_suggests_the_closest(variants):
    with pytest.raises(InputError, match="unknown variant 'CLa_plus' .*did you mean 'CLa_"):
        find_variant(variants, "CLa_plus")


def test_stiffness_variant_needs_elastic_blades(variants, g5):
    with pytest.raises(InputError, match="elastic"):
        variants["GJ_plus"].apply(g5[0], "rigid")


def _set(d, path, value):
    for key in path[:-1]:
        d = d[key]
    if value is _DELETE:
        del d[path[-1]]
    else:
        d[path[-1]] = value


_DELETE = object()

BAD_FIELDS = [
    (("propeller", "radius_m"), _DELETE, "missing field 'radius_m' in \\[propeller\\]"),
    (("blade", "chrod_m"), {"root": 0.2, "tip": 0.1}, "unknown field 'chrod_m' in \\[blade\\].*did you mean 'chord_m'"),
    (("blade", "chord_m", "root"), -0.22, "chord_m must be at least 0.001 m"),
    (("blade", "chord_m", "tip"), math.nan, "must be finite"),
    (("propeller", "radius_m"), 0.2, "must exceed the blade root_radius_m"),
    (("propeller", "n_blades"), 0, "n_blades must be an integer from 3 to 12"),
    (("propeller", "n_blades"), 5.0, "must be an integer"),
    (("propeller", "rotation"), "left", "rotation must be 'clockwise' or 'counterclockwise'"),
    (("airfoil", "CLa_per_rad"), -1.0, "lift slope CLa must be positive"),
    (("airfoil", "CD0"), -0.1, "CD0 must stay within"),
    (("hub", "mass_kg"), "heavy", "must be a number"),
    (("operating_point", "airspeed_m_s"), 0.0, "airspeed_m_s must lie in \\[1, 400\\] m/s, got 0"),
    (("blade", "mass_per_length_kg_m"), [1, 2], "must be a table"),
    (("blade", "n_sections"), 2, "n_sections must be an integer between 4 and 400"),
]


@pytest.mark.parametrize("path, value, message", BAD_FIELDS)
def test_bad_field_is_named(path, value, message):
    data = g5_dict()
    _set(data, path, value)
    with pytest.raises(InputError, match=message):
        Propeller.from_dict(data, "g5.toml")


def test_bad_toml_text(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text("[propeller\nname = 'x'\n")
    with pytest.raises(InputError, match="not valid TOML"):
        load_propeller(path)
    with pytest.raises(InputError, match="file not found"):
        load_propeller(tmp_path / "missing.toml")


def _leaves(d, prefix=()):
    for k, v in d.items():
        if isinstance(v, dict):
            yield from _leaves(v, prefix + (k,))
        else:
            yield prefix + (k,)


LEAVES = list(_leaves(g5_dict()))
VALUES = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**6, 10**6), st.text(max_size=5),
                   st.booleans(), st.lists(st.floats(-10, 10), max_size=3), st.just(_DELETE),
                   st.dictionaries(st.sampled_from(["root", "tip", "r_m", "values", "x"]), st.floats(-1, 2), max_size=3))


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.sampled_from(LEAVES), VALUES), min_size=1, max_size=4))
def test_loader_fuzz(mutations):
    """Any mutation of the G5 file either loads into a valid propeller or raises InputError with
    one line — never another exception."""
    data = copy.deepcopy(g5_dict())
    for path, value in mutations:
        try:
            _set(data, path, value)
        except (KeyError, TypeError):
            pass
    try:
        prop = Propeller.from_dict(data, "fuzz.toml")
    except InputError as exc:
        assert "\n" not in str(exc) and str(exc)
        return
    r = np.linspace(prop.blade.root_radius_m, prop.radius_m, 7)
    assert np.all(prop.blade.chord_m(r) > 0) and prop.n_blades >= 2


SETTING_KEYS = ["timestep_s", "lead_s", "pulse_width_s", "record_s", "rotation_amplitude_rad", "translation_amplitude_m",
                "linearity_factor", "f_max_hz", "df_hz", "fit_band_hz", "carrier_armature", "bogus"]
TRIM_KEYS = ["collective_min_deg", "collective_max_deg", "tolerance", "max_iterations", "bogus"]


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.dictionaries(st.sampled_from(SETTING_KEYS), VALUES, max_size=4),
       st.dictionaries(st.sampled_from(TRIM_KEYS), VALUES, max_size=3))
def test_settings_fuzz(tmp_path_factory, ident, trim):
    """Random [identification] and [trim] tables load or raise InputError, nothing else."""
    from tmflutter.inputs.settings import IdentificationSettings, TrimSettings
    from tmflutter.inputs.toml import TomlTable
    ident = {k: v for k, v in ident.items() if v is not _DELETE}
    trim = {k: v for k, v in trim.items() if v is not _DELETE}
    try:
        s = IdentificationSettings.from_dict(TomlTable(ident, "f.toml", ("identification",)),
                                             TrimSettings.from_dict(TomlTable(trim, "f.toml", ("trim",))))
    except InputError as exc:
        assert "\n" not in str(exc)
        return
    assert s.omega_rad_s[-1] / (2 * math.pi) == pytest.approx(s.f_max_hz, rel=0.01)


VARIANT_VALUES = st.one_of(st.sampled_from(["CLa", "CL0", "sweep", "GJ", "none", "xx"]),
                           st.sampled_from(["constant", "gradient", "scale", "sweep", "none", "?"]),
                           st.floats(allow_nan=True), st.lists(st.sampled_from(["rigid", "elastic", "soft"]), max_size=3),
                           st.integers(), st.text(max_size=4))


@settings(max_examples=200, deadline=None)
@given(st.dictionaries(st.text(max_size=6), st.dictionaries(st.sampled_from(["parameter", "kind", "value", "blades", "x"]),
                                                             VARIANT_VALUES, max_size=5), max_size=3))
def test_variants_fuzz(table):
    from tmflutter.inputs.variants import variants_from_dict
    try:
        variants = variants_from_dict(table, "v.toml")
    except InputError as exc:
        assert "\n" not in str(exc)
        return
    assert "nominal" in variants


@settings(max_examples=100, deadline=None)
@given(st.binary(max_size=200))
def test_loader_fuzz_bytes(tmp_path_factory, blob):
    path = tmp_path_factory.mktemp("fuzz") / "x.toml"
    path.write_bytes(blob)
    with pytest.raises(InputError):
        load_propeller(path)
