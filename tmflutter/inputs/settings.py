"""Settings of the identification and its trim, and the model choices they apply to."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace

import numpy as np

from ..errors import InputError
from ..limits import COLLECTIVE_RAD, DURATION_S, LINEARITY_FACTOR, PULSE_AMPLITUDE, TIMESTEP_S, check_range
from ..units import DEG_TO_RAD
from .toml import TomlTable, check_finite, check_positive



@dataclass(frozen=True)
class TrimSettings:
    """Windmilling trim: collective window [rad], torque tolerance relative to the torque that
    one degree of collective makes, and the iteration limit."""

    collective_min_rad: float = -10.0 * DEG_TO_RAD
    collective_max_rad: float = 80.0 * DEG_TO_RAD
    tolerance: float = 1e-6
    max_iterations: int = 30

    def __post_init__(self):
        for name in ("collective_min_rad", "collective_max_rad"):
            value = getattr(self, name)
            check_finite(value, f"trim {name[:-4]}_deg")
            if not COLLECTIVE_RAD[0] <= value <= COLLECTIVE_RAD[1]:
                raise InputError(f"trim {name[:-4]}_deg must lie in [-90, 90] deg, got {value / DEG_TO_RAD:g}")
        if self.collective_max_rad <= self.collective_min_rad:
            raise InputError("trim collective_max_deg must exceed collective_min_deg")
        check_range(self.tolerance, "trim tolerance", (0.0, 0.1), low_open=True)
        if not (isinstance(self.max_iterations, int) and not isinstance(self.max_iterations, bool)
                and 1 <= self.max_iterations <= 1000):
            raise InputError(f"trim max_iterations must be an integer from 1 to 1000, got {self.max_iterations!r}")

    @classmethod
    def from_dict(cls, t: TomlTable | None) -> "TrimSettings":
        if t is None:
            return cls()
        d = cls()
        out = cls(
            collective_min_rad=t.number("collective_min_deg", d.collective_min_rad / DEG_TO_RAD) * DEG_TO_RAD,
            collective_max_rad=t.number("collective_max_deg", d.collective_max_rad / DEG_TO_RAD) * DEG_TO_RAD,
            tolerance=t.number("tolerance", d.tolerance),
            max_iterations=t.integer("max_iterations", d.max_iterations),
        )
        t.finish()
        return out


IDENTIFICATION_METHODS = ("full", "fast")
NOT_NUMBERS = ("trim", "method", "isotropy_check")


@dataclass(frozen=True)
class IdentificationSettings:
    """Settings of the pulse identification.

    Parameters
    ----------
    timestep_s : float
        Simulation time step [s].
    lead_s : float
        Time from the start of a run to the start of the pulse [s].
    pulse_width_s : float
        Width of the 5th-order polynomial pulse [s].
    record_s : float
        Recorded time after the start of the pulse [s]; the response must have decayed by then.
    rotation_amplitude_rad, translation_amplitude_m : float
        Peak of the pulse for the rotational [rad] and translational [m] hub DOFs.
    linearity_factor : float
        The second pulse amplitude, as a multiple of the first, for the linearity check [-].
    f_max_hz, df_hz : float
        Base frequencies 0, df, ..., f_max at which H is stored [Hz].
    fit_band_hz : float
        Upper end of the band 0..fit_band_hz of the derivative fit [Hz].
    carrier_armature : float
        Armature of the prescribed hub joints and the spin joint [kg or kg m²].
    elastic_timestep_s : float
        Time step with elastic blades [s] (their stiff hinge chain needs a shorter one).
    method : {"full", "fast"}
        ``full``: six pulsed DOFs at two amplitudes over ``record_s`` (the reference method);
        ``fast``: the x, y, φ and θ pulses (z and ψ from the rotor's isotropy), the linearity check
        on y and θ only, records of at most ``identify.plan.FAST_RECORD_S`` (per blade model) with the response's tail carried
        to infinity by its fitted decaying modes (the default).
    isotropy_check : bool
        The fast method: pulse z and ψ as well and measure the isotropy error from them (H keeps the
        columns made by the isotropy; the studies check their nominal this way).  The fast method
        without it records the isotropy error as not measured (NaN); the full one always measures it.
    """

    timestep_s: float = 2e-4
    lead_s: float = 0.05
    pulse_width_s: float = 0.008
    record_s: float = 1.0
    rotation_amplitude_rad: float = 1e-4
    translation_amplitude_m: float = 1e-4
    linearity_factor: float = 2.0
    f_max_hz: float = 50.0
    df_hz: float = 0.25
    fit_band_hz: float = 20.0
    carrier_armature: float = 1e8
    elastic_timestep_s: float = 1e-4
    trim: TrimSettings = field(default_factory=TrimSettings)
    method: str = "fast"
    isotropy_check: bool = False

    def __post_init__(self):
        if self.method not in IDENTIFICATION_METHODS:
            raise InputError(f"identification method must be one of {', '.join(IDENTIFICATION_METHODS)}, "
                             f"got {self.method!r}")
        if not isinstance(self.isotropy_check, bool):
            raise InputError(f"identification isotropy_check must be true or false, got {self.isotropy_check!r}")
        for f in fields(self):
            if f.name not in NOT_NUMBERS:
                check_positive(getattr(self, f.name), f"identification {f.name}")
        for name in ("timestep_s", "elastic_timestep_s"):
            check_range(getattr(self, name), f"identification {name}", TIMESTEP_S, "s")
        for name in ("lead_s", "pulse_width_s", "record_s"):
            check_range(getattr(self, name), f"identification {name}", DURATION_S, "s")
        check_range(self.rotation_amplitude_rad, "identification rotation_amplitude_rad", PULSE_AMPLITUDE, "rad")
        check_range(self.translation_amplitude_m, "identification translation_amplitude_m", PULSE_AMPLITUDE, "m")
        check_range(self.linearity_factor, "identification linearity_factor", LINEARITY_FACTOR, low_open=True)
        coarse = max(self.timestep_s, self.elastic_timestep_s)
        if self.pulse_width_s < 10 * coarse:
            raise InputError("identification pulse_width_s must span at least 10 time steps")
        if self.f_max_hz >= 0.25 / coarse:
            raise InputError("identification f_max_hz must stay below a quarter of the sampling rate")
        if self.df_hz > 0.5:
            raise InputError("identification df_hz must be at most 0.5 Hz")
        if self.fit_band_hz > self.f_max_hz:
            raise InputError("identification fit_band_hz must not exceed f_max_hz")
        if self.fit_band_hz < 2.0 * self.df_hz:
            raise InputError("identification fit_band_hz must hold at least three base frequencies (2 df_hz)")
        if self.rotation_amplitude_rad * self.linearity_factor > 0.05:
            raise InputError("identification rotation_amplitude_rad times linearity_factor must stay below 0.05 rad "
                             "(small perturbation)")
        if self.record_s < 1.0 / self.f_max_hz:
            raise InputError("identification record_s is shorter than one period of f_max_hz")
        if (self.lead_s + self.record_s) / min(self.timestep_s, self.elastic_timestep_s) > 2e6:
            raise InputError("identification runs would exceed 2 million steps: raise timestep_s or shorten record_s")
        if self.f_max_hz / self.df_hz > 20000:
            raise InputError("identification f_max_hz / df_hz exceeds 20000 base frequencies")
        if abs(self.linearity_factor - 1.0) < 0.5:
            raise InputError("identification linearity_factor must differ from 1 by at least 0.5 "
                             "(else the linearity check checks nothing)")
        if not 1e6 <= self.carrier_armature <= 1e12:
            raise InputError("identification carrier_armature must lie in [1e6, 1e12]: smaller values let the "
                             "rotor's inertia bend the prescribed motion (H wrong by ~m/armature)")

    def timestep_for(self, blades: str) -> float:
        """Time step [s] of the blade model ``blades``."""
        return self.elastic_timestep_s if blades == "elastic" else self.timestep_s

    @property
    def omega_rad_s(self) -> np.ndarray:
        """Base frequencies [rad/s]."""
        n = int(round(self.f_max_hz / self.df_hz))
        return 2.0 * math.pi * self.df_hz * np.arange(n + 1)

    @classmethod
    def from_dict(cls, t: TomlTable | None, trim: TrimSettings | None = None) -> "IdentificationSettings":
        d = cls()
        if t is None:
            return replace(d, trim=trim or TrimSettings())
        kwargs = {f.name: t.number(f.name, getattr(d, f.name)) for f in fields(cls) if f.name not in NOT_NUMBERS}
        kwargs["method"] = t.string("method", d.method)
        kwargs["isotropy_check"] = t.raw("isotropy_check", d.isotropy_check)
        t.finish()
        return cls(**kwargs, trim=trim or TrimSettings())

