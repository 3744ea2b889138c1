"""HDF5 files of the project (docs/files.md#transfer-matrix-files): transfer matrices and aircraft models.

Written atomically (``files.atomic_path``); readers check ``schema`` and ``schema_version`` and
refuse anything else with one clear line.
"""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np

from ..aircraft_model import AircraftModel
from ..derivatives import ALL_DERIVATIVES
from ..errors import FileFormatError, InputError
from ..transfer_matrix import ISOTROPY_LIMIT, LINEARITY_LIMIT, LOAD_AXES, TransferMatrix
from .files import atomic_path
from .shipped import locate

TRANSFER_MATRIX_SCHEMA = "tmflutter.transfer_matrix"
# Version 2 (docs/operating-points.md) adds the trim kind (attribute ``trim``) and its target per operating point
# (``trim_target``); version-1 files are read as windmilling.
TRANSFER_MATRIX_VERSION = 2
TRANSFER_MATRIX_VERSIONS = (1, 2)
# what a version-1 file cannot hold
_V1_AERO_MODELS = ("quasi-steady", "unsteady")
_TRIM_TARGET_UNITS = {"windmilling": "none (NaN)", "collective": "rad", "thrust": "N", "power": "W"}

_OP_FIELDS = {  # dataset: unit
    "airspeed_m_s": "m/s", "rotor_speed_rad_s": "rad/s", "density_kg_m3": "kg/m^3",
    "collective_rad": "rad", "thrust_N": "N", "torque_Nm": "N m",
}
_SCALAR_ATTRS = ("propeller", "variant", "blades", "aero_model", "radius_m", "n_blades", "polar_inertia_kg_m2",
                 "rotation", "rotor_mass_kg", "diametral_inertia_kg_m2", "software_version", "created_utc",
                 "inputs_sha256")


def write_transfer_matrix(path: str | Path, tm: TransferMatrix) -> None:
    """Write a transfer-matrix file atomically."""
    d = tm.derivatives()
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as f:
            f.attrs["schema"] = TRANSFER_MATRIX_SCHEMA
            f.attrs["schema_version"] = TRANSFER_MATRIX_VERSION
            for name in _SCALAR_ATTRS:
                f.attrs[name] = getattr(tm, name)
            f.attrs["trim"] = tm.trim
            ds = f.create_dataset("trim_target", data=np.asarray(tm.trim_target, dtype=float))
            ds.attrs["unit"] = _TRIM_TARGET_UNITS[tm.trim]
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


def _text(value):
    """An HDF5 string attribute as str (h5py gives str or bytes); anything else as it is, for the
    data type's own check to name."""
    if isinstance(value, (bytes, np.bytes_)):
        try:
            return value.decode()
        except UnicodeDecodeError:
            return value
    return str(value) if isinstance(value, np.str_) else value


def _scalar(value):
    """A scalar HDF5 attribute as a Python value; an array stays an array (and is refused)."""
    value = _text(value)
    if isinstance(value, np.ndarray):
        return value.item() if value.shape == () else value
    return value.item() if isinstance(value, np.generic) else value


# The largest dataset a reader takes (a transfer matrix of 100 operating points on 20 001 base
# frequencies is 7.2e7 entries); a damaged shape is refused before memory is asked for it.
MAX_DATASET_ELEMENTS = 10**8


def _open(path: str | Path, schema: str, version: int | tuple[int, ...]) -> h5py.File:
    if not str(path):
        raise FileFormatError("no file name given")
    path = Path(path)
    if not path.exists():
        raise FileFormatError(f"file not found: {path}")
    if not path.is_file():
        raise FileFormatError(f"{path} is not a file")
    try:
        f = h5py.File(path, "r")
    except Exception:  # h5py raises OSError, and others for some damaged files
        raise FileFormatError(f"{path} is not an HDF5 file (or it is corrupt)") from None
    try:
        found = _scalar(f.attrs.get("schema"))
        if found != schema:
            raise FileFormatError(f"{path} is not a {schema} file (schema: {_short(found)})")
        found_version = _scalar(f.attrs.get("schema_version"))
        if isinstance(found_version, (bool, np.bool_)) or not isinstance(found_version, (int, np.integer)):
            raise FileFormatError(f"{path}: schema_version must be one integer, got {_short(found_version)}")
        versions = version if isinstance(version, tuple) else (version,)
        if found_version not in versions:
            shown = " and ".join(str(v) for v in versions)
            raise FileFormatError(f"{path} has {schema} version {found_version}, this tmflutter reads version{'s' if len(versions) > 1 else ''} {shown}")
    except FileFormatError:
        f.close()
        raise
    except Exception as exc:
        f.close()
        raise FileFormatError(f"{path} is damaged: {_one_line(exc)}") from None
    return f


def _short(value) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _one_line(exc: BaseException) -> str:
    return " ".join(f"{type(exc).__name__}: {exc}".split())[:300]


