"""The Goland wing (Goland 1945, J. Appl. Mech. 12, A197): a uniform cantilever of 6.096 m semi-span
and 1.8288 m chord, elastic axis at 33 % and centre of gravity at 43 % chord, 35.71 kg/m,
8.64 kg m about the centre of gravity, EI = 9.77e6 N m², GJ = 0.987e6 N m².  Goland's flutter
solution at sea level: 137.2 m/s (450 ft/s) at 70.7 rad/s.  Built here from the project's FE,
doublet-lattice and spline modules, the wing root a plane of symmetry (the wall)."""

import numpy as np

from tmflutter.analysis.aircraft import dlm
from tmflutter.analysis.aircraft.fem import StickModel

SEMI_SPAN, CHORD = 6.096, 1.8288
EI, GJ, MASS, INERTIA_CG = 9.77e6, 0.987e6, 35.71, 8.64
FLUTTER_SPEED, FLUTTER_OMEGA = 137.2, 70.7
K_RED = np.array([0.0, 0.02, 0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.7, 1.0, 1.5, 2.0, 3.0, 4.5, 6.0])


def goland(n_elements=24, n_modes=6, n_span=16, n_chord=8):
    """Modal model (ω [rad/s], shapes by node) and generalized aerodynamics of the Goland wing."""
    model = StickModel()
    x_ea = 0.33 * CHORD
    ys = np.linspace(0.0, SEMI_SPAN, n_elements + 1)
    for i, y in enumerate(ys):
        model.add_node(f"w{i}", (x_ea, y, 0.0))
    for i in range(n_elements):
        model.add_beam(i, i + 1, EA=1e12, GJ=GJ, EI_1=1e3 * EI, EI_2=EI)
    for i in range(len(ys)):
        w = SEMI_SPAN / n_elements * (0.5 if i in (0, n_elements) else 1.0)
        # the strip's own inertia: 8.64 kg m about the span axis and the vertical (chordwise spread),
        # a little about the chord axis
        inertia = np.diag([MASS * w * (0.02 * CHORD) ** 2, INERTIA_CG * w, INERTIA_CG * w])
        model.add_mass(i, MASS * w, offset=(0.1 * CHORD, 0.0, 0.0), inertia=inertia)
    modes = model.modes(n_modes, clamped=[0])
    positions = {name: modes.nodes[k] for k, name in enumerate(modes.names)}
    shapes = {name: modes.at(k) for k, name in enumerate(modes.names)}
    surface = dlm.Surface("wing", (0.0, 0.0, 0.0), (0.0, SEMI_SPAN, 0.0), CHORD, CHORD, n_span, n_chord,
                          tuple(modes.names))
    aero = dlm.generalized_aerodynamics([surface], positions, shapes, 0.0, K_RED, CHORD, xz_symmetry=True)
    return modes, aero
