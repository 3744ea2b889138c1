"""The sensitivity study's decomposition (docs/theory.md#why-a-flutter-point-moves): each configuration's Δω_stab and ΔV_F against
its blade model's nominal, split into the derivatives' shares Σ ∂/∂C_k ΔC_k at the nominal's flutter
point, with the residual the linear split leaves."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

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
             "the pylon's operating point and at the nominal's V_F; residual = actual − linear: what is not "
             "linear in the derivatives, what of H the 16 derivatives do not carry, a change of the rotor's "
             "polar inertia (the geometric sweep), and the study's own resolution of ω_stab (1e-4) and V_F "
             "(interpolated on its 1 m/s grid).", "",
             "| variant | blades | Δω_stab [rad/s] | linear | residual | largest shares | ΔV_F [m/s] | linear | "
             "residual | largest shares |", "|" + "---|" * 10]
    for blades in dict.fromkeys(c.blades for c in study.configurations):
        nominal = rows.get(("nominal", blades))
        if nominal is None:
            lines.append(f"| nominal | {blades} | (no nominal result: nothing to split against) | | | | | | | |")
            continue
        pylon = air = None
        why = []
        try:
            ref = read_transfer_matrix(tm_dir / f"nominal-{blades}.h5")
        except (TmflutterError, OSError) as exc:
            lines.append(f"| nominal | {blades} | (no decomposition: {exc}) | | | | | | | |")
            continue
        try:
            pylon = pylon_gradient(ref, inputs.pylon, study.reference_index)
            ref_pylon = derivatives_at(ref, pylon.airspeed_m_s, study.reference_index)
        except (TmflutterError, np.linalg.LinAlgError) as exc:
            why.append(f"pylon: {exc}")
        if study.aircraft and math.isfinite(nominal.V_F_m_s):
            try:
                air = aircraft_gradient(inputs.aircraft, ref,
                                        near=(nominal.V_F_m_s, 1j * HZ_TO_RAD_S * nominal.flutter_frequency_hz))
                ref_air = derivatives_at(ref, air.value)
            except (TmflutterError, np.linalg.LinAlgError) as exc:
                why.append(f"aircraft: {exc}")
        if why:
            lines.append(f"| nominal | {blades} | (no split for {'; '.join(why)}) | | | | | | | |")
        for (variant, b), res in rows.items():
            if b != blades or variant == "nominal":
                continue
            cells = [variant, blades]
            try:
                tm = read_transfer_matrix(tm_dir / f"{variant}-{blades}.h5")
                cells += _split(pylon, ref_pylon if pylon else None, tm, res.omega_stab_rad_s - nominal.omega_stab_rad_s,
                                lambda g: derivatives_at(tm, g.airspeed_m_s, study.reference_index))
                cells += _split(air, ref_air if air else None, tm, res.V_F_m_s - nominal.V_F_m_s,
                                lambda g: derivatives_at(tm, g.value))
            except (TmflutterError, OSError, np.linalg.LinAlgError) as exc:
                cells = [variant, blades, f"(no split: {exc})", "", "", "", "", "", "", ""]
            lines.append("| " + " | ".join(cells) + " |")
    return lines


def _split(gradient, reference: dict | None, tm, actual: float, derivatives_of) -> list[str]:
    """The four cells of one quantity: actual, linear, residual, largest shares ("—" where none)."""
    if gradient is None or not math.isfinite(actual):
        return ["—", "", "", ""]
    here = derivatives_of(gradient)
    split = gradient.linear_change({k: here[k] - reference[k] for k in reference})
    return [f"{actual:+.4g}", f"{split['linear_change']:+.4g}", f"{actual - split['linear_change']:+.3g}",
            _largest(split["contributions"])]
