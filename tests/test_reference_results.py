"""No behaviour change from a change of the code's shape: the files of a G5 identification (rigid
and elastic blades) and the quick study's CSV equal those the code wrote before the package was
split into sub-packages (tests/reference/README.md) — to the last bit, or to 1e-12 where the order of
a summation may differ between machines."""

import h5py
import numpy as np
import pytest

from tmflutter.io.hdf5 import write_transfer_matrix

from support import REFERENCE, assert_same_csv

RTOL = 1e-12
# Elastic blades start from their static equilibrium, a Newton solve (LAPACK) converged to 1e-11 rad:
# its last bits follow the arrays' alignment in memory, i.e. the state of the process, so an elastic H
# is reproducible to ~1e-11 of its largest entry, not to the bit (measured 5e-12 in a clean-clone CI
# run against a fresh process's 0; rigid blades: bit-identical).
RTOL_ELASTIC = 1e-10
# The self-checks are differences of nearly equal quantities (the isotropy error a 1e-9 relative
# difference of two equal derivatives, the linearity error one of H at two amplitudes): with elastic
# blades they vary by up to 7e-11 and 2.4e-12 between process states (measured in clean-clone CI runs).
CHECK_ATOL = 1e-9
# The trimmed thrust and torque are the trim's residues (at windmilling 0.004 N and 4e-5 N m, the trim
# converges to 1e-6 of the torque per degree, ~1e-3 N m): they moved by 1.1e-11 N between process
# states.  Compared to 1e-9 (N, N m) absolute.
RESIDUE_ATOL = {"thrust_N": 1e-9, "torque_Nm": 1e-9}
# Provenance that differs between any two runs, by design.
VOLATILE_ATTRIBUTES = {"created_utc"}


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


@pytest.mark.parametrize("blades, fixture", [("rigid", "g5_unsteady"), ("elastic", "g5_elastic")])
def test_identification_file_equals_the_reference(blades, fixture, request, tmp_path):
    path = tmp_path / f"g5_{blades}.h5"
    write_transfer_matrix(path, request.getfixturevalue(fixture))
    new, old = _contents(path), _contents(REFERENCE / f"g5_{blades}_unsteady.h5")
    assert set(new) == set(old)
    for key in old:
        if key.lstrip("@") in VOLATILE_ATTRIBUTES:
            continue
        if blades == "rigid":
            _assert_same(new[key], old[key], key)
        else:
            atol = CHECK_ATOL if key.startswith("checks/") else RESIDUE_ATOL.get(key, 0.0)
            _assert_same(new[key], old[key], key, RTOL_ELASTIC, atol)


def test_quick_study_csv_equals_the_reference(quick_study_dir):
    out, proc = quick_study_dir
    assert proc.returncode == 0, proc.stderr
    assert_same_csv((out / "sensitivity.csv").read_text(), (REFERENCE / "sensitivity_quick.csv").read_text(),
                    rel=RTOL, abs_=1e-12)
