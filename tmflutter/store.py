"""HDF5 files of the project (SPEC §7).  The only module that touches files it writes.

Files are written to a temporary name in the target directory and renamed into place, so a
reader never sees a half-written file and an interrupted write leaves nothing behind.  Readers
check ``schema`` and ``schema_version`` and refuse anything else with one clear line.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

import h5py
import numpy as np

from .derivatives import ALL_DERIVATIVES
from .errors import FileFormatError, InputError
from .identify import ISOTROPY_LIMIT, LINEARITY_LIMIT, LOAD_AXES, TransferMatrix

TRANSFER_MATRIX_SCHEMA = "tmflutter.transfer_matrix"
TRANSFER_MATRIX_VERSION = 1

_OP_FIELDS = {  # dataset: unit
    "airspeed_m_s": "m/s", "rotor_speed_rad_s": "rad/s", "density_kg_m3": "kg/m^3",
    "collective_rad": "rad", "thrust_N": "N", "torque_Nm": "N m",
}
_SCALAR_ATTRS = ("propeller", "variant", "blades", "aero_model", "radius_m", "n_blades", "polar_inertia_kg_m2",
                 "rotation", "rotor_mass_kg", "diametral_inertia_kg_m2", "software_version", "created_utc",
                 "inputs_sha256")


@contextmanager
def atomic_path(path: str | Path):
    """Yield a temporary path next to ``path``; on success rename it to ``path``, else remove it."""
    path = Path(path)
    check_writable(path)
    folder = path.parent if str(path.parent) else Path(".")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=folder)
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc.strerror or exc}") from None
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~umask)
        try:
            os.replace(tmp, path)
        except OSError as exc:
            raise InputError(f"cannot write {path}: {exc.strerror or exc}") from None
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def check_writable(path: str | Path) -> None:
    """Refuse, before any work, an output path that cannot be written."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not str(path) or not path.name or path.is_dir():
        raise InputError(f"cannot write {str(path)!r}: not a file name")
    if not folder.is_dir():
        raise InputError(f"cannot write {path}: directory {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise InputError(f"cannot write {path}: directory {folder} is not writable")


def write_text(path: str | Path, text: str) -> None:
    """Write a text file atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def write_transfer_matrix(path: str | Path, tm: TransferMatrix) -> None:
    """Write a transfer-matrix file atomically."""
    d = tm.derivatives()
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as f:
            f.attrs["schema"] = TRANSFER_MATRIX_SCHEMA
            f.attrs["schema_version"] = TRANSFER_MATRIX_VERSION
            for name in _SCALAR_ATTRS:
                f.attrs[name] = getattr(tm, name)
            f.attrs["settings_json"] = json.dumps(tm.settings, sort_keys=True)
            f.attrs["load_order"] = ",".join(tm.load_names)
            f.attrs["load_axes"] = LOAD_AXES
            f.attrs["dof_order"] = ",".join(tm.dof_names)
            for name, unit in _OP_FIELDS.items():
                ds = f.create_dataset(name, data=np.asarray(getattr(tm, name), dtype=float))
                ds.attrs["unit"] = unit
            ds = f.create_dataset("omega_rad_s", data=tm.omega_rad_s)
            ds.attrs["unit"] = "rad/s"
            for name in ("H", "H_inertial"):
                ds = f.create_dataset(name, data=getattr(tm, name), compression="gzip", shuffle=True)
                ds.attrs["unit"] = "N/m, N/rad, N m/m, N m/rad by [load, dof]"
                ds.attrs["axes"] = "operating point, frequency, load [Fx Fy Fz Mx My Mz], dof [x y z phi theta psi]"
            g = f.create_group("derivatives")
            g.attrs["band_hz"] = d.band_hz
            g.attrs["normalization"] = "Rodden-Rose: q S, q S D; rates by R/V"
            for name in ALL_DERIVATIVES:
                g.create_dataset(name, data=np.asarray(d.values[name], dtype=float))
            c = f.create_group("checks")
            c.create_dataset("linearity_error", data=tm.linearity_error)
            c.create_dataset("isotropy_error", data=tm.isotropy_error)
            c.attrs["linearity_limit"] = LINEARITY_LIMIT
            c.attrs["isotropy_limit"] = ISOTROPY_LIMIT


def _open(path: str | Path, schema: str, version: int) -> h5py.File:
    path = Path(path)
    if not path.exists():
        raise FileFormatError(f"file not found: {path}")
    try:
        f = h5py.File(path, "r")
    except OSError:
        raise FileFormatError(f"{path} is not an HDF5 file (or it is corrupt)") from None
    found = f.attrs.get("schema")
    if isinstance(found, bytes):
        found = found.decode()
    if found != schema:
        f.close()
        raise FileFormatError(f"{path} is not a {schema} file (schema: {found!r})")
    found_version = f.attrs.get("schema_version")
    if found_version != version:
        f.close()
        raise FileFormatError(f"{path} has {schema} version {found_version}, this tmflutter reads version {version}")
    return f


def read_transfer_matrix(path: str | Path) -> TransferMatrix:
    """Read a transfer-matrix file; refuse another schema or version with one clear line."""
    f = _open(path, TRANSFER_MATRIX_SCHEMA, TRANSFER_MATRIX_VERSION)
    try:
        with f:
            attrs = {}
            for name in _SCALAR_ATTRS:
                value = f.attrs[name]
                attrs[name] = value.decode() if isinstance(value, bytes) else value.item() if hasattr(value, "item") else value
            arrays = {name: f[name][()] for name in _OP_FIELDS}
            H, H_in, omega = f["H"][()], f["H_inertial"][()], f["omega_rad_s"][()]
            lin, iso = f["checks/linearity_error"][()], f["checks/isotropy_error"][()]
            settings = json.loads(f.attrs["settings_json"])
    except (KeyError, OSError, ValueError) as exc:
        raise FileFormatError(f"{path} is damaged or incomplete: {exc}") from None
    n_op, n_f = len(arrays["airspeed_m_s"]), len(omega)
    if H.shape != (n_op, n_f, 6, 6) or H_in.shape != H.shape:
        raise FileFormatError(f"{path} is damaged: H has shape {H.shape}, expected {(n_op, n_f, 6, 6)}")
    if not (np.all(np.isfinite(H)) and np.all(np.isfinite(omega))):
        raise FileFormatError(f"{path} is damaged: H holds non-finite values")
    return TransferMatrix(**attrs, **arrays, omega_rad_s=omega, H=H, H_inertial=H_in, linearity_error=lin,
                          isotropy_error=iso, settings=settings)


AIRCRAFT_SCHEMA = "tmflutter.aircraft_model"
AIRCRAFT_VERSION = 1


def write_aircraft_model(path: str | Path, model) -> None:
    """Write an aircraft model (SPEC §6.2) atomically."""
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as f:
            f.attrs["schema"] = AIRCRAFT_SCHEMA
            f.attrs["schema_version"] = AIRCRAFT_VERSION
            f.attrs["name"] = model.name
            f.attrs["reference_chord_m"] = model.reference_chord_m
            f.attrs["mach"] = model.mach
            f.attrs["axes"] = "model: x aft, y right, z up; hub shapes in the hub frame: x forward, y right, z down"
            f.attrs["parameters_toml"] = model.parameters
            f.create_dataset("frequency_hz", data=model.frequency_hz).attrs["unit"] = "Hz"
            f.create_dataset("labels", data=np.array(model.labels, dtype=h5py.string_dtype()))
            f.create_dataset("rigid", data=np.asarray(model.rigid, dtype=bool))
            f.create_dataset("damping_ratio", data=model.damping_ratio)
            f.create_dataset("M_gen", data=np.eye(model.n_modes)).attrs["note"] = "mass-normalized modes"
            f.create_dataset("K_gen", data=np.diag(np.where(model.rigid, 0.0, model.omega_rad_s**2)))
            f.create_dataset("k_red", data=model.k_red).attrs["definition"] = "omega c_ref / (2 V)"
            ds = f.create_dataset("Q_gen", data=model.Q_gen, compression="gzip", shuffle=True)
            ds.attrs["definition"] = "generalized aerodynamic force per unit q_inf and unit modal coordinate"
            f.create_dataset("hub_names", data=np.array(model.hub_names, dtype=h5py.string_dtype()))
            f.create_dataset("hub_shapes", data=model.hub_shapes).attrs["axes"] = "hub, 6 (x y z phi theta psi), mode"
            f.create_dataset("G_gen", data=model.gyroscopic).attrs["definition"] = "rotor gyroscopic damping"
            f.attrs["rotor_angular_momentum_kg_m2_s"] = model.rotor_angular_momentum


def read_aircraft_model(path: str | Path):
    """Read an aircraft model file; refuse another schema or version with one clear line."""
    from .aircraft import AircraftModel
    f = _open(path, AIRCRAFT_SCHEMA, AIRCRAFT_VERSION)
    try:
        with f:
            def text(v):
                return v.decode() if isinstance(v, bytes) else str(v)
            return AircraftModel(
                name=text(f.attrs["name"]), frequency_hz=f["frequency_hz"][()],
                labels=tuple(text(x) for x in f["labels"][()]), rigid=f["rigid"][()],
                damping_ratio=f["damping_ratio"][()], k_red=f["k_red"][()], Q_gen=f["Q_gen"][()],
                reference_chord_m=float(f.attrs["reference_chord_m"]), mach=float(f.attrs["mach"]),
                hub_names=tuple(text(x) for x in f["hub_names"][()]), hub_shapes=f["hub_shapes"][()],
                gyroscopic=f["G_gen"][()], rotor_angular_momentum=float(f.attrs["rotor_angular_momentum_kg_m2_s"]),
                parameters=text(f.attrs["parameters_toml"]))
    except (KeyError, OSError, ValueError) as exc:
        raise FileFormatError(f"{path} is damaged or incomplete: {exc}") from None


# --------------------------------------------------------------------------------------------
# The sensitivity study's cache and reports

def ensure_directory(path: str | Path) -> Path:
    """Create ``path`` (and parents) if needed; refuse a path that is a file or not writable."""
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise InputError(f"cannot use {path} as a directory: a file is in the way") from None
    except OSError as exc:
        raise InputError(f"cannot create directory {path}: {exc.strerror or exc}") from None
    if not os.access(path, os.W_OK):
        raise InputError(f"directory {path} is not writable")
    return path


def remove_partial_files(folder: str | Path) -> int:
    """Remove the temporary files of writes that a killed process left in ``folder``; returns how
    many (a finished write has renamed its file, so these were never complete)."""
    n = 0
    for tmp in Path(folder).glob(".*.part"):
        try:
            tmp.unlink()
            n += 1
        except FileNotFoundError:
            pass
    return n


def write_json(path: str | Path, data) -> None:
    """Write a JSON file atomically."""
    write_text(path, json.dumps(data, indent=1, sort_keys=True) + "\n")


def read_cached_transfer_matrix(path: str | Path, key: str) -> TransferMatrix | None:
    """A cached identification if ``path`` holds a readable one made from the inputs ``key``;
    None otherwise (missing, damaged or stale entries are recomputed and overwritten)."""
    if not Path(path).exists():
        return None
    try:
        tm = read_transfer_matrix(path)
    except FileFormatError:
        return None
    return tm if tm.inputs_sha256 == key else None


def read_cached_result(path: str | Path, key: str) -> dict | None:
    """A cached evaluation (the JSON written by the study) for the inputs ``key``, or None."""
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or data.get("key") != key or not isinstance(data.get("result"), dict):
        return None
    return data["result"]


def file_sha256(path: str | Path) -> str:
    """SHA-256 of a file's bytes (the identity of a model file in cache keys)."""
    h = hashlib.sha256()
    try:
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror or exc}") from None
    return h.hexdigest()


@contextmanager
def directory_lock(folder: str | Path):
    """Hold an exclusive lock on ``folder`` (a ``.tmflutter.lock`` file in it) for one study at a
    time; refuse at once if another process holds it."""
    try:
        import fcntl
    except ImportError:  # no advisory locks on this platform: go without
        yield
        return
    path = Path(folder) / ".tmflutter.lock"
    try:
        handle = open(path, "a")
    except OSError as exc:
        raise InputError(f"cannot lock {folder}: {exc.strerror or exc}") from None
    try:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise InputError(f"another tmflutter study is running in {folder}: wait for it or use another "
                             "directory") from None
        yield
    finally:
        handle.close()
