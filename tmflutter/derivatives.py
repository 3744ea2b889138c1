"""Propeller derivatives (Rodden–Rose normalization, docs/conventions.md#propeller-derivatives) from an identified H(iω).

With q∞ = ½ρV², S = πR², D = 2R and rates made non-dimensional by R/V,

    Fy = q∞S (Cyθ θ + Cyψ ψ + Cyq qR/V + Cyr rR/V),   My = q∞SD (Cmθ θ + …),   likewise Fz, Mz,

at the hub.  H is fitted over a low-frequency band by H(iω) ≈ H0 + iω H1 with real H0 and H1
(the least-squares fit of a real-valued system over the band −f..f, where H(−ω) = conj H(ω)):
H0 is the band mean of Re H and H1 the least-squares slope of Im H against ω.  Numpy only: the
fit works on any object with the arrays of a ``TransferMatrix``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .conventions import finite_or_none
from .errors import InputError

_ROW = {"y": 1, "z": 2, "m": 4, "n": 5}
_COL = {"theta": 4, "psi": 5}
_RATE = {"q": 4, "r": 5}
PITCH_DERIVATIVES = ("Cy_theta", "Cz_theta", "Cm_theta", "Cn_theta", "Cy_q", "Cz_q", "Cm_q", "Cn_q")
YAW_DERIVATIVES = ("Cy_psi", "Cz_psi", "Cm_psi", "Cn_psi", "Cy_r", "Cz_r", "Cm_r", "Cn_r")
ALL_DERIVATIVES = PITCH_DERIVATIVES + YAW_DERIVATIVES
# Symmetry of an isotropic rotor (N ≥ 3): (a, b, s) means a = s·b.
ISOTROPY_PAIRS = (("Cz_psi", "Cy_theta", 1.0), ("Cy_psi", "Cz_theta", -1.0), ("Cm_psi", "Cn_theta", -1.0),
                  ("Cn_psi", "Cm_theta", 1.0), ("Cz_r", "Cy_q", 1.0), ("Cy_r", "Cz_q", -1.0),
                  ("Cm_r", "Cn_q", -1.0), ("Cn_r", "Cm_q", 1.0))


def derivative_index(name: str) -> tuple[int, int, bool]:
    """(row, column, is_rate) of a derivative name in H."""
    row, wrt = name[1], name.split("_", 1)[1]
    if wrt in _COL:
        return _ROW[row], _COL[wrt], False
    return _ROW[row], _RATE[wrt], True


def derivative_group(name: str) -> tuple[bool, bool]:
    """(is_moment, is_rate): the derivatives that are compared on one scale."""
    return name[1] in "mn", name.split("_", 1)[1] in _RATE


@dataclass(frozen=True)
class Derivatives:
    """Propeller derivatives at each operating point.

    Parameters
    ----------
    values : dict of str to (n_op,) float
        ``Cy_theta`` … ``Cn_r`` (16 names).
    airspeed_m_s : (n_op,) float
    band_hz : float
        Upper end of the fit band [Hz].
    H0, H1 : (n_op, 6, 6) float
        The fitted matrices, H ≈ H0 + iω H1 [SI].
    """

    values: dict
    airspeed_m_s: np.ndarray
    band_hz: float
    H0: np.ndarray | None = None
    H1: np.ndarray | None = None

    def __getitem__(self, name: str) -> np.ndarray:
        return self.values[name]

    def table(self) -> str:
        """A text table, one column per operating point."""
        head = "derivative " + "".join(f"{f'V={v:.4g} m/s':>16}" for v in self.airspeed_m_s)
        lines = [head, "-" * len(head)]
        for name in ALL_DERIVATIVES:
            lines.append(f"{name:<11}" + "".join(f"{x:16.6g}" for x in self.values[name]))
        return "\n".join(lines)

    def to_dict(self) -> dict:
        return {"band_hz": self.band_hz, "airspeed_m_s": self.airspeed_m_s.tolist(),
                "derivatives": {k: np.asarray(v).tolist() for k, v in self.values.items()}}

    def plot(self, ax=None, names=PITCH_DERIVATIVES):
        """Derivatives against airspeed; see ``plots.plot_derivatives``."""
        from .present.plots import plot_derivatives
        return plot_derivatives(self, names=names, ax=ax)


def derivatives_from_matrices(H0: np.ndarray, H1: np.ndarray, airspeed, density, radius) -> dict:
    """The 16 derivatives from stiffness and damping matrices H0, H1 (n_op, 6, 6) [SI]."""
    airspeed, density = np.atleast_1d(airspeed), np.atleast_1d(density)
    q = 0.5 * density * airspeed**2
    S, D, R = math.pi * radius**2, 2.0 * radius, radius
    out = {}
    for name in ALL_DERIVATIVES:
        i, j, rate = derivative_index(name)
        norm = q * S * (D if i >= 3 else 1.0)
        out[name] = (H1[:, i, j] * airspeed / R if rate else H0[:, i, j]) / norm
    return out


def fit_derivatives(tm, band_hz: float = 20.0) -> Derivatives:
    """Least-squares fit H ≈ H0 + iω H1 over 0..band_hz and the derivatives from it."""
    f = tm.omega_rad_s / (2.0 * math.pi)
    sel = f <= band_hz + 1e-9
    if np.count_nonzero(sel) < 3:
        raise InputError(f"the fit band 0..{band_hz} Hz holds fewer than three base frequencies")
    w = tm.omega_rad_s[sel]
    Hb = tm.H[:, sel]
    H0 = Hb.real.mean(axis=1)
    H1 = np.einsum("f,ofij->oij", w, Hb.imag) / np.sum(w * w)
    values = derivatives_from_matrices(H0, H1, tm.airspeed_m_s, tm.density_kg_m3, tm.radius_m)
    return Derivatives(values=values, airspeed_m_s=np.asarray(tm.airspeed_m_s), band_hz=band_hz, H0=H0, H1=H1)


# The linear fit H0 + iω H1 misses H over the band by more than this share of the largest entry of
# the pitch–yaw block: the derivatives then summarize H only roughly and ``derivatives`` says so;
# the pylon and the aircraft use the full H(iω) anyway.  Measured at the reference point, 0–20 Hz:
# G5 rigid blades 5.5 %; elastic blades 50 % (the moment rows carry the bending blades' inertia,
# growing with ω²); articulated and gimballed G5 (ν_β = 1.1) 29 % (the regressing flap mode at
# 2.8 Hz).
FIT_TOLERANCE = 0.10


def fit_error(tm, d: Derivatives) -> np.ndarray:
    """Largest miss of the linear fit over its band at each operating point, (n_op,): max over the
    band and over the pitch–yaw block (loads Fy, Fz, My, Mz; motions θ, ψ; moments per unit radius)
    of |H − (H0 + iω H1)|, over the largest |H| of the block."""
    f = tm.omega_rad_s / (2.0 * math.pi)
    sel = f <= d.band_hz + 1e-9
    rows, cols = [1, 2, 4, 5], [4, 5]
    scale = np.array([1.0, 1.0, 1.0 / tm.radius_m, 1.0 / tm.radius_m])[:, None]
    H = tm.H[:, sel][:, :, rows][:, :, :, cols] * scale
    fit = (d.H0[:, None] + 1j * tm.omega_rad_s[sel][None, :, None, None] * d.H1[:, None])[:, :, rows][:, :, :, cols] * scale
    largest = np.max(np.abs(H), axis=(1, 2, 3))
    return np.max(np.abs(H - fit), axis=(1, 2, 3)) / np.where(largest > 0, largest, 1.0)


def isotropy_errors(d: Derivatives) -> dict:
    """Disagreement of each rotor symmetry pair, relative to the larger of the two — or to 5 % of
    the largest derivative of the group (forces or moments; displacement or rate derivatives) for a
    pair that is zero by symmetry.  dict of name pair to (n_op,) float."""
    out = {}
    for a, b, sign in ISOTROPY_PAIRS:
        group = derivative_group(a)
        largest = np.max(np.abs(np.array([d.values[n] for n in ALL_DERIVATIVES if derivative_group(n) == group])), axis=0)
        scale = np.maximum(np.maximum(np.abs(d.values[a]), np.abs(d.values[b])), 0.05 * largest)
        out[f"{a}~{b}"] = np.abs(d.values[a] - sign * d.values[b]) / np.where(scale > 0, scale, 1.0)
    return out


def isotropy_error(d: Derivatives) -> np.ndarray:
    """Largest symmetry-pair disagreement at each operating point, (n_op,)."""
    return np.max(np.array(list(isotropy_errors(d).values())), axis=0)


def derivatives_report(tm, band_hz: float | None = None) -> tuple[Derivatives, dict, np.ndarray]:
    """``tmflutter derivatives``: the derivatives of ``tm`` over 0–``band_hz`` (default: the band it
    was identified with; no higher than its highest frequency), their JSON form with the file's
    configuration and self-checks, and the linear fit's miss per operating point (``fit_error``)."""
    f_max = tm.frequency_hz[-1]
    if band_hz is not None and band_hz > f_max:
        raise InputError(f"--band {band_hz:g} Hz exceeds the highest identified frequency {f_max:g} Hz")
    d = tm.derivatives(band_hz)
    miss = fit_error(tm, d)
    out = d.to_dict()
    out.update({"propeller": tm.propeller, "variant": tm.variant, "blades": tm.blades, "aero_model": tm.aero_model,
                "checks": {"linearity_error": tm.linearity_error.tolist(),
                           "isotropy_error": [finite_or_none(v) for v in tm.isotropy_error],
                           "fit_error": miss.tolist(), "fit_tolerance": FIT_TOLERANCE}})
    return d, out, miss
