"""Finite-element stick models: 3-D Euler–Bernoulli frame elements with lumped masses, and their
normal modes.  The structural half of the aircraft model (and of the Goland-wing check).

Each node has six DOFs [u_x, u_y, u_z, θ_x, θ_y, θ_z] in the model's axes.  A frame element
between two nodes carries axial (EA), torsion (GJ) and bending about its two section axes (EI_1,
EI_2); springs connect two nodes with a 6 × 6 stiffness (engine mounts); a lumped mass sits at a
node with an offset of its centre of gravity and its own inertia tensor about that centre.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from ...errors import InputError


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def frame_stiffness(length: float, EA: float, GJ: float, EI_1: float, EI_2: float) -> np.ndarray:
    """Local 12 × 12 stiffness of a frame element along its local x axis; EI_1 bends in the local
    x–y plane (about z), EI_2 in the x–z plane (about y)."""
    L = length
    k = np.zeros((12, 12))
    a, t = EA / L, GJ / L
    k[0, 0] = k[6, 6] = a
    k[0, 6] = k[6, 0] = -a
    k[3, 3] = k[9, 9] = t
    k[3, 9] = k[9, 3] = -t
    # bending in x-y (v, θz): DOFs 1, 5, 7, 11
    for (v1, r1, v2, r2), EI, sign in (((1, 5, 7, 11), EI_1, 1.0), ((2, 4, 8, 10), EI_2, -1.0)):
        c = EI / L**3
        block = c * np.array([[12, 6 * L, -12, 6 * L], [6 * L, 4 * L * L, -6 * L, 2 * L * L],
                              [-12, -6 * L, 12, -6 * L], [6 * L, 2 * L * L, -6 * L, 4 * L * L]])
        # in the x-z plane a positive rotation about y turns +x toward −z: the slope is −θy
        s = np.diag([1.0, sign, 1.0, sign])
        block = s @ block @ s
        idx = [v1, r1, v2, r2]
        k[np.ix_(idx, idx)] += block
    return k


def _rotation(axis: np.ndarray, up: np.ndarray) -> np.ndarray:
    """Rows: local x (along the element), y, z, with local z in the plane of ``up``."""
    x = axis / np.linalg.norm(axis)
    z = up - np.dot(up, x) * x
    if np.linalg.norm(z) < 1e-9:
        raise InputError("a frame element's orientation vector is parallel to the element")
    z /= np.linalg.norm(z)
    return np.vstack([x, np.cross(z, x), z])


@dataclass
class StickModel:
    """A structural stick model being assembled; ``modes`` gives its normal modes.

    Attributes
    ----------
    nodes : (n, 3) float
        Node positions [m].
    names : list of str
        Node names.
    """

    nodes: list = field(default_factory=list)
    names: list = field(default_factory=list)
    _K: list = field(default_factory=list)  # (i, j, 12×12 global) element blocks
    _M: list = field(default_factory=list)  # (i, 6×6) lumped mass blocks

    def add_node(self, name: str, position) -> int:
        if name in self.names:
            raise InputError(f"duplicate node name {name!r}")
        self.names.append(name)
        self.nodes.append(np.asarray(position, dtype=float))
        return len(self.nodes) - 1

    def index(self, name: str) -> int:
        return self.names.index(name)

    @property
    def stiffness_blocks(self) -> tuple:
        """The element and spring stiffness blocks (node a, node b, 12 × 12 global)."""
        return tuple(self._K)

    def add_beam(self, a: int, b: int, EA: float, GJ: float, EI_1: float, EI_2: float, up=(0.0, 0.0, 1.0)) -> None:
        """A frame element from node a to b; ``up`` fixes the section axes: EI_2 bends toward ``up``."""
        for name, value in (("EA", EA), ("GJ", GJ), ("EI_1", EI_1), ("EI_2", EI_2)):
            if not (np.isfinite(value) and value > 0):
                raise InputError(f"beam {self.names[a]}–{self.names[b]}: {name} must be positive")
        d = self.nodes[b] - self.nodes[a]
        L = float(np.linalg.norm(d))
        if not L > 1e-9:
            raise InputError(f"beam {self.names[a]}–{self.names[b]} has no length (its nodes coincide)")
        R = _rotation(d, np.asarray(up, dtype=float))
        T = np.kron(np.eye(4), R)
        self._K.append((a, b, T.T @ frame_stiffness(L, EA, GJ, EI_1, EI_2) @ T))

    def add_spring(self, a: int, b: int, stiffness6: np.ndarray) -> None:
        """A 6 × 6 spring between the DOFs of nodes a and b (same axes at both)."""
        k = np.asarray(stiffness6, dtype=float)
        block = np.block([[k, -k], [-k, k]])
        self._K.append((a, b, block))

    def add_mass(self, node: int, mass: float, offset=(0.0, 0.0, 0.0), inertia=None) -> None:
        """A rigid mass [kg] attached to a node, its centre of gravity at ``offset`` [m] from it and
        ``inertia`` (3 × 3) [kg m²] about that centre."""
        d = np.asarray(offset, dtype=float)
        J = np.zeros((3, 3)) if inertia is None else np.asarray(inertia, dtype=float)
        S = _skew(d)
        block = np.zeros((6, 6))
        block[:3, :3] = mass * np.eye(3)
        block[:3, 3:] = -mass * S
        block[3:, :3] = mass * S
        block[3:, 3:] = J - mass * S @ S
        point = not np.any(d) and not np.any(J)
        if not point and np.min(np.linalg.eigvalsh(block)) <= 1e-12 * max(mass, 1.0):
            raise InputError(f"mass at node {self.names[node]}: an offset or an inertia needs a full, positive "
                             "inertia tensor (a point mass has neither)")
        self._M.append((node, block))

    def matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """Assembled stiffness and mass matrices (6n × 6n)."""
        n = 6 * len(self.nodes)
        K, M = np.zeros((n, n)), np.zeros((n, n))
        for a, b, block in self._K:
            idx = np.r_[6 * a:6 * a + 6, 6 * b:6 * b + 6]
            K[np.ix_(idx, idx)] += block
        for node, block in self._M:
            idx = slice(6 * node, 6 * node + 6)
            M[idx, idx] += block
        return K, M

    def modes(self, n_modes: int, clamped=()) -> "Modes":
        """The lowest ``n_modes`` normal modes, mass-normalized (Φᵀ M Φ = I), with the given nodes
        clamped (all six DOFs).  Free-free models return their rigid-body modes first.

        DOFs without mass (a zero diagonal of M, e.g. the rotations of a node with a point mass) are
        condensed out statically — exact for them, since they carry no inertia — and recovered."""
        K, M = self.matrices()
        free = np.ones(K.shape[0], dtype=bool)
        for node in clamped:
            free[6 * node:6 * node + 6] = False
        massive = free & (np.abs(np.diag(M)) > 0.0)
        massless = free & ~massive
        Kmm, Kms, Kss = K[np.ix_(massive, massive)], K[np.ix_(massive, massless)], K[np.ix_(massless, massless)]
        recover = -np.linalg.solve(Kss, Kms.T) if massless.any() else np.zeros((0, massive.sum()))
        Kred = Kmm + Kms @ recover
        Kred = 0.5 * (Kred + Kred.T)
        w2, vec = scipy.linalg.eigh(Kred, M[np.ix_(massive, massive)], subset_by_index=[0, n_modes - 1])
        shapes = np.zeros((K.shape[0], n_modes))
        shapes[massive] = vec
        shapes[massless] = recover @ vec
        # a reproducible sign: the largest component of each shape positive
        largest = np.argmax(np.abs(shapes), axis=0)
        shapes *= np.sign(shapes[largest, np.arange(n_modes)])
        return Modes(np.sqrt(np.maximum(w2, 0.0)), shapes, np.array(self.nodes), list(self.names))


@dataclass(frozen=True)
class Modes:
    """Normal modes: circular frequencies ω [rad/s] (n_modes,), mass-normalized shapes (6n, n_modes)."""

    omega_rad_s: np.ndarray
    shapes: np.ndarray
    nodes: np.ndarray
    names: list

    def at(self, node: int) -> np.ndarray:
        """The 6 × n_modes shapes of one node."""
        return self.shapes[6 * node:6 * node + 6]
