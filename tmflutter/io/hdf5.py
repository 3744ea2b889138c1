"""HDF5 files of the project (SPEC §7): transfer matrices and aircraft models.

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
from ..errors import FileFormatError
from ..transfer_matrix import ISOTROPY_LIMIT, LINEARITY_LIMIT, LOAD_AXES, TransferMatrix
from .files import atomic_path
from .shipped import locate

TRANSFER_MATRIX_SCHEMA = "tmflutter.transfer_matrix"
TRANSFER_MATRIX_VERSION = 1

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


def read_aircraft_model(path: str | Path | None = None) -> AircraftModel:
    """Read an aircraft model file (a shipped one by name; None: the shipped generic turboprop);
    refuse another schema or version with one clear line."""
    path = locate(path, "aircraft model")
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

