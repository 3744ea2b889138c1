"""An aircraft model written as a user's modal model (docs/exchange.md): OUTPUT4 matrices and the import
TOML that names them — what ``tmflutter import-model`` reads back, and what a user's own Nastran run
would provide (MHH, KHH, BHH, QHHL, hub shapes), in SI, mm-t-s or in-slinch-s units."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..aircraft_model import HUB_FROM_MODEL, AircraftModel
from ..errors import InputError
from ..units import UNIT_SYSTEMS
from .files import atomic_path, check_plain_name
from .output4 import output4_bytes

FIRST_GRID = 1001
q = json.dumps  # a TOML basic string


def _toml_list(values) -> str:
    return "[" + ", ".join(repr(float(v)) for v in values) + "]"


def kept_modes(model: AircraftModel, n_modes: int | None) -> int:
    """How many modes an export keeps: all (``n_modes`` None) or the first ``n_modes``, which must
    reach the first elastic mode (a model of rigid-body modes alone is no aircraft model)."""
    n = model.n_modes if n_modes is None else n_modes
    first = int(np.argmax(~np.asarray(model.rigid))) + 1  # the first elastic mode (a model has one)
    if not first <= n <= model.n_modes:
        why = (f"keeps only rigid-body modes (the first elastic mode of {model.name} is mode {first})" if n < first
               else f"is more than the {model.n_modes} modes of {model.name}")
        raise InputError(f"--modes {n} {why}: give {first} to {model.n_modes}")
    return n


def modal_model_matrices(model: AircraftModel, units: str = "SI", n_modes: int | None = None) -> dict:
    """MHH, KHH, BHH, QHHL and PHIH of the model's first ``n_modes`` modes in ``units``: unit
    generalized mass, K = ω² (rigid-body modes included), the structural damping, Q_hh(k_i) side by side, and six rows per hub
    grid in model axes (x aft, y right, z up)."""
    if units not in UNIT_SYSTEMS:
        raise InputError(f"unknown unit system {units!r}; use {', '.join(UNIT_SYSTEMS)}")
    n = kept_modes(model, n_modes)
    L, mass = UNIT_SYSTEMS[units]
    scale = mass * L**2
    omega = model.omega_rad_s[:n]  # the rigid-body modes' few mHz too: the file is the model
    Q = model.Q_gen[:, :n, :n] / L**3
    phi = []
    C = HUB_FROM_MODEL  # its own inverse
    for shape in model.hub_shapes[:, :, :n]:
        rows = C @ shape
        rows[:3] /= L
        phi.append(rows)
    return {"MHH": np.eye(n) / scale, "KHH": np.diag(omega**2) / scale,
            "BHH": model.structural_damping[:n, :n] / scale,
            "QHHL": np.concatenate(list(Q), axis=1), "PHIH": np.vstack(phi)}


def export_modal_model(model: AircraftModel, folder: str | Path, name: str, binary: bool = False, units: str = "SI",
                       n_modes: int | None = None, propeller: str = "g5", inputs=()) -> list[Path]:
    """``folder/name.op4`` and ``folder/name.toml``: the model as ``import-model`` reads it.  ``name``
    is a plain file name (``files.check_plain_name``: the files stay in ``folder``); the two files
    are written together or not at all, and neither may be one of ``inputs``."""
    check_plain_name(name, "--name")
    matrices = modal_model_matrices(model, units, n_modes)
    n = matrices["MHH"].shape[0]
    folder = Path(folder)
    op4, toml = folder / f"{name}.op4", folder / f"{name}.toml"
    L = UNIT_SYSTEMS[units][0]
    grids = [FIRST_GRID + i for i in range(len(model.hub_names))]
    axes = HUB_FROM_MODEL[:3, :3]
    rotation = "counterclockwise" if model.rotor_angular_momentum > 0 else "clockwise"
    lines = [f"# {model.name} as a modal model: OUTPUT4 matrices in {op4.name}, {units} units",
             "[model]", f"name = {q(model.name)}", f"units = {q(units)}", "",
             "[matrices]", f"file = {q(op4.name)}", 'mass = "MHH"', 'stiffness = "KHH"', 'damping = "BHH"',
             'aerodynamics = "QHHL"', "",
             "[aerodynamics]", f"mach = {model.mach!r}", f"reduced_frequencies = {_toml_list(model.k_red)}",
             f"reference_chord = {model.reference_chord_m / L!r}", "",
             "[shapes]", 'matrix = "PHIH"', f"grids = {grids}", ""]
    for hub, grid in zip(model.hub_names, grids):
        rows = ", ".join(_toml_list(r) for r in axes)
        lines += ["[[hub]]", f"name = {q(hub)}", f"grid = {grid}", f"axes = [{rows}]", ""]
    lines += ["[rotor]", f"propeller = {q(propeller)}", f"rotation = {q(rotation)}", "",
              "[modes]", "labels = [" + ", ".join(q(x) for x in model.labels[:n]) + "]", ""]
    data = output4_bytes(matrices, binary)
    with atomic_path(op4, inputs) as op4_part, atomic_path(toml, inputs) as toml_part:  # both paths checked first
        op4_part.write_bytes(data)
        toml_part.write_text("\n".join(lines))
    return [op4, toml]
