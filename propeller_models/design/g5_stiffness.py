"""Choose G5's stiffness tables (SPEC §4) with the finite-element beam of tmflutter.validation.beam.

    python propeller_models/design/g5_stiffness.py

EI_oop, EI_ip = 4 EI_oop and GJ taper with chord⁴ (constant thickness ratio) and are tabulated at
seven stations; their scales are solved so that the blade clamped at its root has its first
out-of-plane bending mode at 62 Hz and its first torsion mode at 180 Hz.  Prints the TOML lines.
"""

from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from tmflutter.inputs.propeller import Distribution, load_propeller
from tmflutter.model.mjmodel import section_gyration_m
from tmflutter.validation.beam import bending_frequencies_hz, torsion_frequencies_hz

F_OOP_HZ, F_TORSION_HZ = 62.0, 180.0

prop, _ = load_propeller(Path(__file__).resolve().parents[1] / "g5.toml")
blade = prop.blade
r = np.linspace(blade.root_radius_m, prop.radius_m, 7)
shape = (blade.chord_m(r) / blade.chord_m(blade.root_radius_m)) ** 4
mass = blade.mass_per_length_kg_m
polar = lambda x: mass(x) * sum(k**2 for k in section_gyration_m(prop, x))  # noqa: E731  polar mass moment


def table(scale):
    return Distribution(tuple(r), tuple(scale * shape))


ei = brentq(lambda x: bending_frequencies_hz(r[0], r[-1], table(x), mass, 1)[0] - F_OOP_HZ, 1e2, 1e7, xtol=1e-9)
gj = brentq(lambda x: torsion_frequencies_hz(r[0], r[-1], table(x), polar, 1)[0] - F_TORSION_HZ, 1e0, 1e7, xtol=1e-9)
stations = ", ".join(f"{x:g}" for x in r)
print(f"EI_oop_N_m2 = {{ r_m = [{stations}], values = [{', '.join(f'{v:.1f}' for v in ei * shape)}] }}")
print(f"EI_ip_N_m2 = {{ r_m = [{stations}], values = [{', '.join(f'{v:.1f}' for v in 4 * ei * shape)}] }}")
print(f"GJ_N_m2 = {{ r_m = [{stations}], values = [{', '.join(f'{v:.2f}' for v in gj * shape)}] }}")
print(f"# first bending (oop) {bending_frequencies_hz(r[0], r[-1], table(ei), mass, 3)} Hz, "
      f"torsion {torsion_frequencies_hz(r[0], r[-1], table(gj), polar, 2)} Hz")
