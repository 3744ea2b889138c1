"""A user's modal model as tmflutter's aircraft (docs/exchange.md): the generalized matrices and forces of a
Nastran OUTPUT4 file, converted to SI once, turned into mass-normalized modes, with the hub shapes
in the hub frame and the rotors' gyroscopic coupling.

The modes of the file are kept as they are when M and K are diagonal (each scaled to unit mass: the
file's order, labels and signs survive); otherwise the generalized eigenproblem K φ = ω² M φ gives
mass-normalized combinations of them, in increasing frequency.  A damping matrix that is not
diagonal in those modes stays a full matrix (``AircraftModel.damping_matrix``).  The rotors' mass and
inertia must be in the user's model; only their spin (σ I_x Ω of the propeller) is added.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import eigh

from ...aircraft_model import RIGID_BODY_HZ, AircraftModel
from ...conventions import angular_momentum
from ...errors import InputError
from ...inputs.modal_model import ModalModelSpec, read_shapes_csv
from ...io.loads_kernel import read_loads_kernel_model
from ...io.output4 import read_output4
from .build import gyroscopic_matrix

DIAGONAL_TOLERANCE = 1e-12
# Q_hh at k = 0 is the steady aerodynamics: real.  An imaginary part above this share of the block's
# largest entry is more than the rounding of a complex solver's steady solution (1e-16 in double, 1e-7 in
# single precision): a damping part where there can be none, a block or table out of order.  Below it, it
# is rounding, and dropped.
STEADY_IMAGINARY_TOLERANCE = 1e-6


def _matrix(mats: dict, name: str, file) -> np.ndarray:
    if name not in mats:
        raise InputError(f"matrix {name!r} is not in {file.name} (it holds {', '.join(sorted(mats))})")
    return mats[name]


def _real_square(A: np.ndarray, name: str, n: int | None) -> np.ndarray:
    if np.iscomplexobj(A):
        if np.max(np.abs(A.imag), initial=0.0) > 0.0:
            raise InputError(f"matrix {name} must be real")
        A = A.real
    if A.shape[0] != A.shape[1] or (n is not None and A.shape[0] != n):
        want = f"{n} × {n}" if n is not None else "square"
        raise InputError(f"matrix {name} is {A.shape[0]} × {A.shape[1]}, the sizes disagree (need {want})")
    return np.asarray(A, float)


def _steady_block_real(Q: np.ndarray, k: np.ndarray, what: str) -> np.ndarray:
    """Q (n_k, n, n) with its k = 0 block made real, or an ``InputError`` naming ``what`` if that block
    has an imaginary part (``STEADY_IMAGINARY_TOLERANCE``)."""
    if len(k) == 0 or k[0] != 0.0:
        return Q  # (refused by the aircraft model: the table must start at k = 0)
    largest, imaginary = np.max(np.abs(Q[0]), initial=0.0), np.max(np.abs(Q[0].imag), initial=0.0)
    if imaginary > STEADY_IMAGINARY_TOLERANCE * largest:
        raise InputError(f"{what}: Q_hh at k = 0 has an imaginary part ({imaginary / largest:.2g} of its largest "
                         "entry): a reduced frequency 0 is steady and has no damping part (check the matrix and the "
                         "order of the reduced frequencies)")
    Q = Q.copy()
    Q[0] = Q[0].real
    return Q


def _is_diagonal(A: np.ndarray) -> bool:
    off = A - np.diag(A.diagonal())
    return np.max(np.abs(off), initial=0.0) <= DIAGONAL_TOLERANCE * max(np.max(np.abs(A)), 1e-300)


def modal_basis(M: np.ndarray, K: np.ndarray) -> np.ndarray:
    """Φ with Φᵀ M Φ = I and Φᵀ K Φ diagonal: the file's modes scaled where M and K are diagonal,
    else the generalized eigenvectors in increasing frequency."""
    if np.any(~np.isfinite(M)) or np.any(~np.isfinite(K)):
        raise InputError("the mass and stiffness matrices must hold finite numbers")
    if np.max(np.abs(M - M.T)) > 1e-9 * np.max(np.abs(M)) or np.max(np.abs(K - K.T)) > 1e-9 * max(np.max(np.abs(K)), 1e-300):
        raise InputError("the generalized mass and stiffness matrices must be symmetric")
    if _is_diagonal(M) and _is_diagonal(K):
        m = M.diagonal()
        if np.any(m <= 0.0):
            raise InputError("the generalized mass must be positive (a mode has zero or negative mass)")
        return np.diag(1.0 / np.sqrt(m))
    try:
        _, Phi = eigh(K, M)
    except np.linalg.LinAlgError:
        raise InputError("the generalized mass matrix is not positive definite") from None
    return Phi


def _hub_rows(spec: ModalModelSpec, n: int) -> dict:
    """Grid → (6, n) shapes in model axes, in the file's units."""
    if spec.shapes_matrix is None:
        rows, n_csv = read_shapes_csv(spec.shapes_file)
        if n_csv != n:
            raise InputError(f"{spec.shapes_file.name} holds {n_csv} modes, the matrices {n}")
        return rows
    mats = read_output4(spec.shapes_file)
    phi = _matrix(mats, spec.shapes_matrix, spec.shapes_file)
    if np.iscomplexobj(phi):
        phi = phi.real
    if phi.shape != (6 * len(spec.grids), n):
        raise InputError(f"matrix {spec.shapes_matrix} is {phi.shape[0]} × {phi.shape[1]}; six rows per grid of "
                         f"{list(spec.grids)} and {n} modes need {6 * len(spec.grids)} × {n}")
    return {g: phi[6 * i:6 * i + 6] for i, g in enumerate(spec.grids)}


