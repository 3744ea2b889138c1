"""The sensitivity study's decomposition (issue 18): each configuration's Δω_stab and ΔV_F against
its blade model's nominal, split into the derivatives' shares Σ ∂/∂C_k ΔC_k at the nominal's flutter
point, with the residual the linear split leaves."""

from __future__ import annotations

import math
from pathlib import Path

from ..analysis.explain import aircraft_gradient, derivatives_at, pylon_gradient
from ..derivatives import ISOTROPY_PAIRS
from ..errors import TmflutterError
from ..io.hdf5 import read_transfer_matrix
from ..units import HZ_TO_RAD_S

# the isotropy pairs move together: their shares are reported as one
PAIR_NAMES = {a: f"{b}/{a}" for a, b, _ in ISOTROPY_PAIRS} | {b: f"{b}/{a}" for a, b, _ in ISOTROPY_PAIRS}


def _largest(contributions: dict, n: int = 3) -> str:
    paired: dict = {}
    for name, value in contributions.items():
        paired[PAIR_NAMES.get(name, name)] = paired.get(PAIR_NAMES.get(name, name), 0.0) + value
    top = sorted(paired.items(), key=lambda kv: -abs(kv[1]))[:n]
    return ", ".join(f"{k} {v:+.3g}" for k, v in top)


def decomposition_lines(table, inputs, tm_dir: Path) -> list[str]:
    """The report's section: per configuration the actual change (the study's numbers), the linear
    one, the residual and the three largest shares (isotropy pairs together), pylon and aircraft."""
    study = table.study
    rows = {(r.result.variant, r.result.blades): r.result for r in table.rows}
    lines = ["", "## Why: the changes split into the derivatives' shares", "",
             "Δ ≈ Σ ∂/∂C_k ΔC_k with the gradient of the blade model's nominal (`tmflutter explain`), ΔC_k at "
             "the pylon's operating point and at the nominal's V_F; residual = actual − linear (what is not "
             "linear in the derivatives, and everything of H the 16 derivatives do not carry).", "",
             "| variant | blades | Δω_stab [rad/s] | linear | residual | largest shares | ΔV_F [m/s] | linear | "
             "residual | largest shares |", "|" + "---|" * 10]
    for blades in dict.fromkeys(c.blades for c in study.configurations):
        nominal = rows.get(("nominal", blades))
        if nominal is None:
            continue
        try:
            ref = read_transfer_matrix(tm_dir / f"nominal-{blades}.h5")
            pylon = pylon_gradient(ref, inputs.pylon, study.reference_index)
            ref_pylon = derivatives_at(ref, pylon.airspeed_m_s, study.reference_index)
            air = None
            if study.aircraft and math.isfinite(nominal.V_F_m_s):
                air = aircraft_gradient(inputs.aircraft, ref,
                                        near=(nominal.V_F_m_s, 1j * HZ_TO_RAD_S * nominal.flutter_frequency_hz))
                ref_air = derivatives_at(ref, air.value)
        except (TmflutterError, OSError) as exc:
            lines.append(f"| nominal | {blades} | (no decomposition: {exc}) | | | | | | | |")
            continue
        for (variant, b), res in rows.items():
            if b != blades or variant == "nominal":
                continue
            tm = read_transfer_matrix(tm_dir / f"{variant}-{blades}.h5")
            cells = [variant, blades]
            actual = res.omega_stab_rad_s - nominal.omega_stab_rad_s
            here = derivatives_at(tm, pylon.airspeed_m_s, study.reference_index)
            split = pylon.linear_change({k: here[k] - ref_pylon[k] for k in ref_pylon})
            cells += [f"{actual:+.4g}", f"{split['linear_change']:+.4g}", f"{actual - split['linear_change']:+.3g}",
                      _largest(split["contributions"])]
            if air is not None and math.isfinite(res.V_F_m_s):
                actual = res.V_F_m_s - nominal.V_F_m_s
                here = derivatives_at(tm, air.value)
                split = air.linear_change({k: here[k] - ref_air[k] for k in ref_air})
                cells += [f"{actual:+.4g}", f"{split['linear_change']:+.4g}", f"{actual - split['linear_change']:+.3g}",
                          _largest(split["contributions"])]
            else:
                cells += ["—", "", "", ""]
            lines.append("| " + " | ".join(cells) + " |")
    return lines
