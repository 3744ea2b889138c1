"""Whether a transfer-matrix file is the identification of a case: the same configuration at the
same operating point (a comparison that needs both, as the time-domain check's)."""

from __future__ import annotations

import math
from dataclasses import replace

from ..errors import InputError
from ..inputs.case import Case
from ..transfer_matrix import TransferMatrix
from ..units import rad_s_to_rpm


def check_identified_as(tm: TransferMatrix, case: Case, path="the transfer-matrix file") -> None:
    """Refuse a transfer matrix that is not the identification of ``case``: another propeller,
    variant, blade or aerodynamic model or trim, or another airspeed, rotor speed or density at its
    first operating point."""
    prop, op = case.propeller, case.operating_point
    wanted = (prop.name, prop.variant, case.blades, case.aero_model, op.trim_label)
    target = tm.trim_target[0]
    found = (tm.propeller, tm.variant, tm.blades, tm.aero_model,
             replace(op, trim=tm.trim, trim_target=None if math.isnan(target) else float(target)).trim_label)
    point = (tm.airspeed_m_s[0], tm.rotor_speed_rad_s[0], tm.density_kg_m3[0])
    same_point = all(math.isclose(a, b, rel_tol=1e-9)
                     for a, b in zip(point, (op.airspeed_m_s, op.rotor_speed_rad_s, op.density_kg_m3)))
    if found != wanted or not same_point:
        raise InputError(f"{path} holds {'/'.join(found)} at {point[0]:.4g} m/s, {rad_s_to_rpm(point[1]):.5g} rpm, "
                         f"{point[2]:.4g} kg/m^3, not {'/'.join(wanted)} at {op.airspeed_m_s:.4g} m/s, "
                         f"{rad_s_to_rpm(op.rotor_speed_rad_s):.5g} rpm, {op.density_kg_m3:.4g} kg/m^3")
