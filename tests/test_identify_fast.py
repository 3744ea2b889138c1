"""The fast identification against the full one it stands in for: H and the pylon vertex
on rigid, elastic, three-bladed and articulated rotors; its modal tail against a brute-force
transform; the cache keeping the two methods apart; the isotropy shortcut refused where it does not
hold."""

import math
from dataclasses import replace

import numpy as np
import pytest

from tmflutter.analysis.pylon import find_f_stab
from tmflutter.errors import InputError
from tmflutter.identify import identify, inputs_digest, modal_tail
from tmflutter.inputs.case import Case
from tmflutter.inputs.propeller import load_propeller
from tmflutter.inputs.pylon import PylonModel

PITCH_YAW = [1, 2, 4, 5]


@pytest.mark.parametrize("name, blades", [("g5", "rigid"), ("g5", "elastic"), ("x3", "rigid"),
                                          ("g5_articulated", "rigid")])
def test_fast_equals_full(name, blades):
    """On a few configurations: H within 0.5 % (here 1e-3) of the largest pitch–yaw
    entry on 0–20 Hz and ω_stab within 0.05 % of the full method's; the file says which method."""
    prop, settings = load_propeller(name)
    tms = {m: identify(Case(prop, prop.reference, blades, "unsteady", replace(settings, method=m)), jobs=2)
           for m in ("full", "fast")}
    full, fast = tms["full"], tms["fast"]
    band = full.omega_rad_s <= 2 * math.pi * 20.0 + 1e-9
    block = np.ix_(band, PITCH_YAW, PITCH_YAW)
    scale = np.max(np.abs(full.H[0][block]))
    assert np.max(np.abs(fast.H[0][block] - full.H[0][block])) <= 1e-3 * scale
    w_full = find_f_stab(full, PylonModel()).omega_stab_rad_s
    assert find_f_stab(fast, PylonModel()).omega_stab_rad_s == pytest.approx(w_full, rel=5e-4)
    assert fast.settings["method"] == "fast" and "fast_identification" in fast.settings
    assert "method" not in full.settings  # the default: files as before


def _tail_against_brute_force(poles, dt: float, n_long: int, n: int) -> tuple[float, float]:
    """A sum of decaying modes (pole, amplitude) on six channels, cut after ``n`` steps: the largest
    error of the cut transform plus the fitted tail, and of the cut transform alone, against the
    transform of the signal run ``n_long`` steps (brute force), relative to its largest entry."""
    t = np.arange(n_long) * dt
    y = sum(a * np.exp(p * t).real for p, a in poles)
    signal = np.column_stack([y, 0.5 * y, np.zeros_like(y), y, -y, 0.1 * y])
    omega = 2 * math.pi * np.arange(0.0, 20.25, 0.25)
    kernel = np.exp(-1j * np.outer(omega, t))
    exact = kernel @ signal
    cut = kernel[:, :n] @ signal[:n]
    scale = np.max(np.abs(exact))
    tail = modal_tail(signal[:n], dt, omega, 0.02)
    return np.max(np.abs(cut + tail - exact)) / scale, np.max(np.abs(cut - exact)) / scale


def test_the_modal_tail_is_the_rest_of_the_transform():
    """A sum of decaying oscillations and a real pole cut at 0.3 s: the cut transform plus the
    fitted tail equals the transform of the signal run 60 times longer (brute force) to 1e-9."""
    poles = [(-3.0 + 2j * math.pi * 4.0, 1.0), (-8.0 + 2j * math.pi * 11.0, 0.4), (-20.0 + 0j, 0.2)]
    with_tail, without = _tail_against_brute_force(poles, 1e-4, 180_000, 3000)
    assert with_tail <= 1e-9
    assert without > 1e-2  # the tail matters


def test_the_two_methods_never_share_a_cache_entry(tmp_path):
    """A study cache filled by the full method is not answered by the fast one and
    vice versa; each answers itself."""
    from tmflutter.study.definition import Configuration, Study, StudyInputs
    from tmflutter.study.run import run_study
    from support import AIRCRAFT_MODEL, G5, ROOT, VARIANTS
    inputs = StudyInputs.from_files(G5, VARIANTS, ROOT / "aircraft" / "pylon.toml", AIRCRAFT_MODEL)
    from tmflutter.study.outputs import write_outputs
    counts = []
    for method in ("full", "fast", "full", "fast"):
        study = Study("m", (Configuration("nominal", "rigid"),), airspeed_factors=(1.0,), aircraft=False,
                      settings_overrides={"rigid": {"record_s": 0.5, "df_hz": 0.5, "method": method}})
        table = run_study(study, inputs, tmp_path)
        st = table.statistics
        counts.append((st["identifications_computed"], st["identifications_reused"]))
    assert counts == [(1, 0), (1, 0), (0, 1), (0, 1)]
    write_outputs(table, tmp_path, {})  # the report names the method among the settings
    assert "method = fast" in (tmp_path / "report.md").read_text()
    prop, settings = load_propeller("g5")
    case = Case(prop, prop.reference, "rigid", "unsteady", settings)
    digests = {m: inputs_digest(replace(case, settings=replace(settings, method=m))) for m in ("full", "fast")}
    assert digests["full"] != digests["fast"]
    assert settings.method == "fast" and inputs_digest(case) == digests["fast"]  # the default
    # the isotropy check makes another file (its isotropy error measured), but not for the full method
    checked = replace(settings, isotropy_check=True)
    assert inputs_digest(replace(case, settings=checked)) not in digests.values()
    assert inputs_digest(replace(case, settings=replace(checked, method="full"))) == digests["full"]


