"""The aircraft chain's pieces: FE stick model, doublet lattice + spline, p-k over airspeed —
against beam theory, the Goland wing and DLR's Loads Kernel."""

import math

import numpy as np
import pytest

from tmflutter.analysis.aircraft.fem import StickModel
from tmflutter.analysis.flutter import AerodynamicLoads, FrequencyTable, ReducedFrequencyTable, pk_sweep

from support.references import goland
from support.references.loads_kernel import loads_kernel_pk


def cantilever(n, rotary=1e-3):
    """A uniform beam along y; ``rotary`` [kg m²/m] is the strip inertia about the bending axes (a
    Rayleigh-beam effect: Euler–Bernoulli theory has none)."""
    model = StickModel()
    L, EI, GJ, m, I = 6.0, 2e6, 5e5, 30.0, 5.0
    for i, y in enumerate(np.linspace(0, L, n + 1)):
        model.add_node(f"n{i}", (0.0, y, 0.0))
    for i in range(n):
        model.add_beam(i, i + 1, EA=1e9, GJ=GJ, EI_1=50 * EI, EI_2=EI)
    for i in range(n + 1):
        w = L / n * (0.5 if i in (0, n) else 1.0)
        model.add_mass(i, m * w, inertia=np.diag([rotary * w, I * w, rotary * w]))
    bending = 1.8751041**2 * math.sqrt(EI / (m * L**4))
    torsion = math.pi / (2 * L) * math.sqrt(GJ / I)
    return model, bending, torsion


def test_cantilever_frame_model_converges_to_beam_theory():
    model, bending, torsion = cantilever(40)
    modes = model.modes(8, clamped=[0])
    w = modes.omega_rad_s
    assert np.min(np.abs(w / bending - 1)) < 5e-4
    assert np.min(np.abs(w / torsion - 1)) < 5e-4
    K, M = model.matrices()
    np.testing.assert_allclose(modes.shapes.T @ M @ modes.shapes, np.eye(8), atol=1e-9)
    np.testing.assert_allclose(modes.shapes.T @ K @ modes.shapes, np.diag(w**2), rtol=1e-8, atol=1e-6 * w.max()**2)


def test_free_free_model_has_six_rigid_body_modes():
    # (realistic strip inertias: tiny ones make K/M ill-conditioned and the zero roots noisy)
    model, bending, _ = cantilever(20, rotary=0.5)
    modes = model.modes(8)
    assert np.all(modes.omega_rad_s[:6] < 1e-3 * bending)
    assert modes.omega_rad_s[6] > 0.5 * bending


@pytest.fixture(scope="module")
def wing():
    return goland.goland()


def _sweep(wing, speeds, extra=None):
    modes, aero = wing
    n = len(modes.omega_rad_s)
    return pk_sweep(np.eye(n), np.zeros((n, n)), np.diag(modes.omega_rad_s**2),
                    lambda V: AerodynamicLoads(aero, 1.225, V, extra), speeds, 1j * modes.omega_rad_s)


def test_goland_wing_flutter(wing):
    """Doublet lattice + spline + p-k reproduce Goland's 137.2 m/s, 70.7 rad/s to 3 %
    (measured: 137.7 m/s, 70.1 rad/s)."""
    sweep = _sweep(wing, np.arange(60.0, 180.0, 1.0))
    V_F, f_F, mode = sweep.flutter_point()
    assert V_F == pytest.approx(goland.FLUTTER_SPEED, rel=0.03)
    assert 2 * math.pi * f_F == pytest.approx(goland.FLUTTER_OMEGA, rel=0.03)
    assert mode == 1  # the torsion-like mode goes unstable, as in Goland's solution


def test_zero_airspeed_gives_the_in_vacuo_modes(wing):
    """The same with a propeller whose H is exactly zero."""
    modes, _ = wing
    sweep = _sweep(wing, np.array([0.0, 1e-6]))
    np.testing.assert_allclose(sweep.frequency_hz[0] * 2 * math.pi, modes.omega_rad_s, rtol=1e-10)
    assert np.max(np.abs(sweep.damping_ratio[0])) < 1e-12


def test_zero_propeller_term_changes_nothing(wing):
    """An exactly zero propeller term leaves the sweep unchanged to 1e-10."""
    modes, _ = wing
    n = len(modes.omega_rad_s)
    zero = FrequencyTable(np.linspace(0, 2 * math.pi * 60, 121), np.zeros((121, n, n), complex))
    speeds = np.arange(60.0, 160.0, 5.0)
    a, b = _sweep(wing, speeds), _sweep(wing, speeds, extra=zero)
    assert np.max(np.abs(a.p - b.p)) <= 1e-10 * np.max(np.abs(a.p))


def test_against_loads_kernel(wing):
    """On the Goland wing: the project's p-k and Loads Kernel's PKMethodRodden on the
    same M, D, K and Q_hh agree on every tracked mode's frequency to 0.5 % and damping to 0.005
    over the speed range, and on the flutter speed to 0.5 %.  Loads Kernel interpolates Q_hh
    linearly in k: the k table is refined 8× by our spline for both, so both see the same loads.
    The sweep starts at 90 m/s, where every mode's reduced frequency lies inside the table (the two
    codes continue a table differently: Loads Kernel extrapolates, we hold the last value)."""
    modes, aero = wing
    n = len(modes.omega_rad_s)
    M, D, K = np.eye(n), np.zeros((n, n)), np.diag(modes.omega_rad_s**2)
    speeds = np.arange(90.0, 170.0, 2.0)
    fine = np.linspace(aero.k_red[1], aero.k_red[-1], 8 * len(aero.k_red))
    table = ReducedFrequencyTable(aero)
    Q_fine = table.Q(fine)
    lk = loads_kernel_pk(M, D, K, fine, Q_fine, aero.c_ref, 1.225, speeds)
    ours = _sweep(wing, speeds)
    lk_f = lk["freqs"]  # (n_V, n_modes)
    lk_g = -lk["damping"]  # Loads Kernel's 'damping' is Re p/|p|
    for j in range(n):
        k = int(np.argmin(np.abs(lk_f[0] - ours.frequency_hz[0, j])))
        np.testing.assert_allclose(ours.frequency_hz[:, j], lk_f[:, k], rtol=5e-3)
        np.testing.assert_allclose(ours.damping_ratio[:, j], lk_g[:, k], atol=5e-3)
    zeta = lk_g
    crossings = [speeds[i] + zeta[i, j] / (zeta[i, j] - zeta[i + 1, j]) * (speeds[i + 1] - speeds[i])
                 for j in range(n) for i in range(len(speeds) - 1) if zeta[i, j] >= 0 > zeta[i + 1, j]]
    assert ours.flutter_point()[0] == pytest.approx(min(crossings), rel=5e-3)
