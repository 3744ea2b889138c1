"""Physical ranges of the inputs, in one place, with the reason for each bound.

Every reader and every data type checks its fields against these ranges with ``check_range``, so a
value that no propeller, flight condition or identification can have is refused with one line that
names the field, the range and the value — never carried on into a number.  SI units.
"""

from __future__ import annotations

import math
import numbers

from .errors import InputError

# Flight condition.  Below 1 m/s the free stream's loads vanish against the rounding of the rotor's
# inertial loads and the derivatives' normalization by q∞ = ½ρV² degenerates; the strip theory is
# incompressible, so the airspeed stays below the speed of sound.
AIRSPEED_M_S = (1.0, 400.0)
# The largest Mach number the aerodynamics hold at: the strip theory's sections (their helical Mach
# number: the blade tip's is the largest) and the aircraft's doublet lattice are subsonic models with
# no transonic one; incompressible strip theory is already far outside its validity above 0.9 (a
# warning there).
MACH_LIMIT = 0.95
MACH_WARNING = 0.9
# The doublet lattice's tables are built below Mach 0.9 (its subsonic kernel), and an aircraft's sweep
# stays there too: its tables hold one Mach number, the sweep's airspeeds may reach another.
DOUBLET_LATTICE_MACH = 0.9
# 1 rpm to 100 000 rpm: the identification also needs one revolution per record (identify).
ROTOR_SPEED_RAD_S = (2.0 * math.pi / 60.0, 1e5 * 2.0 * math.pi / 60.0)
# 1 % of sea level (above 30 km) to four times sea level.
DENSITY_KG_M3 = (0.01, 5.0)
SPEED_OF_SOUND_M_S = (100.0, 1000.0)

# The rotor.  A 2 cm model propeller to a 100 m rotor.
RADIUS_M = (0.01, 50.0)
CHORD_M = (1e-3, 10.0)
MASS_PER_LENGTH_KG_M = (1e-6, 1e4)
# The root of a 60 m wind-turbine blade bends with EI ≈ 2e10 N m²: 1e11 is beyond any blade.
STIFFNESS_N_M2 = (1e-6, 1e11)
HUB_MASS_KG = (1e-6, 1e5)
HUB_INERTIA_KG_M2 = (1e-9, 1e5)
# Flapping hubs (docs/hubs.md#hub-types).  δ3 beyond ±80° makes tan δ3 > 5.7: a pitch-flap coupling that no
# rotor has (the flap would feather the blade to stall at a few degrees).  Precone beyond ±20° is a
# coning no propeller is built with.  The spring and damper bounds are above any rotor's.
DELTA3_DEG = (-80.0, 80.0)
PRECONE_DEG = (-20.0, 20.0)
FLAP_SPRING_N_M_PER_RAD = (0.0, 1e10)
FLAP_DAMPING_N_M_S_PER_RAD = (0.0, 1e8)
COLLECTIVE_RAD = (-0.5 * math.pi, 0.5 * math.pi)
# Powered trims (docs/operating-points.md): targets within what a 100 m rotor could carry (1e8 N, 1e10 W).
THRUST_N = (-1e8, 1e8)
SHAFT_POWER_W = (-1e10, 1e10)
# The linear polar holds up to a stated section angle of attack (the default ±15°, near the stall of
# a propeller section); a powered trim that needs a larger one is refused.
ALPHA_LIMIT_DEG = (1.0, 45.0)

# Identification.  Below 1e-8 (rad or m) a pulse's load increments sink into the rounding of the
# rotor's loads: the linearity check of G5 reads 1.3e-7 at 1e-8, 1.3e-5 at 1e-10 and 7e-4 at 1e-12
# (it grows as 1/amplitude).
PULSE_AMPLITUDE = (1e-8, 1.0)
TIMESTEP_S = (1e-7, 1e-2)
DURATION_S = (1e-3, 100.0)
LINEARITY_FACTOR = (0.0, 10.0)

# The pylon model and the stability map.
PIVOT_DISTANCE_M = (0.0, 20.0)
PYLON_INERTIA_KG_M2 = (1e-6, 1e7)
SUPPORT_FREQUENCY_HZ = (1e-3, 1000.0)

# Results of the identification (a transfer-matrix file): loads per unit motion up to 1e12 N/m, and
# the rotor's rigid-body properties that the inputs above allow.
TRANSFER_MATRIX_ENTRY = 1e12
ROTOR_MASS_KG = (1e-6, 1e8)
ROTOR_INERTIA_KG_M2 = (1e-9, 1e10)


def is_number(value) -> bool:
    """A real number that is not a bool (TOML and HDF5 give bools where numbers are expected)."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def check_range(value, name: str, limits: tuple[float, float], unit: str = "", low_open: bool = False) -> float:
    """``value`` as a float if it is a finite number within ``limits`` (closed; open below with
    ``low_open``), else an ``InputError`` naming ``name``, the range and the value."""
    lo, hi = limits
    unit_text = f" {unit}" if unit else ""
    if not is_number(value):
        raise InputError(f"{name} must be a number, got {value!r}")
    value = float(value)
    below = value <= lo if low_open else value < lo
    if not math.isfinite(value) or below or value > hi:
        bracket = "(" if low_open else "["
        raise InputError(f"{name} must lie in {bracket}{lo:g}, {hi:g}]{unit_text}, got {value:g}")
    return value