def _from_output4(spec: ModalModelSpec):
    """M, K, D (or None), Q (n_k, n, n), k, c_ref, grid shapes of an OUTPUT4 model, in SI."""
    mats = read_output4(spec.matrices_file)
    L, mass = spec.length_m, spec.mass_kg
    M = _real_square(_matrix(mats, spec.mass, spec.matrices_file), spec.mass, None)
    n = M.shape[0]
    K = _real_square(_matrix(mats, spec.stiffness, spec.matrices_file), spec.stiffness, n)
    D = (None if spec.damping is None
         else _real_square(_matrix(mats, spec.damping, spec.matrices_file), spec.damping, n))
    Q = np.asarray(_matrix(mats, spec.aerodynamics, spec.matrices_file), complex)
    k = np.asarray(spec.reduced_frequencies, float)
    if Q.shape != (n, n * len(k)):
        raise InputError(f"matrix {spec.aerodynamics} is {Q.shape[0]} × {Q.shape[1]}; {n} modes at {len(k)} reduced "
                         f"frequencies need {n} × {n * len(k)} (the sizes disagree)")
    # SI once: generalized mass, stiffness and damping in mass × length², Q_hh per unit dynamic
    # pressure in length³, translations of the shapes in length
    scale = mass * L**2
    grids = {g: np.vstack([rows[:3] * L, rows[3:]]) for g, rows in _hub_rows(spec, n).items()}
    Q = _steady_block_real(Q.reshape(n, len(k), n).transpose(1, 0, 2), k, f"matrix {spec.aerodynamics}")
    return (M * scale, K * scale, None if D is None else D * scale, Q * L**3, k, spec.reference_chord * L, grids)


