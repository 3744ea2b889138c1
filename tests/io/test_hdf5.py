"""Transfer-matrix files: every docs/files.md#transfer-matrix-files field readable with plain h5py, refusal of foreign files."""

import h5py
import numpy as np
import pytest

from tmflutter.derivatives import ALL_DERIVATIVES
from tmflutter.errors import FileFormatError
from tmflutter.io.hdf5 import read_transfer_matrix, write_transfer_matrix


@pytest.fixture(scope="module")
def written(g5_quasi_steady, tmp_path_factory):
    path = tmp_path_factory.mktemp("store") / "H.h5"
    write_transfer_matrix(path, g5_quasi_steady)
    return path


def test_every_spec_field_with_plain_h5py(written, g5_quasi_steady):
    tm = g5_quasi_steady
    with h5py.File(written, "r") as f:
        assert f.attrs["schema"] == "tmflutter.transfer_matrix"
        assert f.attrs["schema_version"] == 2
        assert f.attrs["trim"] == "windmilling" and np.isnan(f["trim_target"][0])
        for name in ("propeller", "variant", "blades", "aero_model", "rotation", "software_version", "created_utc",
                     "inputs_sha256"):
            assert isinstance(f.attrs[name], str) and f.attrs[name]
        assert (f.attrs["propeller"], f.attrs["variant"], f.attrs["blades"], f.attrs["aero_model"]) == \
            ("g5", "nominal", "rigid", "quasi-steady")
        assert f.attrs["radius_m"] == 1.5 and f.attrs["n_blades"] == 5
        assert f.attrs["polar_inertia_kg_m2"] == pytest.approx(tm.polar_inertia_kg_m2)
        assert len(f.attrs["inputs_sha256"]) == 64
        for name in ("airspeed_m_s", "rotor_speed_rad_s", "density_kg_m3", "collective_rad", "thrust_N", "torque_Nm"):
            assert f[name].shape == (1,)
            assert "unit" in f[name].attrs
        n_freq = f["omega_rad_s"].shape[0]
        assert f["omega_rad_s"][-1] / (2 * np.pi) >= 40.0
        assert np.max(np.diff(f["omega_rad_s"][()])) / (2 * np.pi) <= 0.5 + 1e-12
        for name in ("H", "H_inertial"):
            assert f[name].shape == (1, n_freq, 6, 6)
            assert f[name].dtype == np.complex128
        for name in ALL_DERIVATIVES:
            assert f[f"derivatives/{name}"].shape == (1,)
        assert f["derivatives/Cz_theta"][0] == pytest.approx(tm.derivatives()["Cz_theta"][0])


def test_round_trip(written, g5_quasi_steady):
    back = read_transfer_matrix(written)
    np.testing.assert_array_equal(back.H, g5_quasi_steady.H)
    np.testing.assert_array_equal(back.H_inertial, g5_quasi_steady.H_inertial)
    assert back.settings == g5_quasi_steady.settings
    assert back.inputs_sha256 == g5_quasi_steady.inputs_sha256
    assert back.derivatives()["Cn_q"][0] == g5_quasi_steady.derivatives()["Cn_q"][0]


def _copy_with(tmp_path, written, **attrs):
    path = tmp_path / "other.h5"
    path.write_bytes(written.read_bytes())
    with h5py.File(path, "a") as f:
        for k, v in attrs.items():
            f.attrs[k] = v
    return path


@pytest.mark.parametrize("attrs, message", [
    ({"schema": "something.else"}, "is not a tmflutter.transfer_matrix file"),
    ({"schema_version": 3}, "version 3"),
])
def test_foreign_schema_or_version_refused(tmp_path, written, attrs, message):
    with pytest.raises(FileFormatError, match=message) as info:
        read_transfer_matrix(_copy_with(tmp_path, written, **attrs))
    assert "\n" not in str(info.value)


def test_corrupt_and_incomplete_files_refused(tmp_path, written):
    truncated = tmp_path / "truncated.h5"
    truncated.write_bytes(written.read_bytes()[:2000])
    with pytest.raises(FileFormatError):
        read_transfer_matrix(truncated)
    incomplete = _copy_with(tmp_path, written)
    with h5py.File(incomplete, "a") as f:
        del f["H"]
    with pytest.raises(FileFormatError, match="damaged"):
        read_transfer_matrix(incomplete)


def test_failed_write_leaves_nothing(tmp_path, g5_quasi_steady, monkeypatch):
    import tmflutter.io.hdf5 as store
    path = tmp_path / "H.h5"

    def broken(*args, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr(store.h5py.File, "create_group", broken)
    with pytest.raises(RuntimeError):
        write_transfer_matrix(path, g5_quasi_steady)
    assert list(tmp_path.iterdir()) == []


def _as_version_1(tmp_path, written, aero_model=None, keep=()):
    """A copy of ``written`` as a version-1 file would have it (no trim fields)."""
    path = tmp_path / "v1.h5"
    path.write_bytes(written.read_bytes())
    with h5py.File(path, "a") as f:
        f.attrs["schema_version"] = 1
        if "trim" not in keep:
            del f.attrs["trim"]
        if "trim_target" not in keep:
            del f["trim_target"]
        if aero_model:
            f.attrs["aero_model"] = aero_model
    return path


def test_version_1_files_read_as_windmilling(tmp_path, written, g5_quasi_steady):
    back = read_transfer_matrix(_as_version_1(tmp_path, written))
    assert back.trim == "windmilling" and np.all(np.isnan(back.trim_target))
    np.testing.assert_array_equal(back.H, g5_quasi_steady.H)


@pytest.mark.parametrize("aero_model, keep, message", [
    ("unsteady-inflow", (), "a version-1 file cannot hold aero_model 'unsteady-inflow'"),
    (None, ("trim",), "trim is a version-2 field"),
])
def test_version_1_file_with_a_version_2_field_refused(tmp_path, written, aero_model, keep, message):
    with pytest.raises(FileFormatError, match=message) as info:
        read_transfer_matrix(_as_version_1(tmp_path, written, aero_model, keep))
    assert "\n" not in str(info.value)
