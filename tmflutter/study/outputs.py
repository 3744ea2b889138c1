"""The files a study writes, the same scaffold for every kind (docs/files.md#study-directories):
its CSV tables (full precision), the JSON of its table, its charts, and ``report.md`` with the same
sections — title and settings, charts, Results, the kind's own sections, Self-checks, Failed
configurations (if any), Run.

A kind's table gives the parts: ``csv_tables()`` (file name → columns and row dicts),
``json_name`` and ``to_dict()``, ``charts(out_dir)`` (``Chart``), ``report(context, out_dir)``
(``ReportParts``), ``summary_lines()`` (the command line's lines per row) and ``results()`` (configuration
name → result: the self-checks that the report and the exit status read).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from datetime import datetime, timezone
from io import StringIO
from pathlib import Path
from typing import Callable

from .. import __version__
from ..io.files import save_figure, write_json, write_text
from ..transfer_matrix import LINEARITY_LIMIT


@dataclass(frozen=True)
class Chart:
    """One chart of a study: its file name in the output directory, its caption in the report and
    the function that draws it (returns a figure or axes)."""

    file: str
    caption: str
    draw: Callable


@dataclass(frozen=True)
class ReportParts:
    """What a kind puts into ``report.md``: the title, the lines before the charts (settings, what
    the numbers mean), the Results section's lines and further sections (heading, lines)."""

    title: str
    intro: tuple
    results: tuple
    sections: tuple = ()


def cell(value) -> str:
    """A CSV cell: numbers at full precision (``repr``), empty where a value does not exist."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, float):  # (numpy floats too: float subclasses)
        return repr(float(value)) if math.isfinite(value) else ""
    return str(value)


def csv_text(columns: tuple, rows) -> str:
    """CSV text of ``rows`` (dicts with the ``columns`` as keys), one line per row."""
    buffer = StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([cell(row.get(c)) for c in columns])
    return buffer.getvalue()


def fmt(value, spec: str, scale: float = 1.0) -> str:
    """A number for a report table, "—" where it does not exist (+ 0.0: no "−0.00")."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "—"
    return format(scale * value + 0.0, spec)


def fallback_note(st: dict) -> str:
    """The report's word on operating points the fast method handed to the full one (empty if none)."""
    fallen = st.get("fast_fallbacks") or {}
    if not fallen:
        return ""
    return (f" {len(fallen)} configurations identified in part by the full method (a response tail of the fast "
            "one did not fit decaying modes): " + "; ".join(f"{k}: {v}" for k, v in sorted(fallen.items())) + ".")


def run_tally(st: dict) -> str:
    """What a run computed and reused, its wall time and its workers."""
    return (f"{st.get('identifications_computed', 0)} identifications computed, "
            f"{st.get('identifications_reused', 0)} reused; {st.get('evaluations_computed', 0)} evaluations "
            f"computed, {st.get('evaluations_reused', 0)} reused; wall time {st.get('wall_s', math.nan):.1f} s "
            f"({st.get('workers', '')}).")


def self_check_line(results) -> str:
    """The largest self-check errors over the configurations' results."""
    results = list(results)
    worst_lin = max((r.linearity_error for r in results), default=math.nan)
    measured = [r.isotropy_error for r in results if math.isfinite(r.isotropy_error)]
    unmeasured = len(results) - len(measured)
    iso = ((f"largest isotropy error {100 * max(measured):.3f} % over the {len(measured)} configurations that "
            "measure it" if measured else "isotropy not measured")
           + (f" (in {unmeasured} others the fast method takes z and ψ from the isotropy, which the study checks on "
              "its nominal)" if unmeasured else ""))
    return f"Largest linearity error {100 * worst_lin:.3f} % over all identifications; {iso}."


def context_of(study, inputs, propeller_label: str | None = None) -> dict:
    """What every report's heading says: the propeller, when it was made, the airspeeds and the
    aircraft."""
    prop = inputs.propeller
    if inputs.aircraft_parameters is not None:
        aircraft = Path(inputs.aircraft_parameters).stem
    else:
        aircraft = inputs.aircraft.name if inputs.aircraft is not None else ""
    return {"propeller": propeller_label or prop.name,
            "created_utc": datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
            "airspeeds": ", ".join(f"{op.airspeed_m_s:.4g}" for op in study.operating_points(prop)),
            "aircraft": aircraft}


def render_report(table, context: dict, charts: list, out_dir: Path) -> str:
    """``report.md``: the kind's parts in the common sections."""
    parts = table.report(context, out_dir)
    lines = [f"# {parts.title}", "", f"tmflutter {__version__}, {context.get('created_utc', '')}.", ""]
    lines += list(parts.intro) + [""]
    for chart in charts:
        lines += [f"![{chart.caption}]({chart.file})", ""]
    lines += ["## Results", ""] + list(parts.results) + [""]
    for heading, body in parts.sections:
        lines += [f"## {heading}", ""] + list(body) + [""]
    lines += ["## Self-checks", "", self_check_line(table.results().values()), ""]
    if table.failures:
        lines += ["## Failed configurations", ""] + [f"- {name}: {why}" for name, why in table.failures.items()] + [""]
    lines += ["## Run", "", f"{len(table.rows)} configurations with a result. " + run_tally(table.statistics)
              + fallback_note(table.statistics)]
    return "\n".join(lines) + "\n"


def write_outputs(table, out_dir: str | Path, context: dict) -> list[Path]:
    """Every file of a study's results in ``out_dir`` (each written atomically): its CSV tables, its
    JSON, its charts, ``report.md``; returns their paths."""
    out = Path(out_dir)
    paths = []
    for name, (columns, rows) in table.csv_tables().items():
        write_text(out / name, csv_text(columns, rows))
        paths.append(out / name)
    write_json(out / table.json_name, table.to_dict())
    paths.append(out / table.json_name)
    charts = table.charts(out)
    for chart in charts:
        save_figure(chart.draw(), out / chart.file)
        paths.append(out / chart.file)
    write_text(out / "report.md", render_report(table, context, charts, out))
    return paths + [out / "report.md"]


def warnings(table) -> list[str]:
    """What the command line warns of after a study (each a reason for exit status 1): configurations
    whose linearity self-check failed, and configurations without a result."""
    out = []
    bad = [name for name, r in table.results().items() if r.linearity_error > LINEARITY_LIMIT]
    if bad:
        out.append(f"linearity self-check failed for {', '.join(bad)} (see report.md)")
    if table.failures:
        name, why = next(iter(table.failures.items()))
        more = f" and {len(table.failures) - 1} more" if len(table.failures) > 1 else ""
        out.append(f"no result for {name}: {why}{more} (listed in report.md)")
    return out
