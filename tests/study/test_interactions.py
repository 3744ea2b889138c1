"""The two-parameter maps and the Morris screening on the study machinery — combined variants
against their parts, Table 1's ranges, the quick runs (tests/study/conftest.py) against the quick
study's one-at-a-time variants and against a plain recomputation of the elementary effects, Sobol
indices of the fitted surface against closed forms, and bad input."""

import csv
import json
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from tmflutter.cli import main
from tmflutter.errors import InputError
from tmflutter.inputs.variants import CombinedVariant, Variant, parameter_range, parameter_variant
from tmflutter.study.kinds.morris import MorrisPlan, ScreeningTable
from tmflutter.study.screening import fit_surrogate, morris_design, sobol_indices


def test_a_combination_is_its_parts_applied_together(g5, variants):
    """CLα = 7.2483, sweep 0.1 m and GJ × 1.1 together: the blade each part makes, field by field."""
    prop, _ = g5
    combo = CombinedVariant("c", (parameter_variant("CLa", 7.2483), parameter_variant("sweep", 0.1),
                                  parameter_variant("GJ", 1.1)))
    assert combo.blades == ("elastic",)
    got = combo.apply(prop, "elastic")
    assert got.variant == "c"
    assert got.airfoil == variants["CLa_const_plus"].apply(prop, "elastic").airfoil
    assert (got.blade.sweep_m, got.blade.sweep_kind) == (0.1, "aerodynamic")
    assert got.blade.elastic == variants["GJ_plus"].apply(prop, "elastic").blade.elastic
    with pytest.raises(InputError, match="defined for elastic blades only"):
        combo.apply(prop, "rigid")
    with pytest.raises(InputError, match="two changes of the same blade field"):
        CombinedVariant("d", (parameter_variant("sweep", 0.1), Variant("g", "sweep", "geometric_sweep", 0.1,
                                                                         ("rigid", "elastic"))))


@pytest.mark.parametrize("name, expected", [
    ("CLa", (5.9305, 7.2483)), ("CLa_grad", (-0.6589, 0.6589)), ("CL0", (-0.5, 0.5)), ("CL0_grad", (-0.5, 0.5)),
    ("CMa", (-0.2, 0.2)), ("CMa_grad", (-0.2, 0.2)), ("CD0", (0.0, 0.015)), ("CD0_grad", (0.0, 0.015)),
    ("sweep", (0.0, 0.1)), ("EI_oop", (0.9, 1.1)), ("EI_ip", (0.9, 1.1)), ("GJ", (0.9, 1.1)),
])
def test_the_ranges_are_table_1s(g5, variants, name, expected):
    """docs/models.md#blade-parameter-variants: from the nominal G5 blade to the ± changes (CD0 and
    sweep one-sided)."""
    assert parameter_range(g5[0], variants, name) == pytest.approx(expected, abs=1e-12)


# ---- the quick runs -----------------------------------------------------------------------


def _rows(path):
    return list(csv.DictReader(path.read_text().splitlines()))


