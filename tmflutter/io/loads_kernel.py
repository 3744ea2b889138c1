"""Reading a Loads Kernel model file (DLR's Loads Kernel writes its model as HDF5: one group per
attribute of its model, sparse matrices as CSC groups with ``is_sparse``): the generalized matrices
of one mass case, the unsteady AICs of one aerodynamic case, the aerodynamic grid's normal, area and
rotation matrices, the reference chord and the structural grid's mode shapes."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np

from ..errors import FileFormatError, one_line
from .files import check_readable

MASS_FIELDS = ("Mhh", "Khh", "Dhh", "PHIjh", "PHIlh", "PHIh_strc")


def _array(node, where: str) -> np.ndarray:
    if isinstance(node, h5py.Group):
        if not node.attrs.get("is_sparse", False):
            raise FileFormatError(f"{where} is a group, not a matrix")
        try:
            from scipy.sparse import csc_matrix
            shape = tuple(int(x) for x in node.attrs["shape"])
            if len(shape) != 2 or shape[0] * shape[1] > 50_000_000:
                raise FileFormatError(f"{where} has an unusable shape {shape}")
            return csc_matrix((node["data"][()], node["indices"][()], node["indptr"][()]), shape).toarray()
        except (KeyError, ValueError, TypeError) as exc:
            raise FileFormatError(f"{where} is a damaged sparse matrix: {exc}") from None
    value = np.asarray(node[()])
    if value.dtype.kind not in "fic":
        raise FileFormatError(f"{where} is not a numeric array")
    if not np.all(np.isfinite(value)):
        raise FileFormatError(f"{where} holds values that are not finite numbers")
    return value


def _key(group, wanted: str | None, what: str, path) -> str:
    keys = sorted(group.keys())
    listed = one_line(", ".join(keys))  # (the file's own names: one line whatever they hold)
    if wanted is None:
        if len(keys) != 1:
            raise FileFormatError(f"{path.name} holds {len(keys)} {what} cases ({listed}): name one")
        return keys[0]
    if wanted not in keys:
        raise FileFormatError(f"{what} case {wanted!r} is not in {path.name} (it holds {listed})")
    return wanted


def read_loads_kernel_model(path: str | Path, mass: str | None = None, aero: str | None = None) -> dict:
    """The arrays of a Loads Kernel model file that a flutter analysis needs: ``Mhh``, ``Khh``,
    ``Dhh``, ``PHIjh``, ``PHIlh``, ``PHIh_strc`` (mass case ``mass``), ``Qjj_unsteady`` and
    ``k_red`` (aerodynamic case ``aero``), ``Nmat``, ``Amat``, ``Rmat``, ``c_ref``, the structural
    grid's ``ID`` and ``set``, and the case names ``mass_key``, ``aero_key``."""
    path = check_readable(path)
    try:
        f = h5py.File(path, "r")
    except OSError:
        raise FileFormatError(f"{path}: not an HDF5 file (a Loads Kernel model file is one)") from None
    out = {}
    with f:
        for group in ("mass", "aero", "aerogrid", "macgrid", "strcgrid"):
            if group not in f or not isinstance(f[group], h5py.Group):
                raise FileFormatError(f"{path.name} is no Loads Kernel model file: group /{group} is missing")
        out["mass_key"] = mkey = _key(f["mass"], mass, "mass", path)
        out["aero_key"] = akey = _key(f["aero"], aero, "aerodynamic", path)
        for name in MASS_FIELDS:
            node = f["mass"][mkey].get(name)
            if node is None:
                raise FileFormatError(f"/mass/{one_line(mkey)}/{name} is missing from {path.name}")
            out[name] = _array(node, f"/mass/{one_line(mkey)}/{name}")
        for name in ("Qjj_unsteady", "k_red"):
            node = f["aero"][akey].get(name)
            if node is None:
                raise FileFormatError(f"/aero/{one_line(akey)}/{name} is missing from {path.name} (unsteady AICs are "
                                      "needed)")
            out[name] = _array(node, f"/aero/{one_line(akey)}/{name}")
        for name in ("Nmat", "Amat", "Rmat"):
            node = f["aerogrid"].get(name)
            if node is None:
                raise FileFormatError(f"/aerogrid/{name} is missing from {path.name}")
            out[name] = _array(node, f"/aerogrid/{name}")
        c = f["macgrid"].get("c_ref")
        if c is None:
            raise FileFormatError(f"/macgrid/c_ref is missing from {path.name}")
        out["c_ref"] = float(np.asarray(_array(c, "/macgrid/c_ref")).ravel()[0])
        for name in ("ID", "set"):
            node = f["strcgrid"].get(name)
            if node is None:
                raise FileFormatError(f"/strcgrid/{name} is missing from {path.name}")
            out[name] = _array(node, f"/strcgrid/{name}")
    return out
