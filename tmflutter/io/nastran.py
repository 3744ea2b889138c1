"""Nastran text outputs (docs/exchange.md): the flutter summary in the f06 layout, and DMIG bulk data.

Damping in the f06 summary is Nastran's g = 2 Re p / Im p (positive: unstable) — the opposite sign
of tmflutter's ζ = −Re p / |p| — and the complex eigenvalue p = σ + iω is printed in rad/s.
KFREQ is ω c_ref / (2 V), tmflutter's reduced frequency (Nastran's k with b = c_ref / 2).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..conventions import nastran_g
from ..errors import InputError
from ..units import SEA_LEVEL_DENSITY_KG_M3
from .files import write_text

LINES_PER_PAGE = 50


def _e(x: float) -> str:
    return f"{x:12.4E}"


def flutter_summary(points: list[dict], title: str = "") -> str:
    """The FLUTTER SUMMARY blocks of ``points``, one per tracked mode: dicts with ``mach``,
    ``density_ratio``, ``airspeed_m_s`` (n_V,), ``p`` (n_V,) complex roots [1/s] and
    ``reference_chord_m``; ``label`` names the mode in a comment line."""
    out = []
    for number, pt in enumerate(points, 1):
        V, p = np.asarray(pt["airspeed_m_s"], float), np.asarray(pt["p"], complex)
        omega = np.abs(p.imag)
        k = omega * pt["reference_chord_m"] / (2.0 * np.where(V > 0.0, V, np.inf))
        inv_k = np.where(k > 0.0, 1.0 / np.where(k > 0.0, k, 1.0), 0.0)
        g = nastran_g(p)
        out += [f"1    {title[:60]:60s}   PAGE {number:5d}", f"0    MODE = {pt.get('label', '')}", "",
                "                                  FLUTTER  SUMMARY",
                f"     POINT = {number:4d}     MACH NUMBER = {pt['mach']:7.4f}     DENSITY RATIO = "
                f"{pt['density_ratio']:10.4E}     METHOD = PK",
                "",
                "     KFREQ       1./KFREQ       VELOCITY       DAMPING      FREQUENCY          COMPLEX   EIGENVALUE"]
        for ki, ik, v, gi, f, pr, pi in zip(k, inv_k, V, g, omega / (2 * np.pi), p.real, omega):
            out.append(f" {_e(ki)}  {_e(ik)}  {_e(v)}  {_e(gi)}  {_e(f)}  {_e(pr)}  {_e(pi)}")
        out.append("")
    return "\n".join(out) + "\n"


def write_flutter_summary(path: str | Path, points: list[dict], title: str = "") -> None:
    write_text(path, flutter_summary(points, title))


def flutter_summary_points(sweep, mach: float, reference_chord_m: float,
                           density_kg_m3: float | None = None) -> list[dict]:
    """The f06 summary's blocks of a p-k sweep (``analysis.flutter``'s): one per tracked mode, its
    roots at the sweep's airspeeds, the density (default: sea level's) as a ratio to sea level's."""
    ratio = 1.0 if density_kg_m3 is None else density_kg_m3 / SEA_LEVEL_DENSITY_KG_M3
    return [{"label": label, "mach": mach, "density_ratio": ratio,
             "airspeed_m_s": sweep.airspeed_m_s, "p": sweep.p[:, j], "reference_chord_m": reference_chord_m}
            for j, label in enumerate(sweep.labels)]


# ---- bulk data ----------------------------------------------------------------------------------
def _large(value) -> str:
    """One 16-character large-field entry: integers right-justified, reals in 1P,E16.9."""
    if value is None:
        return " " * 16
    if isinstance(value, str):
        return f"{value:<16s}"
    if isinstance(value, (int, np.integer)):
        return f"{int(value):>16d}"
    text = f"{float(value):.9E}"
    mantissa, exponent = text.split("E")
    return f"{mantissa}E{int(exponent):+03d}".rjust(16)


def large_field_card(name: str, fields: list) -> list[str]:
    """A bulk data entry in large-field format: ``NAME*`` and four 16-character fields per line,
    continuation lines starting with ``*`` (automatic continuation)."""
    lines = []
    for k in range(0, max(len(fields), 1), 4):
        head = f"{name}*" if k == 0 else "*"
        lines.append(f"{head:<8s}" + "".join(_large(v) for v in fields[k:k + 4]))
    return lines


def dmig_cards(name: str, matrix: np.ndarray, grid: int) -> list[str]:
    """DMIG of a 6 × 6 real matrix at one grid (components 1–6), square (form 1), real double in
    (TIN 2): the header entry and one entry per non-null column."""
    cards = large_field_card("DMIG", [name, 0, 1, 2, 0, None, None])
    for j in range(6):
        entries = []
        for i in range(6):
            if matrix[i, j] != 0.0:
                entries += [grid, i + 1, float(matrix[i, j]), None]
        if entries:
            cards += large_field_card("DMIG", [name, grid, j + 1, None] + entries)
    return cards