def test_the_map_runs_from_the_readme_command(quick_study_dir, screening_runs):
    """CMa × sweep on rigid blades, quick settings: the map's one-parameter points are the quick
    study's CMa_const_± and sweep_plus — taken from its cache with its nominal (20 identifications)
    and equal to its CSV's rows — and I = Δ − (the two one-parameter Δs) on every cell."""
    out, proc, _, _ = screening_runs
    assert proc.returncode == 0, proc.stderr
    assert "20 reused" in proc.stderr  # four configurations' five operating points
    for name in ("interactions.csv", "interactions.json", "interactions.png", "report.md"):
        assert (out / name).stat().st_size > 0
    csv_cells = {(float(r["a_value"]), float(r["b_value"])): r for r in _rows(out / "interactions.csv")}
    cells = {(c["a_value"], c["b_value"]): c for c in json.loads((out / "interactions.json").read_text())["pairs"][0]["cells"]}
    assert sorted(csv_cells) == sorted(cells)
    assert sorted(cells) == [(-0.2, 0.0), (-0.2, 0.1), (0.0, 0.0), (0.0, 0.1), (0.2, 0.0), (0.2, 0.1)]
    one_at_a_time = {r["variant"]: r for r in _rows(quick_study_dir[0] / "sensitivity.csv") if r["blades"] == "rigid"}
    for point, variant in (((0.2, 0.0), "CMa_const_plus"), ((-0.2, 0.0), "CMa_const_minus"), ((0.0, 0.1), "sweep_plus"),
                           ((0.0, 0.0), "nominal")):
        for column in ("omega_stab_rad_s", "V_F_m_s"):
            assert float(cells[point][column]) == pytest.approx(float(one_at_a_time[variant][column]), rel=1e-9), \
                (point, column)
    for r in cells.values():
        for q, unit in (("d_omega_stab", ""), ("dV_F", "_m_s")):
            total = r[f"{q}{unit}"]
            line_a = cells[(r["a_value"], 0.0)][f"{q}{unit}"]
            line_b = cells[(0.0, r["b_value"])][f"{q}{unit}"]
            assert r[f"{q}_interaction{unit}"] == pytest.approx(total - line_a - line_b, abs=1e-12)
            assert float(csv_cells[(r["a_value"], r["b_value"])][f"{q}_interaction{unit}"]) == \
                r[f"{q}_interaction{unit}"]  # (the CSV at full precision)
    # the corner is genuinely two changes: not one of the one-at-a-time points
    assert float(cells[(0.2, 0.1)]["omega_stab_rad_s"]) != pytest.approx(float(cells[(0.0, 0.1)]["omega_stab_rad_s"]),
                                                                          rel=1e-4)
    assert "### CMa × sweep" in (out / "report.md").read_text()


def test_the_morris_screening_runs_on_the_quick_settings(quick_study_dir, screening_runs):
    """A G5 screening on the quick settings (rigid blades, CMa and sweep, two trajectories), every
    run identified: μ*, μ, σ in morris.csv equal a plain recomputation from the runs in
    morris_runs.csv (steps on the unit cube of the ranges); and the effects of sweep and CMa have the
    sign of the quick study's one-at-a-time changes over the same ranges and lie within a factor 1.5
    of them (the Morris steps start from other blades than the nominal)."""
    _, _, out, proc = screening_runs
    assert proc.returncode == 0, proc.stderr
    data = json.loads((out / "morris.json").read_text())
    runs = data["runs"]
    assert len(_rows(out / "morris_runs.csv")) == len(runs)
    names = data["parameters"]
    assert names == ["CMa", "sweep"]
    per_path = len(names) + 1  # runs per trajectory
    assert len(runs) == 2 * per_path
    lo = np.array([data["bounds"][n][0] for n in names])
    width = np.array([data["bounds"][n][1] for n in names]) - lo
    effects = {(r["output"], r["parameter"]): r for r in _rows(out / "morris.csv")}
    for output in ("d_omega_stab_pct", "V_F_m_s"):
        ee = {n: [] for n in names}
        for t in range(2):
            path = runs[per_path * t: per_path * (t + 1)]
            for a, b in zip(path, path[1:]):
                x0 = (np.array([float(a[n]) for n in names]) - lo) / width
                x1 = (np.array([float(b[n]) for n in names]) - lo) / width
                moved = np.flatnonzero(np.abs(x1 - x0) > 1e-9)
                assert len(moved) == 1  # one parameter per step
                k = moved[0]
                ee[names[k]].append((float(b[output]) - float(a[output])) / (x1[k] - x0[k]))
        for n in names:
            e = np.array(ee[n])
            row = effects[(output, n)]
            assert float(row["mu_star"]) == pytest.approx(np.mean(np.abs(e)), rel=1e-9, abs=1e-12)
            assert float(row["mu"]) == pytest.approx(np.mean(e), rel=1e-9, abs=1e-12)
            assert float(row["sigma"]) == pytest.approx(np.std(e, ddof=1), rel=1e-6, abs=1e-12)
    one = {r["variant"]: r for r in _rows(quick_study_dir[0] / "sensitivity.csv") if r["blades"] == "rigid"}
    oat = {("d_omega_stab_pct", "sweep"): 100 * float(one["sweep_plus"]["d_omega_stab"]),
           ("V_F_m_s", "sweep"): float(one["sweep_plus"]["dV_F_m_s"]),
           ("d_omega_stab_pct", "CMa"): 100 * (float(one["CMa_const_plus"]["d_omega_stab"])
                                               - float(one["CMa_const_minus"]["d_omega_stab"])),
           ("V_F_m_s", "CMa"): float(one["CMa_const_plus"]["dV_F_m_s"]) - float(one["CMa_const_minus"]["dV_F_m_s"])}
    for key, change in oat.items():
        mu = float(effects[key]["mu"])
        assert mu * change > 0 and 1 / 1.5 < mu / change < 1.5, (key, mu, change)
    report = (out / "report.md").read_text()
    assert "### Δω_stab [%]" in report and "### V_F [m/s]" in report and "](morris.png)" in report


