"""A user's modal model to import (docs/exchange.md): which OUTPUT4 matrices hold the generalized mass,
stiffness, damping and aerodynamic forces, where the hub shapes are, the hubs' axes, the rotor and
the unit system — read from a small TOML file beside the matrices.

```toml
[model]
name = "my_aircraft"
units = "SI"                 # required: SI | mm-t-s | in-slinch-s, the unit system of every matrix and length

[matrices]                   # OUTPUT4 (ASCII or binary), paths relative to this file
file = "model.op4"
mass = "MHH"                 # n × n; non-unit generalized mass allowed
stiffness = "KHH"            # n × n
damping = "BHH"              # n × n, optional (else [modes] modal_damping_ratio)
aerodynamics = "QHHL"        # complex n × (n · n_k): Q_hh(k_i) side by side, per unit dynamic pressure

[aerodynamics]
mach = 0.3
reduced_frequencies = [0.0, 0.1, 0.3]   # k = ω c_ref / (2 V), the order of the QHHL blocks
reference_chord = 2.2                   # c_ref in the model's length unit

[shapes]                     # 6 rows (T1 T2 T3 R1 R2 R3, model axes) per grid, one column per mode
matrix = "PHIH"              # an OUTPUT4 matrix (file = … optional, default [matrices] file), or
# csv = "shapes.csv"         # a CSV: grid, component (1–6), then one column per mode
grids = [101, 102]           # the grids of the matrix rows, in order (with matrix)

[[hub]]                      # one to eight, each at its own grid
name = "hub_right"
grid = 101
axes = [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]  # rows: hub x, y, z in model axes

[rotor]
propeller = "g5"             # required: the spin of every hub's rotor (its mass and inertia are in the model)
rotation = "clockwise"       # optional, default the propeller's

[modes]
labels = ["rigid 1", …]      # optional
modal_damping_ratio = 0.01   # without a damping matrix
```

A Loads Kernel model file instead of OUTPUT4 (``units = "SI"``; no [matrices] and no [shapes]: the file holds
Mhh, Khh, Dhh, the unsteady AICs with their reduced frequencies and reference chord, and the mode
shapes PHIh_strc at its structural grid, where the hubs' grids are looked up):

```toml
[loads_kernel]
file = "model_job.hdf5"
mass = "M1"                  # the mass case (optional if the file holds one)
aero = "VC"                  # the aerodynamic case (optional if the file holds one)

[aerodynamics]
mach = 0.3
```
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..conventions import ROTATIONS
from ..errors import InputError, quoted
from ..io.files import read_toml
from ..units import UNIT_SYSTEMS
from .toml import TomlTable

MAX_MODES = 500
MAX_HUBS = 8


def _optional(t: TomlTable, key: str, kind: str):
    """``t.<kind>(key)`` if the field is there, else None (marked as read)."""
    if key not in t.data:
        t.used.add(key)
        return None
    return getattr(t, kind)(key)


@dataclass(frozen=True)
class HubSpec:
    """One hub: its name, its grid in the shapes and the direction cosines hub ← model (rows: the
    hub frame's x, y, z axes in model axes, orthonormal and right-handed)."""

    name: str
    grid: int
    axes: np.ndarray

    def __post_init__(self):
        if not (isinstance(self.name, str) and self.name.isprintable() and 0 < len(self.name) <= 64):
            raise InputError(f"hub name {quoted(str(self.name))} must be one line of text, 1–64 characters")
        C = np.asarray(self.axes, float)
        if C.shape != (3, 3) or not np.all(np.isfinite(C)):
            raise InputError(f"hub {self.name}: axes must be a 3 × 3 matrix of numbers")
        if np.max(np.abs(C @ C.T - np.eye(3))) > 1e-6 or np.linalg.det(C) < 0.0:
            raise InputError(f"hub {self.name}: axes must be orthonormal and right-handed (a rotation)")


@dataclass(frozen=True)
class ModalModelSpec:
    """What ``import-model`` reads, all paths resolved against the TOML file's folder.

    Parameters
    ----------
    name, units : str
    matrices_file : Path
    mass, stiffness, aerodynamics : str
        OUTPUT4 matrix names; ``damping`` one or None.
    mach, reference_chord : float
        Mach number [-]; reference chord in the model's length unit.
    reduced_frequencies : tuple of float
    shapes_file : Path
        OUTPUT4 file (``shapes_matrix`` names the matrix, ``grids`` its row grids) or CSV
        (``shapes_matrix`` None).
    hubs : tuple of HubSpec
    propeller : str
        The propeller whose spin the hubs carry; ``rotation`` overrides its sense (or None).
    labels : tuple of str or None
    modal_damping_ratio : float or None
    """

    name: str
    units: str
    matrices_file: Path
    mass: str
    stiffness: str
    damping: str | None
    aerodynamics: str
    mach: float
    reduced_frequencies: tuple
    reference_chord: float
    shapes_file: Path
    shapes_matrix: str | None
    grids: tuple
    hubs: tuple
    propeller: str
    rotation: str | None
    labels: tuple | None
    modal_damping_ratio: float | None
    source: str = "output4"
    lk_mass: str | None = None
    lk_aero: str | None = None

    @property
    def length_m(self) -> float:
        return UNIT_SYSTEMS[self.units][0]

    @property
    def mass_kg(self) -> float:
        return UNIT_SYSTEMS[self.units][1]

    @classmethod
    def from_toml(cls, path: str | Path) -> "ModalModelSpec":
        path = Path(path)
        source = path.name
        top = TomlTable(read_toml(path), source)
        folder = path.parent
        m = top.table("model")
        name = m.string("name")
        if not (name.isprintable() and 0 < len(name) <= 200):
            raise InputError(f"field 'name' in {m.where} must be one line of text")
        if "units" not in m.data:  # no default: a mm-t-s model read as SI would be off by 10³–10⁹
            raise InputError(f"{m.where} needs units = \"SI\", \"mm-t-s\" or \"in-slinch-s\": the unit system of "
                             "every matrix and length of the model (there is no default)")
        units = m.string("units")
        if units not in UNIT_SYSTEMS:
            raise InputError(f"unknown unit system {quoted(units)} in {m.where}; use {', '.join(UNIT_SYSTEMS)}")
        m.finish()
        lk = top.optional_table("loads_kernel")
        if lk is not None:
            if units != "SI":
                raise InputError(f"{source}: a Loads Kernel model is in SI units (units = \"SI\")")
            for table in ("matrices", "shapes"):
                if table in top.data:
                    raise InputError(f"{source}: [{table}] belongs to OUTPUT4 input; a Loads Kernel file holds them")
            file = folder / lk.string("file")
            lk_mass, lk_aero = _optional(lk, "mass", "string"), _optional(lk, "aero", "string")
            lk.finish()
            a = top.table("aerodynamics")
            mach = a.number("mach")
            if not 0.0 <= mach < 0.9:
                raise InputError(f"field 'mach' in {a.where} must lie in [0, 0.9), got {mach:g}")
            a.finish()
            hubs, propeller, rotation, labels, zeta = cls._common(top, source)
            if zeta is not None:
                raise InputError(f"{source}: a Loads Kernel model brings its damping (Dhh): drop modal_damping_ratio")
            top.finish()
            return cls(name, units, file, "", "", "Dhh", "", mach, (), math.nan, file, None, (), hubs, propeller,
                       rotation, labels, None, "loads-kernel", lk_mass, lk_aero)
        mt = top.table("matrices")
        file = folder / mt.string("file")
        mass, stiffness, aero = mt.string("mass"), mt.string("stiffness"), mt.string("aerodynamics")
        damping = _optional(mt, "damping", "string")
        mt.finish()
        a = top.table("aerodynamics")
        mach = a.number("mach")
        if not 0.0 <= mach < 0.9:
            raise InputError(f"field 'mach' in {a.where} must lie in [0, 0.9), got {mach:g}")
        k = a.numbers("reduced_frequencies")
        chord = a.number("reference_chord")
        if chord <= 0.0:
            raise InputError(f"field 'reference_chord' in {a.where} must be positive")
        a.finish()
        s = top.table("shapes")
        csv = _optional(s, "csv", "string")
        matrix = _optional(s, "matrix", "string")
        if (csv is None) == (matrix is None):
            raise InputError(f"{s.where} names either an OUTPUT4 'matrix' or a 'csv' file (one of them)")
        if matrix is not None:
            shapes_file = folder / (_optional(s, "file", "string") or mt.data["file"])
            grids = s.numbers("grids")
            if not grids or any(g != int(g) or g <= 0 for g in grids) or len(set(grids)) != len(grids):
                raise InputError(f"field 'grids' in {s.where} must list distinct positive grid numbers")
            grids = tuple(int(g) for g in grids)
        else:
            shapes_file, grids = folder / csv, ()
        s.finish()
        hubs, propeller, rotation, labels, zeta = cls._common(top, source)
        if damping is None and zeta is None:
            raise InputError(f"{source}: give a damping matrix ([matrices] damping) or [modes] modal_damping_ratio")
        if damping is not None and zeta is not None:
            raise InputError(f"{source}: give a damping matrix or a modal damping ratio, not both")
        top.finish()
        return cls(name, units, file, mass, stiffness, damping, aero, mach, tuple(k), chord, shapes_file, matrix,
                   grids, tuple(hubs), propeller, rotation, labels, zeta)


    @staticmethod
    def _common(top: TomlTable, source: str):
        """The [[hub]], [rotor] and [modes] tables, the same for both sources."""
        raw_hubs = top.raw("hub")
        if not isinstance(raw_hubs, list) or not raw_hubs or len(raw_hubs) > MAX_HUBS:
            raise InputError(f"{source} needs one to {MAX_HUBS} [[hub]] tables")
        hubs = []
        for i, raw in enumerate(raw_hubs):
            h = TomlTable(raw, source, (f"hub {i + 1}",))
            axes = h.raw("axes")
            if not (isinstance(axes, list) and len(axes) == 3 and all(isinstance(r, list) and len(r) == 3 for r in axes)
                    and all(isinstance(x, (int, float)) and not isinstance(x, bool) for r in axes for x in r)):
                raise InputError(f"field 'axes' in {h.where} must be three rows of three numbers")
            grid = h.integer("grid")
            hubs.append(HubSpec(h.string("name"), grid, np.array(axes, float)))
            h.finish()
        if len({h.name for h in hubs}) != len(hubs):
            raise InputError(f"{source}: two hubs share a name")
        for i, hub in enumerate(hubs):
            twin = next((other for other in hubs[:i] if other.grid == hub.grid), None)
            if twin is not None:
                raise InputError(f"{source}: hubs {twin.name} and {hub.name} are both at grid {hub.grid}: each hub is "
                                 "a grid of its own (its rotor's spin is added there)")
        r = top.table("rotor")
        if "propeller" not in r.data:  # no default: the spin σ I_x Ω of another rotor would pass unnoticed
            raise InputError(f"{r.where} needs propeller = \"g5\" (a shipped propeller's name, or the path of a "
                             "propeller TOML file): the rotor whose spin every hub carries (there is no default)")
        propeller = r.string("propeller")
        rotation = _optional(r, "rotation", "string")
        if rotation is not None and rotation not in ROTATIONS:
            raise InputError(f"field 'rotation' in {r.where} must be one of {', '.join(ROTATIONS)}")
        r.finish()
        md = top.optional_table("modes")
        labels, zeta = None, None
        if md is not None:
            raw_labels = md.raw("labels", None)
            if raw_labels is not None:
                if not isinstance(raw_labels, list) or not all(isinstance(x, str) and x.isprintable() for x in raw_labels):
                    raise InputError(f"field 'labels' in {md.where} must be a list of text")
                labels = tuple(raw_labels)
            zeta = _optional(md, "modal_damping_ratio", "number")
            if zeta is not None and not 0.0 <= zeta <= 0.3:
                raise InputError(f"field 'modal_damping_ratio' in {md.where} must lie in [0, 0.3]")
            md.finish()
        return tuple(hubs), propeller, rotation, labels, zeta


def read_shapes_csv(path: Path) -> tuple[dict, int]:
    """Hub-grid shapes from a CSV (grid, component 1–6, one value per mode): grid → (6, n) and n."""
    from ..io.files import read_text
    rows: dict[int, np.ndarray] = {}
    n = None
    for line_no, line in enumerate(read_text(path).splitlines(), 1):
        cells = [c.strip() for c in line.split(",")]
        if not line.strip() or cells[0].lower() == "grid":
            continue
        try:
            grid, comp = int(cells[0]), int(cells[1])
            values = np.array([float(c) for c in cells[2:]])
        except (ValueError, IndexError):
            raise InputError(f"{path.name} line {line_no}: expected grid, component and numbers") from None
        if not 1 <= comp <= 6 or values.size == 0 or not np.all(np.isfinite(values)):
            raise InputError(f"{path.name} line {line_no}: component must be 1–6 and values finite numbers")
        if n is None:
            n = values.size
        if values.size != n:
            raise InputError(f"{path.name} line {line_no}: {values.size} modes where the first line has {n}")
        block = rows.setdefault(grid, np.full((6, n), math.nan))
        if not math.isnan(block[comp - 1, 0]):
            raise InputError(f"{path.name} line {line_no}: grid {grid} component {comp} given twice")
        block[comp - 1] = values
    for grid, block in rows.items():
        if np.any(np.isnan(block)):
            raise InputError(f"{path.name}: grid {grid} lacks some of its six components")
    if n is None:
        raise InputError(f"{path.name}: no shapes in it")
    return rows, n
