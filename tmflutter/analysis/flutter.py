"""p-k solution of a modal model with frequency-dependent aerodynamic loads.

The flutter equation in generalized coordinates q,

    [p² M + p C + K] q = Q(iω) q,

with Q(iω) the generalized aerodynamic (here: propeller) loads per unit displacement in harmonic
motion, is solved mode by mode: for a tracked mode, Q is evaluated at the mode's current
frequency ω, split into a stiffness part Re Q and a damping part Im Q / ω (the p-k form of
Rodden and Hassig: exact at p = iω, and exact at any p for loads that are linear in the motion
and its rate), the quadratic eigenproblem is solved, the root nearest to the mode's previous root
is taken, and ω ← Im p until it stops changing.  Everything is vectorized over leading batch
dimensions (a stability map solves every support-stiffness point at once).
"""

from __future__ import annotations

from dataclasses import dataclass
import numpy as np
from scipy.interpolate import CubicSpline, PPoly

from ..conventions import root_damping_ratio, root_frequency_hz
from ..errors import InputError

# Below this frequency [rad/s] the damping part Im Q / ω is taken from the slope of Im Q at zero.
OMEGA_FLOOR = 1e-6


@dataclass(frozen=True)
class FrequencyTable:
    """Loads per unit motion tabulated on base frequencies and interpolated between them by cubic
    splines of the real and imaginary parts (natural end conditions are avoided: the spline through
    ±ω uses the symmetry H(−ω) = conj H(ω), so its slope at 0 is that of the data).

    Parameters
    ----------
    omega_rad_s : (n_freq,) float
        Base frequencies, starting at 0 [rad/s].
    values : (n_freq, ..., ...) complex
        The table.
    """

    omega_rad_s: np.ndarray
    values: np.ndarray

    def __post_init__(self):
        w = np.asarray(self.omega_rad_s)
        if w[0] != 0.0 or np.any(np.diff(w) <= 0):
            raise InputError("a frequency table must start at 0 rad/s and increase")
        scale = np.max(np.abs(self.values))
        if np.max(np.abs(self.values[0].imag)) > 1e-6 * max(scale, 1e-300):
            raise InputError("the transfer matrix is not real at 0 Hz (Im H(0) ≠ 0): not the response of a real "
                             "system")
        mirrored = np.concatenate([-w[:0:-1], w])
        vals = np.concatenate([np.conj(self.values[:0:-1]), self.values])
        object.__setattr__(self, "_re", CubicSpline(mirrored, vals.real, axis=0))
        object.__setattr__(self, "_im", CubicSpline(mirrored, vals.imag, axis=0))
        object.__setattr__(self, "_im_slope0", self._im(0.0, 1))

    @property
    def omega_max(self) -> float:
        return float(self.omega_rad_s[-1])

    def __call__(self, omega: np.ndarray) -> np.ndarray:
        """Values at frequencies ``omega`` [rad/s], shape omega.shape + entry shape."""
        omega = np.asarray(omega, dtype=float)
        if np.any(omega > self.omega_max * (1 + 1e-9)):
            raise InputError(f"frequency {np.max(omega) / (2 * np.pi):.4g} Hz is above the highest tabulated "
                             f"{self.omega_max / (2 * np.pi):.4g} Hz of the transfer matrix")
        return self._re(omega) + 1j * self._im(omega)

    def damping_part(self, omega: np.ndarray) -> np.ndarray:
        """Im Q(ω)/ω, continued by the slope of Im Q at ω → 0."""
        omega = np.asarray(omega, dtype=float)
        safe = np.maximum(omega, OMEGA_FLOOR)
        ratio = self._im(safe) / safe[(...,) + (None,) * (self.values.ndim - 1)]
        small = (omega < OMEGA_FLOOR)[(...,) + (None,) * (self.values.ndim - 1)]
        return np.where(small, self._im_slope0, ratio)

    def stiffness_part(self, omega: np.ndarray) -> np.ndarray:
        return self._re(np.asarray(omega, dtype=float))

    @classmethod
    def combination(cls, tables: "list[FrequencyTable]", weights) -> "FrequencyTable":
        """Σ w_k table_k on the tables' common frequencies: a cubic spline is linear in its data, so
        the combination's spline is the weighted sum of the tables' polynomial coefficients (no new
        spline to solve; equal to the spline of the summed values to rounding)."""
        pairs = [(float(w), t) for w, t in zip(weights, tables) if w != 0.0] or [(0.0, tables[0])]
        out = object.__new__(cls)
        object.__setattr__(out, "omega_rad_s", pairs[0][1].omega_rad_s)
        object.__setattr__(out, "values", sum(w * t.values for w, t in pairs))
        x = pairs[0][1]._re.x
        object.__setattr__(out, "_re", PPoly(sum(w * t._re.c for w, t in pairs), x, extrapolate=True))
        object.__setattr__(out, "_im", PPoly(sum(w * t._im.c for w, t in pairs), x, extrapolate=True))
        object.__setattr__(out, "_im_slope0", sum(w * t._im_slope0 for w, t in pairs))
        return out


