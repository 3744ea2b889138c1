"""The simplified pylon model's inputs (docs/theory.md#the-simplified-pylon-model, ``aircraft/pylon.toml``): a rigid nacelle on
pitch and yaw springs about a pivot, and the grid of its stability map."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..io.files import read_toml
from ..io.shipped import locate
from ..limits import PIVOT_DISTANCE_M, PYLON_INERTIA_KG_M2, SUPPORT_FREQUENCY_HZ, check_range
from ..units import HZ_TO_RAD_S
from .toml import TomlTable, name_errors_by_file


@dataclass(frozen=True)
class MapSettings:
    """The stability map's grid: support frequencies f_min..f_max [Hz], n_points per axis."""

    f_min_hz: float = 0.5
    f_max_hz: float = 20.0
    n_points: int = 200

    def __post_init__(self):
        check_range(self.f_min_hz, "map f_min_hz", SUPPORT_FREQUENCY_HZ, "Hz")
        check_range(self.f_max_hz, "map f_max_hz", SUPPORT_FREQUENCY_HZ, "Hz")
        if not self.f_min_hz < self.f_max_hz:
            raise InputError("map f_min_hz and f_max_hz must satisfy 0 < f_min_hz < f_max_hz")
        if not (isinstance(self.n_points, int) and not isinstance(self.n_points, bool) and 10 <= self.n_points <= 2000):
            raise InputError("map n_points must be an integer from 10 to 2000")

    @property
    def frequencies_hz(self) -> np.ndarray:
        return np.linspace(self.f_min_hz, self.f_max_hz, self.n_points)


@dataclass(frozen=True)
class PylonModel:
    """Nacelle on pitch and yaw springs about a pivot (docs/theory.md#the-simplified-pylon-model).

    Parameters
    ----------
    pivot_distance_m : float
        Distance a of the pivot behind the rotor plane [m].
    pitch_inertia_kg_m2, yaw_inertia_kg_m2 : float
        Inertia of nacelle and propeller about the pivot [kg m²].
    damping_ratio : float
        Structural damping ratio of each support spring [-] (0: none).
    grid : MapSettings
    """

    pivot_distance_m: float = 1.0
    pitch_inertia_kg_m2: float = 200.0
    yaw_inertia_kg_m2: float = 200.0
    damping_ratio: float = 0.0
    grid: MapSettings = field(default_factory=MapSettings)

    def __post_init__(self):
        check_range(self.pivot_distance_m, "pylon pivot_distance_m", PIVOT_DISTANCE_M, "m")
        for name in ("pitch_inertia_kg_m2", "yaw_inertia_kg_m2"):
            check_range(getattr(self, name), f"pylon {name}", PYLON_INERTIA_KG_M2, "kg m^2")
        check_range(self.damping_ratio, "pylon damping_ratio", (0.0, 1.0))
        if self.damping_ratio >= 1.0:
            raise InputError(f"pylon damping_ratio must lie in [0, 1), got {self.damping_ratio}")

    @property
    def inertia(self) -> np.ndarray:
        return np.diag([self.pitch_inertia_kg_m2, self.yaw_inertia_kg_m2])

    def stiffness(self, f_pitch_hz, f_yaw_hz) -> np.ndarray:
        """Support stiffness matrices (..., 2, 2) [N m/rad] for uncoupled frequencies [Hz]."""
        kp = self.pitch_inertia_kg_m2 * (HZ_TO_RAD_S * np.asarray(f_pitch_hz, dtype=float)) ** 2
        ky = self.yaw_inertia_kg_m2 * (HZ_TO_RAD_S * np.asarray(f_yaw_hz, dtype=float)) ** 2
        K = np.zeros(np.broadcast_shapes(kp.shape, ky.shape) + (2, 2))
        K[..., 0, 0], K[..., 1, 1] = kp, ky
        return K

    def damping(self, K: np.ndarray) -> np.ndarray:
        C = np.zeros_like(K)
        C[..., 0, 0] = 2 * self.damping_ratio * np.sqrt(K[..., 0, 0] * self.pitch_inertia_kg_m2)
        C[..., 1, 1] = 2 * self.damping_ratio * np.sqrt(K[..., 1, 1] * self.yaw_inertia_kg_m2)
        return C

    @classmethod
    def from_toml(cls, path: str | Path | None = None) -> "PylonModel":
        """The pylon model of a TOML file, a shipped one by name, or (None) the shipped ``pylon``
        (docs/theory.md#the-simplified-pylon-model)."""
        path = locate(path, "pylon")
        data = read_toml(path)
        source = path.name
        with name_errors_by_file(source):
            top = TomlTable(data, source)
            t = top.table("pylon")
            d = cls()
            model = dict(pivot_distance_m=t.number("pivot_distance_m", d.pivot_distance_m),
                         pitch_inertia_kg_m2=t.number("pitch_inertia_kg_m2", d.pitch_inertia_kg_m2),
                         yaw_inertia_kg_m2=t.number("yaw_inertia_kg_m2", d.yaw_inertia_kg_m2),
                         damping_ratio=t.number("damping_ratio", d.damping_ratio))
            t.finish()
            grid = MapSettings()
            m = top.optional_table("map")
            if m is not None:
                grid = MapSettings(m.number("f_min_hz", grid.f_min_hz), m.number("f_max_hz", grid.f_max_hz),
                                   m.integer("n_points", grid.n_points))
                m.finish()
            top.finish()
            return cls(**model, grid=grid)