# The CORD2R's points A (origin), B = A + e_z and C = A + e_x are printed to 10 significant digits
# (1P,E16.9): a coordinate up to 1e4 [m] keeps the unit offsets to 1e-5 m, so the axes Nastran builds from
# the printed points are the intended ones to about 1e-5; beyond it they blur (at 1e9 the points coincide).
MAX_ORIGIN_M = 1e4


def check_origin(origin) -> None:
    """Refuse a hub origin [m] that is not three finite numbers within ``MAX_ORIGIN_M`` of the basic
    origin (its CORD2R points could not be told apart in the card's digits)."""
    o = np.asarray(origin, float)
    if o.shape != (3,) or not np.all(np.isfinite(o)):
        raise InputError("--origin must be three finite numbers X Y Z [m]")
    if np.max(np.abs(o)) > MAX_ORIGIN_M:
        shown = " ".join(f"{x:g}" for x in o)
        raise InputError(f"--origin {shown}: each coordinate must lie within ±{MAX_ORIGIN_M:g} m (the CORD2R's "
                         "points, printed to 10 digits, would not resolve its unit axes)")


def cord2r_card(cid: int, origin, axes) -> list[str]:
    """CORD2R ``cid`` in the basic system: origin A, a point B on its z axis, a point C in its
    x–z plane (``axes`` rows: its x, y, z unit vectors in basic); ``origin`` as ``check_origin``."""
    check_origin(origin)
    o = np.asarray(origin, float)
    ax = np.asarray(axes, float)
    a, b, c = o, o + ax[2], o + ax[0]
    return large_field_card("CORD2R", [cid, 0] + [float(x) for x in (*a, *b, *c)])


def write_bulk_data(path: str | Path, lines: list[str]) -> None:
    write_text(path, "\n".join(lines) + "\n")


def propeller_bulk_data(H0: np.ndarray, H1: np.ndarray, airspeed_m_s, grid: int, coord: int, origin, axes,
                        angular_momentum: float | None, label: str) -> list[str]:
    """Bulk data of the propeller at hub grid ``grid``: the hub frame as CORD2R ``coord`` and per
    identified airspeed k the pair K2PP = KPk = −H0, B2PP = BPk = −H1 (the propeller's
    aerodynamic stiffness and damping on the nacelle, moved to the left-hand side; DOFs T1–T3, R1–R3
    of the hub frame: x forward along the spin axis, y right, z down).  ``angular_momentum``
    (σ I_x Ω): added to every BPk as the rotor's gyroscopic coupling of R2 and R3; None: left to
    the user's model (stated in a comment)."""
    lines = [f"$ tmflutter propeller matrices: {label}",
             "$ H(iw) ~ H0 + iw H1 maps hub motion to the loads on the nacelle; K2PP = -H0, B2PP = -H1",
             f"$ the hub grid {grid} must have CD = {coord} (the hub frame below) for these components",
             "$ choose one airspeed's pair per subcase: K2PP = KPk, B2PP = BPk"]
    if angular_momentum is None:
        lines.append("$ gyroscopic coupling of the spinning rotor NOT included: add it in your model")
    else:
        lines.append(f"$ gyroscopic coupling included in every BPk: B(R2,R3) = {angular_momentum:.9E}, "
                     f"B(R3,R2) = {-angular_momentum:.9E} (sigma Ix Omega [kg m^2/s])")
    lines += cord2r_card(coord, origin, axes)
    for k, V in enumerate(np.atleast_1d(airspeed_m_s)):
        B = -np.asarray(H1[k], float)
        if angular_momentum is not None:
            B = B.copy()
            B[4, 5] += angular_momentum
            B[5, 4] -= angular_momentum
        lines.append(f"$ airspeed {float(V):.6g} m/s")
        lines += dmig_cards(f"KP{k + 1}", -np.asarray(H0[k], float), grid)
        lines += dmig_cards(f"BP{k + 1}", B, grid)
    return lines


def transfer_matrix_bulk_data(tm, grid: int, coord: int, origin=(0.0, 0.0, 0.0), gyroscopic: bool = False) -> tuple:
    """``tmflutter export-nastran``: the bulk data of a transfer-matrix file's linear fit at hub grid
    ``grid`` (``propeller_bulk_data``), one K2PP/B2PP pair per airspeed, the spinning rotor's
    gyroscopic coupling added if ``gyroscopic``; returns (lines, derivatives)."""
    from ..conventions import angular_momentum
    check_origin(origin)
    if len(tm.airspeed_m_s) > 99:
        raise InputError("the DMIG names KPk/BPk allow at most 99 airspeeds")
    d = tm.derivatives()
    h = float(angular_momentum(tm.rotation, tm.polar_inertia_kg_m2, tm.rotor_speed_rad_s[0])) if gyroscopic else None
    if gyroscopic and len(set(np.round(tm.rotor_speed_rad_s, 9))) > 1:
        raise InputError("--gyroscopic needs one rotor speed for all airspeeds of the file")
    return propeller_bulk_data(d.H0, d.H1, tm.airspeed_m_s, grid, coord, origin, np.eye(3), h, tm.label), d
