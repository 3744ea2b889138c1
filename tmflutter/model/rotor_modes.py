"""The rotor's natural modes in vacuum at one operating point, as ``tmflutter modes`` reports them:
the elastic blade's modes non-rotating and rotating, and a flapping hub's flap mode."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..inputs.case import Case, check_blade_model
from ..units import DEG_TO_RAD, rad_s_to_rpm, rpm_to_rad_s
from .blade_modes import blade_modes, campbell
from .flap import FlapModes, flap_modes
from .trim import trim_rotor


def collective_of(case: Case, collective_deg: float | None = None) -> float:
    """``collective_deg`` [deg] if given, else the trim of the case's operating point (the propeller
    file's: windmilling unless it says otherwise) [rad]."""
    if collective_deg is not None:
        return collective_deg * DEG_TO_RAD
    return trim_rotor(case).collective_rad


@dataclass(frozen=True)
class RotorModes:
    """The blade modes (non-rotating and at the rotor speed; empty for rigid blades) and the flap
    mode (None without a flapping hub) of a rotor at a collective."""

    case: Case
    collective_rad: float
    non_rotating: list
    rotating: list
    flap: FlapModes | None

    def to_dict(self) -> dict:
        out = {"rotor_speed_rpm": rad_s_to_rpm(self.case.operating_point.rotor_speed_rad_s),
               "non_rotating": [m.to_dict() for m in self.non_rotating],
               "rotating": [m.to_dict() for m in self.rotating]}
        if self.flap is not None:
            out["rotating"].append({"label": "flap", "frequency_hz": self.flap.frequency_hz})
            out["flap"] = self.flap.to_dict()
        return out

    def lines(self) -> list[str]:
        """The table of blade frequencies and the flap mode's line."""
        prop = self.case.propeller
        rpm = rad_s_to_rpm(self.case.operating_point.rotor_speed_rad_s)
        lines = []
        if self.non_rotating:
            lines.append(f"{prop.name}/{prop.variant}: blade modes in vacuum, collective "
                         f"{self.collective_rad / DEG_TO_RAD:.3f} deg")
            lines.append(f"{'mode':6s} {'0 rpm':>10s} {f'{rpm:.0f} rpm':>10s} {'damping':>9s}")
            by_label = {m.label: m for m in self.rotating}
            for m in self.non_rotating:
                r = by_label.get(m.label)
                lines.append(f"{m.label:6s} {m.frequency_hz:8.2f} Hz {r.frequency_hz if r else float('nan'):8.2f} Hz "
                             f"{100 * m.damping_ratio:8.2f} %")
        f = self.flap
        if f is not None:
            lines.append(f"{prop.name}/{prop.variant}: {f.hub} hub, rigid blades, in vacuum at {rpm:.0f} rpm: flap "
                         f"ν_β = {f.frequency_ratio:.4f} ({f.frequency_hz:.3f} Hz rotating), ζ_β = "
                         f"{100 * f.damping_ratio:.2f} %, coning {math.degrees(f.coning_rad):.3f} deg; fixed frame: "
                         f"regressing {f.fixed_frame_hz['regressing']:.3f} Hz, progressing "
                         f"{f.fixed_frame_hz['progressing']:.3f} Hz")
        return lines


def rotor_modes(case: Case, collective_rad: float, n_modes: int = 6) -> RotorModes:
    """The modes of the case's rotor in vacuum at ``collective_rad``: an elastic blade's, a flapping
    hub's, or both; a rotor with neither is refused (it has no modes of its own)."""
    prop, settings = case.propeller, case.settings
    elastic, flapping = prop.blade.elastic is not None, prop.hub.flapping
    if not (elastic or flapping):
        check_blade_model(prop, "elastic")  # the one line that says what is missing
    omega = case.operating_point.rotor_speed_rad_s
    still = blade_modes(prop, settings, 0.0, collective_rad, n_modes) if elastic else []
    turning = blade_modes(prop, settings, omega, collective_rad, n_modes) if elastic else []
    flap = flap_modes(prop, settings, omega, collective_rad) if flapping else None
    return RotorModes(case, collective_rad, still, turning, flap)


def campbell_of(modes: RotorModes, n_modes: int = 6, max_rpm: float | None = None, progress: bool = False):
    """The Campbell diagram of the rotor of ``modes``: 25 rotor speeds up to ``max_rpm`` (default 1.5
    times the operating rpm)."""
    case = modes.case
    omega = case.operating_point.rotor_speed_rad_s
    top = max(max_rpm or 1.5 * rad_s_to_rpm(omega), 1.0)
    speeds = rpm_to_rad_s(np.linspace(0.0, top, 25))
    return campbell(case.propeller, case.settings, speeds, modes.collective_rad,
                    n_modes if modes.non_rotating else 0, operating_rotor_speed_rad_s=omega, progress=progress,
                    flap=modes.flap is not None)