@pytest.mark.parametrize("argv, message", [
    (["--study", "morris", "--parameters", "CLa,Cla_grad"], "'Cla_grad' is not a blade parameter of Table 1 (did you "
                                                             "mean 'CLa_grad'?)"),
    (["--study", "interactions", "--pairs", "CLa:twist"], "'twist' is not a blade parameter of Table 1"),
    (["--study", "interactions", "--pairs", "CLa:sweep", "--range", "CLa=6.5,6.5"], "has no width"),
    (["--study", "morris", "--range", "sweep=0.1,0"], "has no width"),
    (["--study", "morris", "--range", "GJ=0,1.1"], "must stay above 0"),
    (["--study", "morris", "--blades", "rigid", "--trajectories", "300"], "more than the 2000"),
    (["--study", "morris", "--trajectories", "1"], "--trajectories must lie in 2 … 10000"),
    (["--study", "morris", "--levels", "3"], "even number of levels"),
    (["--study", "morris", "--blades", "rigid", "--parameters", "GJ"], "GJ is a stiffness of elastic blades"),
    (["--study", "interactions", "--pairs", "CLa:CLa"], "two different parameters"),
    (["--study", "interactions", "--pairs", "CLa"], "is not a pair NAME:NAME"),
    (["--study", "morris", "--range", "sweep"], "is not NAME=LOW,HIGH"),
    (["--study", "morris", "--parameters", "CLa", "--range", "sweep=0,0.1"], "not one of the screened parameters"),
    (["--study", "paper", "--pairs", "CLa:sweep"], "--pairs belongs to the interactions study"),
    (["--study", "quick", "--trajectories", "4"], "--trajectories belongs to the morris study"),
    (["--study", "interactions", "--seed", "0"], "--seed belongs to the morris study"),
    (["--study", "interactions", "--blades", "rigid", "--pairs", "CLa:sweep", "--range", "GJ=0.8,1.2"],
     "GJ is a stiffness of elastic blades"),
    (["--study", "interactions", "--pairs", "CLa:sweep,sweep:CLa"], "mapped twice"),
    (["--study", "morris", "--range", "sweep=-5,5"], "the blade with"),
])
def test_bad_screening_input_is_one_line(argv, message, tmp_path, capsys):
    """A name not in Table 1, a range without width, more runs than the limits: one line, exit 2,
    nothing written."""
    status = main(["sensitivity", *argv, "-o", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert status == 2 and message in err, err
    assert len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "o").exists()


def test_too_large_a_map_is_refused(g5, variants):
    """Five pairs of ten levels (and a nominal between them): more grid points than the limit."""
    from tmflutter.study.kinds.interactions import MAX_GRID_POINTS, interactions_study
    inputs = SimpleNamespace(propeller=g5[0], variants=variants)  # all a map reads of the study's inputs
    pairs = [("CLa", "sweep"), ("CL0", "CMa"), ("CLa_grad", "CD0"), ("CL0_grad", "CMa_grad"), ("CD0_grad", "CLa")]
    with pytest.raises(InputError, match=f"more than the {MAX_GRID_POINTS}"):
        interactions_study(inputs, pairs, n_levels=10, blades="rigid")


# ---- the surface and its Sobol indices, against closed forms ---------------------------------


def test_the_surface_fits_a_quadratic_exactly():
    """y = 1 + 2a − 3b + 4ab + 0.5a² + c (a, b, c on the unit cube of their ranges), a and b flagged:
    the forward selection finds the product and the square, and the surface is y everywhere, R² = 1;
    on a two-level grid the squares are the linear terms and never enter, the product does."""
    bounds = {"a": (0.0, 2.0), "b": (-1.0, 1.0), "c": (10.0, 11.0)}

    def f(u):
        a, b, c = u.T
        return 1 + 2 * a - 3 * b + 4 * a * b + 0.5 * a**2 + c
    X = morris_design(bounds, trajectories=12, seed=3)
    unit = (X - [0.0, -1.0, 10.0]) / [2.0, 2.0, 1.0]
    s = fit_surrogate(bounds, X, f(unit), flagged=("a", "b"))
    assert s.flagged == ("a", "b") and (0, 1) in s.terms and (0, 0) in s.terms
    probe = np.random.default_rng(0).random((50, 3))
    assert s(probe) == pytest.approx(f(probe), abs=1e-9)
    assert s.r2 == pytest.approx(1.0, abs=1e-12)
    corners = {n: (0.0, 1.0) for n in "abcde"}  # 32 corners: room for the product
    X2 = morris_design(corners, trajectories=12, levels=2, seed=3)
    s2 = fit_surrogate(corners, X2, X2[:, 0] * X2[:, 1], flagged=("a", "b"))
    assert (0, 1) in s2.terms and (0, 0) not in s2.terms and s2.r2 == pytest.approx(1.0, abs=1e-12)


def test_the_leave_one_out_r2_is_refitting_without_each_point():
    """On noisy data the leverage form of PRESS equals refitting the surface n times, each time
    without one distinct point (a point met by two trajectories counted once)."""
    bounds = {"a": (0.0, 1.0), "b": (0.0, 1.0), "c": (0.0, 1.0)}
    X = morris_design(bounds, trajectories=10, seed=4)
    rng = np.random.default_rng(1)
    y = X[:, 0] + X[:, 1] * X[:, 2] + 0.05 * rng.standard_normal(len(X))
    _, first = np.unique(X, axis=0, return_index=True)
    y = y[first][np.unique(X, axis=0, return_inverse=True)[1].ravel()]  # one output per distinct point
    s = fit_surrogate(bounds, X, y, flagged=("b", "c"))
    x, yu = X[np.sort(first)], y[np.sort(first)]
    assert len(x) < len(X)  # the design has crossings: the check covers them

    def columns(u):
        return np.column_stack([np.prod(u[:, list(t)], axis=1) if t else np.ones(len(u)) for t in s.terms])
    press = 0.0
    for i in range(len(x)):
        keep = np.arange(len(x)) != i
        coef, *_ = np.linalg.lstsq(columns(x[keep]), yu[keep], rcond=None)
        press += float((yu[i] - columns(x[i:i + 1]) @ coef)[0] ** 2)
    assert s.loo_r2 == pytest.approx(1.0 - press / np.sum((yu - yu.mean()) ** 2), rel=1e-9)
    assert len(s.terms) <= len(x) // 2  # a surface, not an interpolation of the runs
    assert (1, 2) in s.terms  # the product b·c the data carry


def test_sobol_indices_of_a_known_surface():
    """f = a + 2b + 3ab, a, b uniform on [0, 1]: with u = x − ½, f = const + 2.5 u_a + 3.5 u_b + 3 u_a u_b,
    so V = (2.5² + 3.5²)/12 + 3²/144; S1 = 75/231, 147/231; ST = 84/231, 156/231 (SALib's estimates
    with 2¹³ base samples are good to about 0.01)."""
    bounds = {"a": (0.0, 1.0), "b": (0.0, 1.0)}
    X = morris_design(bounds, trajectories=10, seed=0)
    y = X[:, 0] + 2 * X[:, 1] + 3 * X[:, 0] * X[:, 1]
    ind = sobol_indices(fit_surrogate(bounds, X, y, flagged=("a", "b")))
    assert ind.S1 == pytest.approx([75 / 231, 147 / 231], abs=0.02)
    assert ind.ST == pytest.approx([84 / 231, 156 / 231], abs=0.02)


def _made_up_table(plan, rows):
    """What a screening table reads of a study's sensitivity table: the plan and a row per run."""
    return SimpleNamespace(study=SimpleNamespace(plan=plan, name="morris", aero_model="unsteady"), failures={},
                           statistics={}, row=lambda name, blades: rows[name])


def test_the_screening_table_flags_interactions_and_splits_them():
    """A made-up study whose Δω_stab is 3 x_a + 2 x_b x_c [%] and V_F 150 + 5 x_a [m/s] (x on the unit
    cube of the ranges): b and c are flagged for Δω_stab only; with u = x − ½, 2 x_b x_c = u_b + u_c +
    2 u_b u_c + ½, so V = 9/12 + 1/12 + 1/12 + 4/144, S1 = (9/12, 1/12, 1/12)/V and ST − S1 of b and c
    is their shared 4/144 / V, a's zero; V_F's effects are exactly 5, 0, 0 per range."""
    bounds = {"a": (0.0, 1.0), "b": (0.0, 1.0), "c": (0.0, 1.0)}
    X = morris_design(bounds, trajectories=20, seed=2)
    names = [f"morris-{i:04d}" for i in range(len(X))]
    plan = MorrisPlan("rigid", tuple((n, *b) for n, b in bounds.items()), 20, 4, 2, tuple(map(tuple, X)), tuple(names))
    rows = {n: SimpleNamespace(d_omega_stab=(3 * x[0] + 2 * x[1] * x[2]) / 100,
                               result=SimpleNamespace(V_F_m_s=150 + 5 * x[0])) for n, x in zip(names, X)}

    t = ScreeningTable.from_sensitivity(_made_up_table(plan, rows))
    assert set(t.flagged["d_omega_stab_pct"]) == {"b", "c"} and t.flagged["V_F_m_s"] == ()
    assert "V_F_m_s" not in t.sobol
    # 2 x_b x_c = 2 (u_b + ½)(u_c + ½): linear parts 1·u_b, 1·u_c, product 2 u_b u_c
    V = 9 / 12 + 1 / 12 + 1 / 12 + 4 / 144
    ind = t.sobol["d_omega_stab_pct"]
    assert ind.S1 == pytest.approx([9 / 12 / V, 1 / 12 / V, 1 / 12 / V], abs=0.02)
    assert ind.ST - ind.S1 == pytest.approx([0.0, 4 / 144 / V, 4 / 144 / V], abs=0.02)
    assert t.effects["V_F_m_s"].mu_star == pytest.approx([5.0, 0.0, 0.0], abs=1e-9)


def test_the_studies_name_their_points_once(g5, variants):
    """A Morris design whose trajectories cross is one configuration per distinct point; a map's
    one-parameter points are the variants file's variants of that change (CLa_const_plus), its
    nominal the nominal, and its new points combinations named after their changes."""
    from tmflutter.study.kinds.interactions import interactions_study
    from tmflutter.study.kinds.morris import morris_study
    inputs = SimpleNamespace(propeller=g5[0], variants=variants)
    study = morris_study(inputs, ["CLa", "CMa"], trajectories=10, blades="rigid")
    distinct = {tuple(r) for r in study.plan.design}
    assert len(distinct) < len(study.plan.design)  # the design crosses itself
    assert len(set(study.plan.run_names)) == len(distinct)
    assert len(study.configurations) == len(set(study.plan.run_names) | {"nominal"})
    maps = interactions_study(inputs, [("CLa", "sweep")], n_levels=2, blades="rigid")
    names = {c.variant for c in maps.configurations}
    assert names == {"nominal", "CLa_const_plus", "CLa_const_minus", "sweep_plus", "CLa5.9305-sweep0.1",
                     "CLa7.2483-sweep0.1"}
    assert {v.name for v in maps.variants} == {"CLa5.9305-sweep0.1", "CLa7.2483-sweep0.1"}


def test_what_the_studies_cannot_vary_is_refused(g5, variants):
    """A variants file without a change of a parameter (its range must be given), a combination
    named like one of the file's variants but different, a blade swept as geometry (Table 1's sweep
    is the aerodynamic one)."""
    from tmflutter.study.definition import StudyInputs
    from tmflutter.study.kinds.interactions import interactions_study
    from tmflutter.study.run import prepare
    prop = g5[0]
    bare = SimpleNamespace(propeller=prop, variants={"nominal": variants["nominal"]})
    with pytest.raises(InputError, match="has no change of CMa: give its range"):
        interactions_study(bare, [("CMa", "sweep")], blades="rigid", ranges={"sweep": (0.0, 0.1)})
    assert interactions_study(bare, [("CMa", "sweep")], blades="rigid",
                              ranges={"sweep": (0.0, 0.1), "CMa": (-0.1, 0.1)}).plan.levels_of("CMa") == (-0.1, 0.0, 0.1)
    study = interactions_study(SimpleNamespace(propeller=prop, variants=variants), [("CLa", "sweep")], n_levels=2,
                               blades="rigid")
    clash = dict(variants, **{"CLa7.2483-sweep0.1": variants["CMa_const_plus"]})
    with pytest.raises(InputError, match="already defines CLa7.2483-sweep0.1"):
        prepare(study, replace(StudyInputs.from_files(), variants=clash))
    swept = replace(prop, blade=replace(prop.blade, sweep_m=0.05, sweep_kind="geometric"))
    with pytest.raises(InputError, match="swept as geometry"):
        interactions_study(SimpleNamespace(propeller=swept, variants=variants), [("CLa", "sweep")], blades="rigid")


def test_a_term_that_fits_one_run_alone_is_not_taken():
    """Two-level points where a = b = 1 occurs once, with an outlier there: the product a·b would fit
    that run alone (leverage 1, no leave-one-out prediction of it) and stays out of the surface."""
    import itertools
    bounds = {n: (0.0, 1.0) for n in "abcd"}
    X = np.array([p for p in itertools.product((0.0, 1.0), repeat=4) if not (p[0] == p[1] == 1.0)]
                 + [(1.0, 1.0, 0.0, 0.0)])
    y = X @ [1.0, 2.0, 3.0, 4.0] + 0.01 * np.sin(np.arange(len(X)))
    y[-1] += 5.0
    s = fit_surrogate(bounds, X, y, flagged=("a", "b"))
    assert (0, 1) not in s.terms


def test_too_few_runs_for_a_surface_leave_the_sobol_analysis_out():
    """Two trajectories of three parameters (at most eight points): a flagged interaction gets no
    surface with products — the table says so instead of failing after the runs."""
    bounds = {"a": (0.0, 1.0), "b": (0.0, 1.0), "c": (0.0, 1.0)}
    X = morris_design(bounds, trajectories=2, seed=5)
    names = [f"run{i}" for i in range(len(X))]
    plan = MorrisPlan("rigid", tuple((n, *b) for n, b in bounds.items()), 2, 4, 5, tuple(map(tuple, X)), tuple(names))
    rows = {n: SimpleNamespace(d_omega_stab=(x[0] + 4 * x[1] * x[2] - 2 * x[2]) / 100,
                               result=SimpleNamespace(V_F_m_s=150.0 + x[0])) for n, x in zip(names, X)}

    t = ScreeningTable.from_sensitivity(_made_up_table(plan, rows))
    assert t.flagged["d_omega_stab_pct"]
    assert "too few for a surface" in str(t.sobol["d_omega_stab_pct"])
    assert "not_computed" in t.to_dict()["effects"]["d_omega_stab_pct"]["sobol"]