def _dataset(f: h5py.File, name: str):
    """The value of dataset ``name`` (a group or a missing one is an error)."""
    obj = f.get(name)
    if not isinstance(obj, h5py.Dataset):
        raise FileFormatError(f"{name} is {'missing' if obj is None else 'not a dataset'}")
    if obj.size is not None and obj.size > MAX_DATASET_ELEMENTS:
        raise FileFormatError(f"{name} claims {obj.size} entries (at most {MAX_DATASET_ELEMENTS:g})")
    return obj[()]


def _read_checked(path, reader, what: str):
    """``reader()`` with every failure — a damaged or incomplete file, a field its data type
    refuses — as one ``FileFormatError`` line naming the file."""
    try:
        return reader()
    except FileFormatError as exc:
        raise FileFormatError(f"{path} is damaged or incomplete: {exc}") from None
    except InputError as exc:
        raise FileFormatError(f"{path}: {exc}") from None
    except Exception as exc:
        raise FileFormatError(f"{path} is damaged or incomplete ({what}): {_one_line(exc)}") from None


def read_transfer_matrix(path: str | Path) -> TransferMatrix:
    """Read a transfer-matrix file; refuse another schema or version, a damaged file or a field
    that ``TransferMatrix`` refuses, with one clear line."""
    f = _open(path, TRANSFER_MATRIX_SCHEMA, TRANSFER_MATRIX_VERSIONS)

    def read():
        with f:
            version = int(_scalar(f.attrs["schema_version"]))
            attrs = {}
            for name in _SCALAR_ATTRS:
                if name not in f.attrs:
                    raise FileFormatError(f"attribute {name} is missing")
                attrs[name] = _scalar(f.attrs[name])
            arrays = {name: _dataset(f, name) for name in _OP_FIELDS}
            text = _text(_scalar(f.attrs.get("settings_json")))
            if not isinstance(text, str):
                raise FileFormatError("attribute settings_json is missing or not text")
            try:
                settings = json.loads(text)
            except ValueError:
                raise FileFormatError("attribute settings_json is not JSON") from None
            if version == 1:
                if attrs["aero_model"] not in _V1_AERO_MODELS:
                    raise FileFormatError(f"a version-1 file cannot hold aero_model {attrs['aero_model']!r} (it needs "
                                          "version 2)")
                for name in ("trim", "trim_target"):
                    if name in f.attrs or name in f:
                        raise FileFormatError(f"{name} is a version-2 field, but the file says version 1")
                trim, target = "windmilling", None
            else:
                if "trim" not in f.attrs:
                    raise FileFormatError("attribute trim is missing")
                trim, target = _scalar(f.attrs["trim"]), _dataset(f, "trim_target")
            return TransferMatrix(**attrs, **arrays, trim=trim, trim_target=target,
                                  omega_rad_s=_dataset(f, "omega_rad_s"), H=_dataset(f, "H"),
                                  H_inertial=_dataset(f, "H_inertial"),
                                  linearity_error=_dataset(f, "checks/linearity_error"),
                                  isotropy_error=_dataset(f, "checks/isotropy_error"), settings=settings)
    return _read_checked(path, read, "transfer matrix")


AIRCRAFT_SCHEMA = "tmflutter.aircraft_model"
AIRCRAFT_VERSION = 1


def write_aircraft_model(path: str | Path, model) -> None:
    """Write an aircraft model (docs/models.md#the-generic-twin-turboprop) atomically."""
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
            if model.damping_matrix is not None:
                f.create_dataset("D_gen", data=model.damping_matrix).attrs["definition"] = \
                    "structural damping of the mass-normalized modes [1/s]"


def read_aircraft_model(path: str | Path | None = None) -> AircraftModel:
    """Read an aircraft model file (a shipped one by name; None: the shipped generic turboprop);
    refuse another schema or version, a damaged file or a field that ``AircraftModel`` refuses,
    with one clear line."""
    path = locate(path, "aircraft model")
    f = _open(path, AIRCRAFT_SCHEMA, AIRCRAFT_VERSION)

    def strings(name):
        values = _dataset(f, name)
        if not isinstance(values, np.ndarray) or values.ndim != 1:
            raise FileFormatError(f"{name} must be a list of text")
        return tuple(_text(x) for x in values)

    def attribute(name):
        if name not in f.attrs:
            raise FileFormatError(f"attribute {name} is missing")
        return _scalar(f.attrs[name])

    def read():
        with f:
            return AircraftModel(
                name=attribute("name"), frequency_hz=_dataset(f, "frequency_hz"), labels=strings("labels"),
                rigid=_dataset(f, "rigid"), damping_ratio=_dataset(f, "damping_ratio"), k_red=_dataset(f, "k_red"),
                Q_gen=_dataset(f, "Q_gen"), reference_chord_m=attribute("reference_chord_m"), mach=attribute("mach"),
                hub_names=strings("hub_names"), hub_shapes=_dataset(f, "hub_shapes"), gyroscopic=_dataset(f, "G_gen"),
                rotor_angular_momentum=attribute("rotor_angular_momentum_kg_m2_s"),
                parameters=attribute("parameters_toml"),
                damping_matrix=_dataset(f, "D_gen") if "D_gen" in f else None)
    return _read_checked(path, read, "aircraft model")