def test_the_isotropy_shortcut_is_refused_where_it_does_not_hold(monkeypatch):
    """The shortcut's precondition is checked on every fast identification, and a
    rotor that is not isotropic (fewer than three blades: the loader refuses two-bladed rotors
    already, docs/hubs.md#hub-types, so a stand-in) is refused with the reason."""
    from types import SimpleNamespace
    import tmflutter.identify as ident
    with pytest.raises(InputError, match="2-bladed rotor does not have"):
        ident.check_fast(SimpleNamespace(n_blades=2))
    seen = []
    monkeypatch.setattr(ident, "check_fast", lambda prop: seen.append(prop.n_blades))
    prop, settings = load_propeller("g5")
    fast = replace(settings, method="fast", record_s=0.3, df_hz=0.5)
    ident.identify(Case(prop, prop.reference, "rigid", "quasi-steady", fast))
    ident.identify(Case(prop, prop.reference, "rigid", "quasi-steady", replace(fast, method="full")))
    assert seen == [5]


@pytest.mark.slow
def test_paper_configurations_fast_against_full(tmp_path):
    """On the paper study's hardest configurations (the elastic EI_oop + and GJ + rows
    moved most at shorter records), their nominal and one rigid pair, each run through the study by both methods
    from empty caches: ω_stab within 0.05 %, V_F within 0.1 m/s, every pitch derivative within
    0.2 % of the largest of its group, H within 0.5 % (of its largest entry per operating point)
    on 0–20 Hz.  The whole 38-row table is in docs/results.md."""
    from tmflutter.conventions import BLADE_MODELS
    from tmflutter.derivatives import PITCH_DERIVATIVES
    from tmflutter.io.hdf5 import read_transfer_matrix
    from tmflutter.study.definition import StudyInputs
    from tmflutter.study.kinds.sensitivity import paper_study
    from tmflutter.study.run import run_study
    inputs = StudyInputs.from_files("g5", pylon="pylon", aircraft="generic_turboprop")
    paper = paper_study(inputs.variants)
    wanted = {("nominal", "elastic"), ("EIoop_plus", "elastic"), ("GJ_plus", "elastic"), ("nominal", "rigid"),
              ("CMa_const_plus", "rigid")}
    chosen = tuple(c for c in paper.configurations if (c.variant, c.blades) in wanted)
    assert len(chosen) == len(wanted)
    tables = {}
    for method in ("full", "fast"):
        study = replace(paper, configurations=chosen, settings_overrides={b: {"method": method} for b in BLADE_MODELS})
        tables[method] = run_study(study, inputs, tmp_path / method, jobs=2)
    rows = {m: {(r.result.variant, r.result.blades): r.result for r in t.rows} for m, t in tables.items()}
    groups = (PITCH_DERIVATIVES[:4], PITCH_DERIVATIVES[4:])
    for key in wanted:
        full, fast = rows["full"][key], rows["fast"][key]
        assert fast.omega_stab_rad_s == pytest.approx(full.omega_stab_rad_s, rel=5e-4), key
        assert abs(fast.V_F_m_s - full.V_F_m_s) <= 0.1, key
        for group in groups:
            big = max(abs(full.derivatives[n]) for n in group)
            for n in group:
                assert abs(fast.derivatives[n] - full.derivatives[n]) <= 2e-3 * big, (key, n)
        name = f"{key[0]}-{key[1]}"
        H = {m: read_transfer_matrix(tmp_path / m / "transfer_matrices" / f"{name}.h5") for m in ("full", "fast")}
        band = H["full"].omega_rad_s <= 2 * math.pi * 20.0 + 1e-9
        for k in range(H["full"].n_operating_points):
            ref = H["full"].H[k][band]
            assert np.max(np.abs(H["fast"].H[k][band] - ref)) <= 5e-3 * np.max(np.abs(ref)), (key, k)
    assert np.isfinite(rows["fast"][("nominal", "elastic")].isotropy_error)  # the nominal's six-DOF check
    assert math.isnan(rows["fast"][("EIoop_plus", "elastic")].isotropy_error)


def test_a_mode_above_the_decimated_rate_is_not_aliased_into_the_tail():
    """A stiff flap hinge rings at ~700 Hz, above the Nyquist rate of the tail fit's decimated
    samples (window of 0.3 s at 2e-4 s, decimated fivefold: 500 Hz): the fit is checked against
    every sample and refitted at a finer rate, so the tail still equals the brute-force transform."""
    poles = [(-3.0 + 2j * math.pi * 4.0, 1.0), (-40.0 + 2j * math.pi * 712.0, 0.8), (-20.0 + 0j, 0.2)]
    assert _tail_against_brute_force(poles, 2e-4, 60_000, 1500)[0] <= 1e-9


def test_an_operating_point_whose_tail_does_not_fit_falls_back_to_the_full_method(monkeypatch):
    """Where a response tail does not fit decaying modes the operating point is identified by the
    full method: the same H as ``--method full`` to the bit, its isotropy measured, and the file
    says so."""
    import tmflutter.identify as ident
    import tmflutter.identify.assemble as assemble  # where a run's transform takes its tail
    prop, settings = load_propeller("g5")
    settings = replace(settings, record_s=0.5, df_hz=0.5)
    case = Case(prop, prop.reference, "rigid", "unsteady", settings)
    full = identify(replace(case, settings=replace(settings, method="full")))

    def no_fit(*args, **kwargs):
        raise ident.TailFitError("a stand-in for a tail that does not fit")

    monkeypatch.setattr(assemble, "modal_tail", no_fit)
    tm = identify(case)
    assert np.array_equal(tm.H, full.H) and np.array_equal(tm.linearity_error, full.linearity_error)
    assert tm.isotropy_error[0] == full.isotropy_error[0]
    assert "full method at V = 142 m/s (a stand-in" in tm.settings["fast_fallback"]