def quadratic_eigenvalues(M: np.ndarray, C: np.ndarray, K: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Roots p and vectors q of det(p² M + p C + K) = 0 through the first-order companion form.

    M, C, K: (..., n, n).  Returns p (..., 2n) and q (..., n, 2n)."""
    n = M.shape[-1]
    Minv = np.linalg.inv(M)
    A = np.zeros(M.shape[:-2] + (2 * n, 2 * n), dtype=np.result_type(C, K, float))
    A[..., :n, n:] = np.eye(n)
    A[..., n:, :n] = -Minv @ K
    A[..., n:, n:] = -Minv @ C
    p, vec = np.linalg.eig(A)
    return p, vec[..., :n, :]


@dataclass(frozen=True)
class PKResult:
    """Converged p-k roots of the tracked modes.

    Parameters
    ----------
    p : (..., m) complex
        Roots [1/s]; frequency Im p, damping ratio −Re p/|p|.
    vectors : (..., n, m) complex
        Mode shapes in the generalized coordinates.
    iterations : (..., m) int
    converged : (..., m) bool
    """

    p: np.ndarray
    vectors: np.ndarray
    iterations: np.ndarray
    converged: np.ndarray

    @property
    def frequency_hz(self) -> np.ndarray:
        return root_frequency_hz(self.p)

    @property
    def damping_ratio(self) -> np.ndarray:
        return root_damping_ratio(self.p)


def _dynamic_matrix(M, C, K, p):
    pp = p[..., None, None]
    return pp * pp * M + pp * C + K


def _det(A: np.ndarray) -> np.ndarray:
    if A.shape[-1] == 2:  # the pylon: closed form, many times faster than LU per matrix
        return A[..., 0, 0] * A[..., 1, 1] - A[..., 0, 1] * A[..., 1, 0]
    return np.linalg.det(A)


def _null_vector(A: np.ndarray) -> np.ndarray:
    """Unit vector v with A v ≈ 0 for (nearly) singular A (..., n, n): closed form for n = 2, one
    step of inverse iteration otherwise (an SVD where that fails)."""
    if A.shape[-1] == 2:
        # from the row of larger norm: v ⟂ that row
        first = np.abs(A[..., 0, 0]) ** 2 + np.abs(A[..., 0, 1]) ** 2 >= np.abs(A[..., 1, 0]) ** 2 + np.abs(A[..., 1, 1]) ** 2
        a = np.where(first, A[..., 0, 0], A[..., 1, 0])
        b = np.where(first, A[..., 0, 1], A[..., 1, 1])
        v = np.stack([-b, a], axis=-1)
        return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-300)
    n = A.shape[-1]
    rhs = np.broadcast_to(np.linspace(1.0, 2.0, n).astype(complex), A.shape[:-1])[..., None]
    with np.errstate(all="ignore"):  # an exactly singular A (an exact root) falls to the SVD below
        try:
            v = np.linalg.solve(A, rhs)[..., 0]
        except np.linalg.LinAlgError:
            v = np.full(A.shape[:-1], np.nan, complex)
        v = v / np.linalg.norm(v, axis=-1, keepdims=True)
    bad = ~np.all(np.isfinite(v), axis=-1)
    if np.any(bad):
        v[bad] = np.linalg.svd(A[bad])[2][..., -1, :].conj()
    return v


def pk_solve(M: np.ndarray, C: np.ndarray, K: np.ndarray, loads: FrequencyTable | None,
             p_start: np.ndarray, tolerance: float = 1e-10, max_iterations: int = 60,
             pick_first: bool = True) -> PKResult:
    """Track each mode of ``p_start`` (..., m) to its p-k root.

    A mode's root is picked from a full eigensolution — the root nearest to the mode's previous one
    among those not already taken by the modes before it — at the first iteration, whenever the
    iterate is real (Newton from a real start would stay on the real axis) and when it has not
    settled after a few Newton steps; otherwise it is refined by Newton steps on
    det(p²M + pC_eff + K_eff) at the updated frequency.  The mode shape is the null vector of the
    final dynamic matrix.

    Parameters
    ----------
    M, C, K : (..., n, n)
        Mass, damping (gyroscopic terms included) and stiffness matrices.
    loads : FrequencyTable or None
        Generalized aerodynamic loads per unit displacement Q(iω) (n, n), or None for no air.
    p_start : (..., m) complex
        Starting roots (e.g. the in-vacuo ones), one per mode to track.
    tolerance : float
        Relative change of the root at which a mode counts as converged.
    pick_first : bool
        Start with an eigen-pick (False: the starts are already close roots, e.g. of the previous
        airspeed of a sweep, and Newton steps refine them directly).

    Raises
    ------
    InputError
        If a mode settles above the highest frequency of the load table.
    """
    p_start = np.asarray(p_start, dtype=complex)
    batch = np.broadcast_shapes(M.shape[:-2], C.shape[:-2], K.shape[:-2], p_start.shape[:-1])
    m, n = p_start.shape[-1], M.shape[-1]
    M = np.broadcast_to(M, batch + (n, n))
    C = np.broadcast_to(C, batch + (n, n))
    K = np.broadcast_to(K, batch + (n, n))
    p = np.broadcast_to(p_start, batch + (m,)).copy()
    vectors = np.zeros(batch + (n, m), complex)
    iterations = np.zeros(batch + (m,), dtype=int)
    converged = np.zeros(batch + (m,), dtype=bool)
    top = loads.omega_max if loads is not None else np.inf

    def effective(omega, mask=None):
        """C and K less the loads at ``omega`` (the points in ``mask`` only, if given)."""
        Cm, Km, w = (C, K, omega) if mask is None else (C[mask], K[mask], omega[mask])
        if loads is None:
            return Cm, Km
        w = np.minimum(w, top)  # evaluated in range; a mode that settles above it is refused below
        return Cm - loads.damping_part(w), Km - loads.stiffness_part(w)

    def pick(Cm, Km, near, taken, mask):
        """Eigen-pick for the points in ``mask`` (Cm, Km: theirs): nearest free root in the upper half plane."""
        roots, _ = quadratic_eigenvalues(M[mask], Cm, Km)
        distance = np.abs(roots - near[mask][..., None])
        distance = distance + np.where(roots.imag < -1e-9 * np.abs(roots), np.inf, 0.0)
        for k in range(taken.shape[-1]):  # one root per mode: block the ones the earlier modes hold
            blocked = np.argmin(np.abs(roots - taken[mask][..., k, None]), axis=-1)
            np.put_along_axis(distance, blocked[..., None], np.inf, axis=-1)
        best = np.argmin(distance, axis=-1)
        return np.take_along_axis(roots, best[..., None], axis=-1)[..., 0]

    for j in range(m):
        pj = p[..., j].copy()
        taken = p[..., :j]
        done = np.zeros(batch, dtype=bool)
        stalled = np.zeros(batch, dtype=int)
        for it in range(max_iterations):
            omega = np.abs(pj.imag)
            real = np.abs(pj.imag) <= 1e-9 * np.abs(pj)
            full = ~done & (((it == 0) & pick_first) | real | (stalled >= 8))
            new = pj.copy()
            if np.any(full):
                new[full] = pick(*effective(omega, full), pj, taken, full)
                stalled[full] = 0
            newton = ~done & ~full  # the loads evaluated only where a mode is still moving
            if np.any(newton):
                q = pj[newton]
                Mn, (Cn, Kn) = M[newton], effective(omega, newton)
                # one Newton step on the determinant per iteration (forward-difference slope): the
                # fixed point in ω and the root converge together
                h = 1e-7 * np.maximum(np.abs(q), 1.0)
                d0 = _det(_dynamic_matrix(Mn, Cn, Kn, q))
                d1 = (_det(_dynamic_matrix(Mn, Cn, Kn, q + h)) - d0) / h
                q = q - np.where(d1 != 0, d0 / np.where(d1 != 0, d1, 1.0), 0.0)
                new[newton] = np.where(q.imag < 0, q.conj(), q)
            settled = np.abs(new - pj) <= tolerance * np.maximum(np.abs(new), 1e-9)
            stalled = np.where(settled, 0, stalled + 1)
            iterations[..., j] = np.where(done, iterations[..., j], it + 1)
            done |= settled & (it > 0) & np.isfinite(new)
            pj = new
            if np.all(done):
                break
        converged[..., j] = done
        p[..., j] = pj
        Ceff, Keff = effective(np.abs(pj.imag))
        vectors[..., j] = _null_vector(_dynamic_matrix(M, Ceff, Keff, pj))
    frequency = np.abs(p.imag)
    if loads is not None and np.any(frequency > top * (1 + 1e-9)):
        raise InputError(f"a mode settles at {np.max(frequency) / (2 * np.pi):.4g} Hz, above the highest frequency "
                         f"{top / (2 * np.pi):.4g} Hz of the transfer matrix")
    return PKResult(p, vectors, iterations, converged)


class ReducedFrequencyTable:
    """Generalized aerodynamic forces Q_hh(k_red) of the lifting surfaces as a ``FrequencyTable``
    in k_red (``Q``), with the reference chord that converts ω to k_red; built once for a sweep."""

    def __init__(self, surfaces):
        self.Q = FrequencyTable(np.asarray(surfaces.k_red, dtype=float), np.asarray(surfaces.Q_hh))
        self.k_max = self.Q.omega_max
        self.c_ref = float(surfaces.c_ref)


class AerodynamicLoads:
    """The frequency-dependent generalized loads of an airspeed V for ``pk_solve``: the lifting
    surfaces' q∞ Q_hh(k_red = ω c_ref/(2V)) from a ``ReducedFrequencyTable``, plus optional
    loads in ω (the propellers).  Above the k table's last entry its last value is held
    (``clamped`` counts how often: a sign to extend the table)."""

    def __init__(self, surfaces, density_kg_m3: float, airspeed_m_s: float, extra=None):
        if surfaces is not None and not isinstance(surfaces, ReducedFrequencyTable):
            surfaces = ReducedFrequencyTable(surfaces)
        self.table = surfaces
        self.q = 0.5 * density_kg_m3 * airspeed_m_s**2
        self.V = airspeed_m_s
        self.extra = extra
        self.omega_max = np.inf
        self.clamped = 0

    def _k(self, omega):
        k = np.asarray(omega, dtype=float) * self.table.c_ref / (2.0 * self.V)
        self.clamped += int(np.count_nonzero(k > self.table.k_max))
        return np.minimum(k, self.table.k_max)

    def stiffness_part(self, omega):
        omega = np.asarray(omega, dtype=float)
        out = 0.0
        if self.table is not None and self.q > 0.0:
            out = self.q * self.table.Q.stiffness_part(self._k(omega))
        if self.extra is not None:
            out = out + self.extra.stiffness_part(np.minimum(omega, self.extra.omega_max))
        return out

    def damping_part(self, omega):
        omega = np.asarray(omega, dtype=float)
        out = 0.0
        if self.table is not None and self.q > 0.0:
            # Im Q(ω)/ω = (q c/(2V)) Im Q_hh(k)/k
            out = self.q * self.table.c_ref / (2.0 * self.V) * self.table.Q.damping_part(self._k(omega))
        if self.extra is not None:
            out = out + self.extra.damping_part(np.minimum(omega, self.extra.omega_max))
        return out


@dataclass(frozen=True)
class FlutterSweep:
    """Tracked p-k roots over airspeed.

    Parameters
    ----------
    airspeed_m_s : (n_V,) float
    p : (n_V, m) complex
        Root of each tracked mode at each speed.
    vectors : (n_V, n, m) complex
    labels : tuple of str
        Names of the tracked modes.
    clamped : (n_V,) int
        Evaluations beyond a load table's last entry at each speed.
    """

    airspeed_m_s: np.ndarray
    p: np.ndarray
    vectors: np.ndarray
    labels: tuple
    clamped: np.ndarray

    @property
    def frequency_hz(self) -> np.ndarray:
        return root_frequency_hz(self.p)

    @property
    def damping_ratio(self) -> np.ndarray:
        return root_damping_ratio(self.p)

    def shared_roots(self, tolerance: float = 1e-6) -> list[tuple[str, str, float]]:
        """Pairs of tracked modes that sit on one root at some airspeed (a mode lost by the
        tracking: its own root is missing from the sweep), with that root's frequency [Hz] where
        they first meet.  Nearly degenerate modes (0.01 % apart in vacuo) can merge this way."""
        out, seen = [], set()
        for i in range(len(self.airspeed_m_s)):
            p = self.p[i]
            close = np.abs(p[:, None] - p[None, :]) <= tolerance * np.maximum(np.abs(p)[:, None], 1.0)
            for a, b in np.argwhere(np.triu(close, 1)):
                if (a, b) not in seen:
                    seen.add((a, b))
                    out.append((self.labels[a], self.labels[b], float(root_frequency_hz(p[a]))))
        return out

    def unstable_at_start(self, tolerance: float = 1e-9) -> list[str]:
        """Labels of the modes already unstable at the lowest airspeed of the sweep, ζ < −tolerance
        (their flutter speed lies at or below it: ``flutter_point`` sees no crossing for them; the
        tolerance keeps an undamped structure's round-off from counting)."""
        return [label for label, z in zip(self.labels, self.damping_ratio[0]) if z < -tolerance]

    def flutter_point(self, modes=None):
        """(V_F [m/s], f_F [Hz], mode index) of the lowest zero crossing of damping from stable to
        unstable among ``modes`` (default all tracked), linearly interpolated; (nan, nan, None) if none."""
        zeta = self.damping_ratio
        best = (np.nan, np.nan, None)
        for j in range(zeta.shape[1]) if modes is None else modes:
            z = zeta[:, j]
            for i in range(len(z) - 1):
                if z[i] >= 0.0 > z[i + 1]:
                    s = z[i] / (z[i] - z[i + 1])
                    V = self.airspeed_m_s[i] + s * (self.airspeed_m_s[i + 1] - self.airspeed_m_s[i])
                    if np.isnan(best[0]) or V < best[0]:
                        f = self.frequency_hz[i, j] + s * (self.frequency_hz[i + 1, j] - self.frequency_hz[i, j])
                        best = (float(V), float(f), j)
                    break
        return best


def _mac(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    num = np.abs(np.einsum("...i,...i->...", a.conj(), b)) ** 2
    return num / np.maximum(np.einsum("...i,...i->...", a.conj(), a).real * np.einsum("...i,...i->...", b.conj(), b).real,
                            1e-300)


class _ScaledLoads:
    """λ × the loads: the homotopy from the structure alone (λ = 0) to the first airspeed."""

    def __init__(self, loads, scale: float):
        self.loads, self.scale, self.omega_max = loads, scale, loads.omega_max

    def stiffness_part(self, omega):
        return self.scale * self.loads.stiffness_part(omega)

    def damping_part(self, omega):
        return self.scale * self.loads.damping_part(omega)


def _track(M, C, K, loads, p_prev, vec_prev, tolerance, pick_first):
    """One continuation step: every mode from its previous root (one batch entry each), a mode
    whose shape jumped (MAC < 0.5 against ``vec_prev``) re-picked by the root of best MAC."""
    res = pk_solve(M, C, K, loads, p_prev[:, None], tolerance=tolerance, pick_first=pick_first)
    p_now, vec_now = res.p[:, 0], res.vectors[:, :, 0]
    if vec_prev is not None:
        jumped = np.flatnonzero(_mac(vec_prev, vec_now) < 0.5)
        for j in jumped:
            Ceff = C - loads.damping_part(np.abs(p_prev[j].imag)) if loads is not None else C
            Keff = K - loads.stiffness_part(np.abs(p_prev[j].imag)) if loads is not None else K
            roots, vecs = quadratic_eigenvalues(M, Ceff, Keff)
            upper = roots.imag >= 0
            score = _mac(vec_prev[j][None, :], vecs[:, upper].T)
            k = int(np.argmax(score))
            p_now[j], vec_now[j] = roots[upper][k], vecs[:, upper][:, k]
        if jumped.size and loads is not None:
            # the pick is a root at the previous frequency: converge it to the p-k root it is
            # nearest to, and keep that where the shape stays the mode's
            res = pk_solve(M, C, K, loads, p_now[jumped, None], tolerance=tolerance, pick_first=False)
            kept = _mac(vec_prev[jumped], res.vectors[:, :, 0]) >= 0.5
            p_now[jumped[kept]], vec_now[jumped[kept]] = res.p[kept, 0], res.vectors[kept, :, 0]
    return p_now, vec_now


# Continuation steps from the structure alone to the first airspeed: at 35 m/s the aerodynamic and
# gyroscopic shifts (~0.2 Hz) exceed the spacing of close modes (the two engine pitch modes, 0.1 Hz
# apart), and picking each mode's nearest root there put both on one root.
HOMOTOPY_STEPS = 16
HOMOTOPY_TOLERANCE = 1e-5


def pk_sweep(M: np.ndarray, C: np.ndarray, K: np.ndarray, loads_at, airspeeds: np.ndarray, p_start: np.ndarray,
             labels=None, tolerance: float = 1e-9, C_start: np.ndarray | None = None) -> FlutterSweep:
    """Track modes over airspeed: at every speed each mode starts from its root at the previous one
    (all modes solved at once, one batch entry each) and is checked by eigenvector correlation
    (MAC) against its previous shape; a mode whose shape jumped (MAC < 0.5) is re-picked from a full
    eigensolution by the root of best MAC.  The first speed is reached by continuation from the
    structure alone (damping ``C_start``, no air) with the loads and C − C_start ramped in
    ``HOMOTOPY_STEPS`` steps, so that every mode keeps its own root.

    Parameters
    ----------
    M, C, K : (n, n)
        Modal mass, damping (gyroscopic included) and stiffness.
    loads_at : callable
        ``loads_at(V)`` → the generalized aerodynamic loads at airspeed V (e.g. ``AerodynamicLoads``).
    airspeeds : (n_V,) float
    p_start : (m,) complex
        Roots at the first speed's start (the in-vacuo ones, i ω).
    C_start : (n, n), optional
        Damping of the structure alone, whose roots ``p_start`` approximates (default: C).
    """
    airspeeds = np.asarray(airspeeds, dtype=float)
    m, n = len(p_start), M.shape[0]
    C0 = C if C_start is None else C_start
    p_prev, vec_prev = _track(M, C0, K, None, np.asarray(p_start, dtype=complex), None, tolerance, True)
    first = loads_at(airspeeds[0])
    for k in range(1, HOMOTOPY_STEPS + 1):
        lam = k / HOMOTOPY_STEPS
        # the steps before the last only carry each mode to the next: a loose tolerance suffices
        p_prev, vec_prev = _track(M, C0 + lam * (C - C0), K, _ScaledLoads(first, lam), p_prev, vec_prev,
                                  tolerance if k == HOMOTOPY_STEPS else max(tolerance, HOMOTOPY_TOLERANCE), False)
    P = np.zeros((len(airspeeds), m), complex)
    V_all = np.zeros((len(airspeeds), n, m), complex)
    clamped = np.zeros(len(airspeeds), dtype=int)
    for i, V in enumerate(airspeeds):
        loads = first if i == 0 else loads_at(V)
        p_now, vec_now = _track(M, C, K, loads, p_prev, vec_prev, tolerance, False)
        P[i], V_all[i] = p_now, vec_now.T
        clamped[i] = getattr(loads, "clamped", 0)
        p_prev, vec_prev = p_now, vec_now
    return FlutterSweep(airspeeds, P, V_all, tuple(labels or [f"mode {j + 1}" for j in range(m)]), clamped)


# The refined sweep (docs/theory.md#aircraft-flutter): every REFINE_STRIDE-th speed of the grid first; then, at the grid's
# own speeds, every interval where a mode's damping changes sign or may reach zero in between by the
# curvature of its neighbours (the chord of a smooth curve misses it by ~ h² ζ''/8; a factor of four
# of margin), or where its shape turns (MAC < REFINE_MAC between the interval's ends).  A dip (or
# hump) narrower than the coarse step that its neighbours do not show is missed — as one narrower
# than the grid's step is by the full sweep.
REFINE_STRIDE = 5
REFINE_MAC = 0.9


def refine_intervals(V: np.ndarray, zeta: np.ndarray, mac: np.ndarray) -> np.ndarray:
    """Which intervals of a coarse sweep to fill in: ``V`` (n_coarse,) the coarse speeds (any
    spacing), ``zeta`` (n_coarse, m) the damping ratios there, ``mac`` (n_coarse − 1, m) each mode's
    shape correlation across each interval.  Returns (n_coarse − 1,) bool."""
    V = np.asarray(V, dtype=float)
    h = np.diff(V)[:, None]
    lo, hi = np.minimum(zeta[:-1], zeta[1:]), np.maximum(zeta[:-1], zeta[1:])
    crossing = (zeta[:-1] >= 0.0) != (zeta[1:] >= 0.0)
    curvature = np.zeros_like(lo)  # |ζ''| from the divided differences at either end of each interval
    if len(zeta) >= 3:
        slope = np.diff(zeta, axis=0) / h
        second = np.abs(2.0 * np.diff(slope, axis=0) / (h[1:] + h[:-1]))
        curvature[:-1] = second
        curvature[1:] = np.maximum(curvature[1:], second)
    margin = 0.5 * h**2 * curvature  # four times the chord's miss h² |ζ''| / 8
    may_reach_zero = (lo - margin < 0.0) & (hi + margin >= 0.0)
    return np.any(crossing | may_reach_zero | (mac < REFINE_MAC), axis=1)


def pk_sweep_refined(M: np.ndarray, C: np.ndarray, K: np.ndarray, loads_at, airspeeds: np.ndarray,
                     p_start: np.ndarray, labels=None, tolerance: float = 1e-9, C_start: np.ndarray | None = None,
                     keep: np.ndarray | None = None, stride: int = REFINE_STRIDE) -> FlutterSweep:
    """``pk_sweep`` over the grid ``airspeeds`` solved only where it matters for the flutter point:
    at every ``stride``-th speed, the last and those in ``keep``, and at every grid speed of the
    intervals ``refine_intervals`` marks, tracked on from the interval's first root.  The flutter
    point interpolates between the same grid speeds as the full sweep's, so it is the same.  If a
    mode tracked through an interval's grid speeds does not arrive at the coarse sweep's root at the
    interval's end (the coarse step lost it), the whole grid is swept.  Returns the sweep at the
    speeds solved."""
    airspeeds = np.asarray(airspeeds, dtype=float)
    n_V = len(airspeeds)
    chosen = set(range(0, n_V, max(1, stride))) | {n_V - 1}
    if keep is not None:
        chosen |= {int(i) for i in np.flatnonzero(np.isin(airspeeds, np.asarray(keep, float)))}
    coarse_idx = np.array(sorted(chosen))
    if len(coarse_idx) == n_V:
        return pk_sweep(M, C, K, loads_at, airspeeds, p_start, labels, tolerance, C_start)
    coarse = pk_sweep(M, C, K, loads_at, airspeeds[coarse_idx], p_start, labels, tolerance, C_start)
    vec = np.swapaxes(coarse.vectors, 1, 2)  # (n_coarse, m, n)
    mac = _mac(vec[:-1], vec[1:])
    P = {int(i): coarse.p[k] for k, i in enumerate(coarse_idx)}
    W = {int(i): coarse.vectors[k] for k, i in enumerate(coarse_idx)}
    clamped = {int(i): int(coarse.clamped[k]) for k, i in enumerate(coarse_idx)}
    for k in np.flatnonzero(refine_intervals(coarse.airspeed_m_s, coarse.damping_ratio, mac)):
        a, b = int(coarse_idx[k]), int(coarse_idx[k + 1])
        p_prev, vec_prev = coarse.p[k], coarse.vectors[k].T
        for i in range(a + 1, b + 1):
            loads = loads_at(airspeeds[i])
            p_prev, vec_prev = _track(M, C, K, loads, p_prev, vec_prev, tolerance, False)
            if i < b:
                P[i], W[i], clamped[i] = p_prev, vec_prev.T, getattr(loads, "clamped", 0)
        if np.any(np.abs(p_prev - coarse.p[k + 1]) > 1e-6 * np.maximum(np.abs(coarse.p[k + 1]), 1.0)):
            return pk_sweep(M, C, K, loads_at, airspeeds, p_start, labels, tolerance, C_start)
    idx = sorted(P)
    return FlutterSweep(airspeeds[idx], np.array([P[i] for i in idx]), np.array([W[i] for i in idx]),
                        coarse.labels, np.array([clamped[i] for i in idx]))
