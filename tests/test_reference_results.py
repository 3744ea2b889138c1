"""No behaviour change from a change of the code's shape: the files of a G5 identification (rigid
and elastic blades, the full method that made them) equal those the code wrote before the package was
split into sub-packages (tests/reference/README.md) — to the last bit, or to 1e-12 where the order of
a summation may differ between machines; and the quick study's CSV (the README's main job, since
made by the fast method) agrees with the full method's reference within the fast method's
tolerances."""

import csv
from dataclasses import replace

import h5py
import numpy as np
import pytest

from tmflutter.derivatives import PITCH_DERIVATIVES
from tmflutter.identify import identify
from tmflutter.io.hdf5 import write_transfer_matrix

from support import REFERENCE, cases

# Rigid blades: H (and every array) to 1e-12 of its largest entry.  The reference was written by
# kernels compiled with fastmath (reassociated sums); without it H moved by 2.1e-13 of its largest
# entry, and the numbers the fit and the trim make from H by the same absolute amounts: the
# derivatives by 1.3e-13 (3e-12 of the smallest, Cy_θ and Cz_ψ, 0.038), so each derivative is held to
# 1e-12 of the largest of the file's derivatives (|Cz_θ| = 0.32); the trim's thrust and torque, zero
# at windmilling to 6e-12 N and N m, by 1.2e-12, so they are held to TRIM_ATOL absolute.
RTOL = 1e-12
TRIM_ATOL = 1e-10
# Elastic blades: a fresh process reproduces the reference to the bit (also with other heap states
# tried by hand), but an identification late in a long test session of a clean-clone CI run differed
# by 5e-12 of H's largest entry — the static equilibrium is a Newton solve converged to 1e-11 rad and
# the compiled kernels then summed with reassociation (fastmath, since dropped), so another path to
# the last bits was no surprise.  Compared to 1e-10 (rigid blades: within 1e-12 everywhere).
RTOL_ELASTIC = 1e-10
# Quantities near the rounding level move more than 1e-10 of their own size between process states:
# the self-checks (differences of nearly equal quantities: 7e-11 and 2.4e-12 measured), the trim's
# thrust and torque residues (0.004 N, 4e-5 N m at windmilling; 1.1e-11 N measured; the trim itself
# converges to ~1e-3 N m).  With elastic blades each number is compared to 1e-10 of the largest of
# its dataset or 1e-9 (SI units, or dimensionless) absolute, whichever is larger.
ELASTIC_ATOL = 1e-9
# The self-checks are differences of nearly equal quantities: the rigid file's isotropy error
# (7.96e-11 in the reference) is rounding itself, and it moves with any change of the order in which
# the kernels sum — 5.4e-16 on another machine's vector width, 6.5e-12 when the kernels stopped being
# compiled with fastmath (reassociation; docs/development.md#layout, model/kernels.py), which left H
# within 1e-12 of its largest entry.  Compared to 1e-10 absolute: still 1e-8 of the limit (1e-2) it
# is checked against, and two orders below the elastic files' 1e-9 for the same reason.
CHECKS_ATOL = 1e-10
# Provenance that differs between any two runs, by design.
VOLATILE_ATTRIBUTES = {"created_utc"}
# The reference files are schema version 1; version 2 (docs/operating-points.md) adds the trim kind and target,
# windmilling (NaN) here, and changes nothing else.
VERSION_2_ADDITIONS = {"@trim": "windmilling", "trim_target": None, "trim_target@unit": "none (NaN)"}


def _contents(path) -> dict:
    """Every dataset and attribute of an HDF5 file by its path in the file."""
    out = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            for key, value in obj.attrs.items():
                out[f"{name}@{key}"] = value
            if isinstance(obj, h5py.Dataset):
                out[name] = obj[()]
        for key, value in f.attrs.items():
            out[f"@{key}"] = value
        f.visititems(visit)
    return out


