"""The study's report files: the Markdown report with its bar charts, CSV and JSON."""

from __future__ import annotations

import math
from pathlib import Path

from .. import __version__
from ..conventions import BLADE_MODELS
from ..io.files import save_figure, write_json, write_text
from .flap import fallback_note
from .table import ANTISYMMETRY_LIMIT, CHART_DERIVATIVES, SensitivityTable


def _fmt(x: float, spec: str, scale: float = 1.0) -> str:
    return "—" if not math.isfinite(x) else format(scale * x + 0.0, spec)  # + 0.0: no "−0.00"


def report(table: SensitivityTable, ctx: dict) -> str:
    """The Markdown report of ``table``; ``ctx`` gives the propeller, creation time and airspeeds."""
    s = table.study
    lines = [f"# Whirl-flutter sensitivity study `{s.name}` — {ctx.get('propeller', '')}", ""]
    trim = "the propeller file's" if s.trim is None else ":".join(str(x) for x in s.trim if x is not None)
    lines += [f"tmflutter {__version__}, {ctx.get('created_utc', '')}. Aerodynamics: **{s.aero_model}**; trim: {trim}; "
              f"operating points at {', '.join(f'{f:g}' for f in s.airspeed_factors)} × V_ref = "
              f"{ctx.get('airspeeds', '')} m/s; pylon model and derivatives at {s.reference_factor:g} × V_ref; "
              f"aircraft p-k sweep over the identified range in {s.speed_step_m_s:g} m/s steps.", ""]
    for blades, overrides in s.settings_overrides.items():
        shown = ", ".join(f"{k} = {v:g}" if isinstance(v, (int, float)) else f"{k} = {v}" for k, v in overrides.items())
        lines += [f"Identification settings for {blades} blades: {shown}.", ""]
    lines += ["Δω_stab = (ω_stab − ω_stab,nominal)/ω_stab,nominal, positive = less stable; ΔV_F = V_F − V_F,nominal, "
              "negative = less stable; derivative changes (C − C_nominal)/C_nominal (positive: the derivative grew in "
              "its nominal sign's direction; below −100 % it changed sign; n/a: the nominal is zero to rounding), each "
              "against the nominal blade of the same blade model. `sensitivity.csv` holds the same changes as "
              "fractions.", ""]
    for blades in BLADE_MODELS:
        try:
            ref = table.row("nominal", blades).result
        except KeyError:
            continue
        flutter = (f"V_F = {ref.V_F_m_s:.2f} m/s at {ref.flutter_frequency_hz:.3f} Hz ({ref.flutter_mode})"
                   if math.isfinite(ref.V_F_m_s) else f"no flutter up to {ref.V_max_m_s:.1f} m/s (no ΔV_F)")
        lines.append(f"- nominal {blades}: ω_stab = {_fmt(ref.omega_stab_rad_s, '.4f')} rad/s "
                     f"({ref.critical_whirl or '—'} whirl), {flutter}")
    lines += ["", "V_F “> V” means no flutter up to the highest identified airspeed V (ΔV_F then gives a lower bound, "
              "a hatched bar in the chart; “< Δ” an upper bound where the nominal has no flutter in range). "
              "Missing bars are marked n/a.", "", "![Δω_stab](pylon.png)", "", "![ΔV_F](aircraft.png)", "", "![derivatives](derivatives.png)", ""]
    lines += ["## Results", "",
              "| variant | blades | ω_stab [rad/s] | Δω_stab [%] | V_F [m/s] | ΔV_F [m/s] | "
              + " | ".join(f"Δ{n} [%]" for n in CHART_DERIVATIVES) + " |",
              "|---|---|---:|---:|---:|---:|" + "---:|" * len(CHART_DERIVATIVES)]
    for r in table.rows:
        res = r.result
        v_f, dv_f = _fmt(res.V_F_m_s, '.2f'), _fmt(r.dV_F_m_s, '+.2f')
        if not math.isfinite(res.V_F_m_s):
            v_f = f"> {res.V_max_m_s:.1f}"
            dv_f = f"> {r.dV_F_bound_m_s:+.2f}" if math.isfinite(r.dV_F_bound_m_s) else "—"
        elif math.isfinite(r.dV_F_bound_m_s):  # the nominal has no flutter in range
            dv_f = f"< {r.dV_F_bound_m_s:+.2f}"
        lines.append(f"| {res.variant} | {res.blades} | {_fmt(res.omega_stab_rad_s, '.4f')} | "
                     f"{_fmt(r.d_omega_stab, '+.3f', 100)} | {v_f} | {dv_f} | "
                     + " | ".join(_fmt(r.d_derivatives[n], "+.2f", 100) if math.isfinite(r.d_derivatives[n])
                                  else "n/a" for n in CHART_DERIVATIVES) + " |")
    lines += ["", "## Linearity of the ± pairs", ""]
    flags = table.antisymmetry_flags()
    if flags:
        lines += [f"Pairs whose changes are not roughly opposite (|Δ+ + Δ−| > {ANTISYMMETRY_LIMIT:g} × max |Δ|, "
                  "above the noise floor): the response to that parameter is not linear over the variant's range.", "",
                  "| parameter | blades | quantity | Δ+ | Δ− | asymmetry |", "|---|---|---|---:|---:|---:|"]
        for f in flags:
            lines.append(f"| {f.parameter} | {f.blades} | {f.quantity} | {f.plus:+.4g} | {f.minus:+.4g} | "
                         f"{f.asymmetry:.2f} |")
    else:
        lines.append("Every ± pair changes every quantity roughly antisymmetrically.")
    lines += ["", "## Self-checks", ""]
    worst_lin = max((r.result.linearity_error for r in table.rows), default=math.nan)
    measured = [r.result.isotropy_error for r in table.rows if math.isfinite(r.result.isotropy_error)]
    unmeasured = len(table.rows) - len(measured)
    iso = ((f"largest isotropy error {100 * max(measured):.3f} % over the {len(measured)} configurations that "
            "measure it" if measured else "isotropy not measured")
           + (f" (in {unmeasured} others the fast method takes z and ψ from the isotropy, which the study checks on "
              "its nominal)" if unmeasured else ""))
    lines.append(f"Largest linearity error {100 * worst_lin:.3f} % over all identifications; {iso}.")
    lines += list(ctx.get("decomposition", ()))
    if table.failures:
        lines += ["", "## Failed configurations", ""]
        lines += [f"- {name}: {why}" for name, why in table.failures.items()]
    st = table.statistics
    if st:
        lines += ["", "## Run", "",
                  f"{st.get('identifications_computed', 0)} identifications computed, "
                  f"{st.get('identifications_reused', 0)} reused from the cache; "
                  f"{st.get('evaluations_computed', 0)} evaluations computed, "
                  f"{st.get('evaluations_reused', 0)} reused; wall time {st.get('wall_s', 0.0):.1f} s "
                  f"({st.get('workers', '')}).{fallback_note(st)}"]
    return "\n".join(lines) + "\n"


def write_outputs(table: SensitivityTable, out_dir: str | Path, context: dict) -> list[Path]:
    """``sensitivity.csv``, ``sensitivity.json``, ``derivatives.png``, ``pylon.png``, ``aircraft.png``
    and ``report.md`` in ``out_dir`` (each written atomically)."""
    out = Path(out_dir)
    paths = {name: out / name for name in ("sensitivity.csv", "sensitivity.json", "derivatives.png", "pylon.png",
                                           "aircraft.png", "report.md")}
    write_text(paths["sensitivity.csv"], table.to_csv())
    write_json(paths["sensitivity.json"], table.to_dict())
    save_figure(table.plot_derivatives(), paths["derivatives.png"])
    save_figure(table.plot_pylon(), paths["pylon.png"])
    save_figure(table.plot_aircraft(), paths["aircraft.png"])
    write_text(paths["report.md"], report(table, context))
    return list(paths.values())
