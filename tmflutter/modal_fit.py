"""Modal parameters from a free-decay transient: the matrix pencil method on several channels.

For samples y_c[k] = Σ_i R_ci z_i^k + noise (channels c, poles z_i = exp(p_i Δt)), the rows of
the channels' Hankel matrices span the signal space of the poles; its dominant right singular
vectors V give the poles as the eigenvalues of V₁⁺V₂ (V without its last / first row), and the
residues follow by linear least squares.  All channels share the poles, so a mode's residues
across channels are its mode shape (Hua & Sarkar, IEEE Trans. ASSP 38 (1990); the multichannel
form stacks the channels' Hankel matrices).

Numpy only, below the stages that use it: the fast identification fits its modal tails with it
(``identify.run``), the time-domain check the whirl modes of its transients (``validation.timedomain``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .conventions import root_damping_ratio, root_frequency_hz
from .errors import InputError


SINGULAR_TOLERANCE = 1e-9
MAX_GROWTH = 1e4


@dataclass(frozen=True)
class ModalFit:
    """Poles and residues fitted to a transient.

    Parameters
    ----------
    p : (m,) complex
        Continuous-time poles [1/s], one per oscillatory mode (Im p > 0) and per real pole.
    residues : (n_channels, m) complex
        Complex amplitude of each pole in each channel at the first sample (the mode shape).
    energy : (m,) float
        Share of the signal's energy carried by each pole [-].
    residual : float
        RMS of the fit's residual over the RMS of the signal [-].
    """

    p: np.ndarray
    residues: np.ndarray
    energy: np.ndarray
    residual: float

    @property
    def frequency_hz(self) -> np.ndarray:
        return root_frequency_hz(self.p)

    @property
    def damping_ratio(self) -> np.ndarray:
        """ζ = −Re p/|p| (positive = stable)."""
        return root_damping_ratio(self.p)

    def reconstruct(self, t_s: np.ndarray) -> np.ndarray:
        """The fitted signal (n_channels, n) at times ``t_s`` [s] after the first fitted sample,
        conjugate poles included."""
        t_s = np.asarray(t_s, dtype=float)
        out = np.zeros((self.residues.shape[0], len(t_s)))
        for j, p in enumerate(self.p):
            term = self.residues[:, j:j + 1] * np.exp(p * t_s)[None, :]
            out += 2.0 * term.real if p.imag > 0 else term.real
        return out


def matrix_pencil(y: np.ndarray, dt: float, order: int, pencil: int | None = None) -> ModalFit:
    """Fit ``order`` poles to the real samples ``y`` (n_channels, n) with time step ``dt`` [s].

    ``order`` counts every pole (a damped oscillation is two, a pair); ``pencil`` is the Hankel
    width L (default n/3, the choice that minimizes the noise sensitivity).  Returns the
    oscillatory poles once (Im p > 0) and the real ones, sorted by energy.
    """
    y = np.atleast_2d(np.asarray(y, dtype=float))
    n_ch, n = y.shape
    L = pencil or n // 3
    if not (order >= 1 and order < L < n - order):
        raise InputError(f"matrix pencil: need order < L < n − order (order {order}, L {L}, n {n} samples)")
    if not np.all(np.isfinite(y)):
        raise InputError("matrix pencil: the signal holds non-finite samples")
    scale = np.sqrt(np.mean(y**2, axis=1, keepdims=True))
    scale[scale == 0.0] = 1.0
    ys = y / scale
    rows = n - L
    hankel = np.concatenate([np.lib.stride_tricks.sliding_window_view(ys[c], L + 1)[:rows] for c in range(n_ch)])
    _, sigma, vt = np.linalg.svd(hankel, full_matrices=False)
    # a signal with fewer poles than asked for leaves singular values at the rounding level:
    # their poles would be arbitrary, so the order drops to the signal's
    order = max(1, min(order, int(np.sum(sigma > SINGULAR_TOLERANCE * sigma[0]))))
    v = vt[:order].T  # (L + 1, order)
    z = np.linalg.eigvals(np.linalg.pinv(v[:-1]) @ v[1:])
    # one of each conjugate pair, and the real poles (a real z < 0 is a Nyquist-rate artefact);
    # a pole that would grow by more than MAX_GROWTH over the record fits noise, not the signal
    physical = np.abs(z) ** n < MAX_GROWTH
    z = z[physical & ((z.imag > 1e-12 * np.abs(z)) | (np.abs(z.imag) <= 1e-12 * np.abs(z)) & (z.real > 0))]
    z = np.where(np.abs(z.imag) <= 1e-12 * np.abs(z), z.real + 0j, z)
    k = np.arange(n)
    basis = []
    for zi in z:
        col = zi ** k
        if zi.imag > 0:
            basis += [col.real, col.imag]
        else:
            basis.append(col.real)
    A = np.column_stack(basis)
    coef, *_ = np.linalg.lstsq(A, ys.T, rcond=None)
    fitted = A @ coef
    residues = np.empty((n_ch, len(z)), complex)
    energy = np.empty(len(z))
    i = 0
    for j, zi in enumerate(z):
        if zi.imag > 0:
            # a cos + b sin part of Re(R z^k) with R = (a − ib)/2 ... written as 2 Re(R z^k)
            residues[:, j] = 0.5 * (coef[i] - 1j * coef[i + 1])
            part = A[:, i:i + 2] @ coef[i:i + 2]
            i += 2
        else:
            residues[:, j] = coef[i]
            part = A[:, i:i + 1] @ coef[i:i + 1]
            i += 1
        energy[j] = float(np.sum(part**2))
    residual = float(np.sqrt(np.mean((fitted - ys.T) ** 2) / np.mean(ys**2)))
    energy = energy / max(energy.sum(), 1e-300)
    residues = residues * scale  # back to the channels' units
    p = np.log(z) / dt
    order_ = np.argsort(-energy)
    return ModalFit(p[order_], residues[:, order_], energy[order_], residual)


def oscillatory_modes(fit: ModalFit, f_min_hz: float, f_max_hz: float, n_modes: int) -> ModalFit:
    """The ``n_modes`` oscillatory poles of most energy with frequency in [f_min_hz, f_max_hz],
    sorted by frequency."""
    keep = np.flatnonzero((fit.p.imag > 0) & (fit.frequency_hz >= f_min_hz) & (fit.frequency_hz <= f_max_hz))
    keep = keep[np.argsort(-fit.energy[keep])][:n_modes]
    keep = keep[np.argsort(fit.frequency_hz[keep])]
    return ModalFit(fit.p[keep], fit.residues[:, keep], fit.energy[keep], fit.residual)