def _assert_same(value, reference, what, rtol=RTOL, atol=0.0):
    a, b = np.asarray(value), np.asarray(reference)
    if a.dtype.kind in "fc":
        assert a.shape == b.shape, what
        scale = max(float(np.max(np.abs(b))), 1e-300) if b.size else 1.0
        assert np.max(np.abs(a - b), initial=0.0) <= max(rtol * scale, atol), what
    else:
        assert np.array_equal(a, b), what


@pytest.mark.parametrize("blades", ["rigid", "elastic"])
def test_identification_file_equals_the_reference(blades, g5, tmp_path):
    prop, settings = g5
    full = replace(settings, method="full", isotropy_check=False)
    path = tmp_path / f"g5_{blades}.h5"
    write_transfer_matrix(path, identify(cases(prop, full, blades, "unsteady"), jobs=2 if blades == "elastic" else 1))
    new, old = _contents(path), _contents(REFERENCE / f"g5_{blades}_unsteady.h5")
    assert set(new) == set(old) | set(VERSION_2_ADDITIONS)
    assert new["@schema_version"] == 2 and old["@schema_version"] == 1
    assert new["@trim"] == "windmilling" and new["trim_target@unit"] == "none (NaN)"
    assert new["trim_target"].shape == (1,) and np.isnan(new["trim_target"][0])
    for key in old:
        if key.lstrip("@") in VOLATILE_ATTRIBUTES or key == "@schema_version":
            continue
        if blades == "rigid":
            atol = CHECKS_ATOL if key.startswith("checks/") else TRIM_ATOL if key in ("thrust_N", "torque_Nm") else 0.0
            if key.startswith("derivatives/"):
                atol = RTOL * max(float(np.max(np.abs(v))) for k, v in old.items() if k.startswith("derivatives/"))
            _assert_same(new[key], old[key], key, atol=atol)
        else:
            _assert_same(new[key], old[key], key, RTOL_ELASTIC, ELASTIC_ATOL)


def test_quick_study_csv_agrees_with_the_full_methods_reference(quick_study_dir):
    """The main job's CSV (fast method) against the reference the full method wrote: the same rows,
    whirl directions and flutter modes; ω_stab within 0.05 %, V_F within 0.1 m/s, every pitch
    derivative within 0.2 % of the largest of its group (the fast method's tolerances, docs/theory.md#fast-identification), their changes
    against the nominal within twice that, the trimmed collective to 1e-6°."""
    out, proc = quick_study_dir
    assert proc.returncode == 0, proc.stderr
    new = list(csv.DictReader((out / "sensitivity.csv").read_text().splitlines()))
    old = list(csv.DictReader((REFERENCE / "sensitivity_quick.csv").read_text().splitlines()))
    assert [(r["variant"], r["blades"]) for r in new] == [(r["variant"], r["blades"]) for r in old]
    groups = (PITCH_DERIVATIVES[:4], PITCH_DERIVATIVES[4:])
    for a, b in zip(new, old):
        key = (b["variant"], b["blades"])
        for text in ("critical_whirl", "flutter_mode", "status"):
            assert a[text] == b[text], (key, text)
        w = float(b["omega_stab_rad_s"])
        assert abs(float(a["omega_stab_rad_s"]) - w) <= 5e-4 * w, key
        assert abs(float(a["d_omega_stab"]) - float(b["d_omega_stab"])) <= 1e-3, key  # relative changes
        assert abs(float(a["V_F_m_s"]) - float(b["V_F_m_s"])) <= 0.1, key
        assert abs(float(a["dV_F_m_s"]) - float(b["dV_F_m_s"])) <= 0.2, key
        assert abs(float(a["collective_deg"]) - float(b["collective_deg"])) <= 1e-6, key
        for group in groups:
            big = max(abs(float(b[n])) for n in group)
            for n in group:
                assert abs(float(a[n]) - float(b[n])) <= 2e-3 * big, (key, n)
