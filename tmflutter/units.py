"""The few unit conversions of the project, in one place (SI and radians inside)."""

import math

RPM_TO_RAD_S = 2.0 * math.pi / 60.0
DEG_TO_RAD = math.pi / 180.0
HZ_TO_RAD_S = 2.0 * math.pi
# The ISA sea level: the default operating point's air density and speed of sound, and the reference
# density of the density ratios in Nastran's flutter summary.
SEA_LEVEL_DENSITY_KG_M3 = 1.225
SEA_LEVEL_SPEED_OF_SOUND_M_S = 340.3
# Unit systems of imported and exported models (docs/exchange.md): the length [m] and mass [kg] of one unit
# (the second in all); the slinch is the mass a pound-force accelerates by one inch per second².
POUND_FORCE_N = 0.45359237 * 9.80665
UNIT_SYSTEMS = {"SI": (1.0, 1.0), "mm-t-s": (1e-3, 1e3), "in-slinch-s": (0.0254, POUND_FORCE_N / 0.0254)}


def rpm_to_rad_s(rpm: float) -> float:
    """Rotor speed [rpm] to [rad/s]."""
    return rpm * RPM_TO_RAD_S


def rad_s_to_rpm(omega: float) -> float:
    """Rotor speed [rad/s] to [rpm]."""
    return omega / RPM_TO_RAD_S