def _from_loads_kernel(spec: ModalModelSpec):
    """The same of a Loads Kernel model file: Q_hh(k) = Φ_lhᵀ Nᵀ A Q_jj(k) [D_1 + i k/(c_ref/2) D_2]
    with D_1 = N R Φ_jh and D_2 = −N Φ_jh (Loads Kernel's own assembly, and ours in ``dlm``)."""
    lk = read_loads_kernel_model(spec.matrices_file, spec.lk_mass, spec.lk_aero)
    M = _real_square(lk["Mhh"], "Mhh", None)
    n = M.shape[0]
    K, D = _real_square(lk["Khh"], "Khh", n), _real_square(lk["Dhh"], "Dhh", n)
    k = np.asarray(lk["k_red"], float).ravel()
    Qjj = np.asarray(lk["Qjj_unsteady"], complex)
    N, A, R = (np.asarray(lk[name], float) for name in ("Nmat", "Amat", "Rmat"))
    PHIjh, PHIlh = np.asarray(lk["PHIjh"], float), np.asarray(lk["PHIlh"], float)
    nj = N.shape[0]
    shapes_ok = (Qjj.shape == (len(k), nj, nj) and N.shape == (nj, 6 * nj) and A.shape == (nj, nj)
                 and R.shape == (6 * nj, 6 * nj) and PHIjh.shape == (6 * nj, n) and PHIlh.shape == (6 * nj, n))
    if not shapes_ok:
        raise InputError(f"{spec.matrices_file.name}: the aerodynamic matrices' sizes disagree with each other or with "
                         f"the {n} modes (Qjj {Qjj.shape}, Nmat {N.shape}, PHIjh {PHIjh.shape})")
    c = lk["c_ref"]
    if len(k) < 2 or k[0] != 0.0:
        raise InputError(f"{spec.matrices_file.name}: aerodynamic case {lk['aero_key']!r} starts at k_red = {k[0]:g}; "
                         "tmflutter needs Q_hh at k = 0 too (compute the AICs at k_red = 0)")
    D1, D2 = N @ R @ PHIjh, -N @ PHIjh
    force = PHIlh.T @ N.T @ A
    Q = np.array([force @ Qk @ (D1 + 1j * kk / (0.5 * c) * D2) for Qk, kk in zip(Qjj, k)])
    Q = _steady_block_real(Q, k, f"{spec.matrices_file.name}, aerodynamic case {lk['aero_key']!r}")
    phi = np.asarray(lk["PHIh_strc"], float)
    ids, sets = np.asarray(lk["ID"]).ravel().astype(int), np.asarray(lk["set"]).astype(int)
    if phi.shape[0] != n or sets.shape != (len(ids), 6) or sets.max(initial=0) >= phi.shape[1]:
        raise InputError(f"{spec.matrices_file.name}: PHIh_strc {phi.shape} does not fit the {n} modes and the "
                         f"structural grid's {len(ids)} points")
    grids = {int(g): phi[:, sets[i]].T for i, g in enumerate(ids)}
    return M, K, D, Q, k, c, grids


def import_modal_model(spec: ModalModelSpec, rotor: dict, toml_text: str | None = None) -> AircraftModel:
    """The aircraft model of ``spec`` with the spin of ``rotor`` (``rotor_properties`` items; its
    ``rotation`` unless the spec names one)."""
    M, K, D, Q, k, chord, grids = (_from_loads_kernel(spec) if spec.source == "loads-kernel" else _from_output4(spec))
    n = M.shape[0]
    Phi = modal_basis(M, K)
    omega2 = np.diag(Phi.T @ K @ Phi).copy()
    omega = np.sqrt(np.clip(omega2, 0.0, None))
    freq = omega / (2 * math.pi)
    rigid = freq < RIGID_BODY_HZ
    if np.all(rigid):
        raise InputError("the model has no elastic mode (every frequency is below 0.05 Hz)")
    Q_gen = np.einsum("ia,kij,jb->kab", Phi, Q, Phi)
    if D is not None:
        Dm = Phi.T @ D @ Phi
        zeta = np.where(rigid, 0.0, Dm.diagonal() / np.where(omega > 0.0, 2 * omega, 1.0))
        # a diagonal damping without rigid-body terms is all in ζ; anything else stays a matrix
        plain = _is_diagonal(Dm) and not np.any(Dm.diagonal()[rigid])
        damping_matrix = None if plain else Dm
    else:
        zeta, damping_matrix = np.where(rigid, 0.0, spec.modal_damping_ratio), None
    shapes = []
    for hub in spec.hubs:
        if hub.grid not in grids:
            shown = sorted(grids)[:10]
            raise InputError(f"hub {hub.name}: grid {hub.grid} is not in the shapes (they hold {shown}"
                             f"{' …' if len(grids) > 10 else ''})")
        rows = np.array(grids[hub.grid], float)
        C = hub.axes
        shapes.append(np.vstack([C @ rows[:3], C @ rows[3:]]) @ Phi)
    hub_shapes = np.array(shapes)
    labels = spec.labels
    if labels is None:
        labels = tuple(f"rigid {i + 1}" if r else f"mode {i + 1}" for i, r in enumerate(rigid))
    elif len(labels) != n:
        raise InputError(f"{len(labels)} mode labels for {n} modes")
    elif not _is_diagonal(M) or not _is_diagonal(K):
        raise InputError("mode labels need diagonal mass and stiffness matrices (coupled ones are re-solved into "
                         "new modes): drop [modes] labels")
    rotation = spec.rotation or rotor["rotation"]
    h = angular_momentum(rotation, rotor["polar_inertia_kg_m2"], rotor["rotor_speed_rad_s"])
    return AircraftModel(spec.name, freq, tuple(labels), rigid, zeta, k, Q_gen, chord, spec.mach,
                         tuple(hub.name for hub in spec.hubs), hub_shapes, gyroscopic_matrix(hub_shapes, h), h,
                         toml_text or "", damping_matrix)
