"""Choose a propeller's stiffness tables with the finite-element beam of tmflutter.validation.beam.

    python propeller_models/design/stiffness.py PROPELLER.toml F_OOP_HZ F_TORSION_HZ

EI_oop, EI_ip = 4 EI_oop and GJ taper with chord⁴ (constant thickness ratio) and are tabulated at
seven stations; their scales are solved so that the blade clamped at its root has its first
out-of-plane bending mode at F_OOP_HZ and its first torsion mode at F_TORSION_HZ.  Prints the TOML
lines of the [blade.elastic] table.  G5's (docs/models.md#g5-the-reference-propeller): ``g5.toml 62 180``.
"""

import sys
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from tmflutter.inputs.propeller import Distribution, load_propeller
from tmflutter.model.mjmodel import section_gyration_m
from tmflutter.validation.beam import bending_frequencies_hz, torsion_frequencies_hz


def design(path, f_oop_hz: float, f_torsion_hz: float) -> list[str]:
    prop, _ = load_propeller(path)
    blade = prop.blade
    r = np.linspace(blade.root_radius_m, prop.radius_m, 7)
    shape = (blade.chord_m(r) / blade.chord_m(blade.root_radius_m)) ** 4
    mass = blade.mass_per_length_kg_m
    polar = lambda x: mass(x) * sum(k**2 for k in section_gyration_m(prop, x))  # noqa: E731  polar mass moment

    def table(scale):
        return Distribution(tuple(r), tuple(scale * shape))

    ei = brentq(lambda x: bending_frequencies_hz(r[0], r[-1], table(x), mass, 1)[0] - f_oop_hz, 1e-2, 1e9, xtol=1e-12)
    gj = brentq(lambda x: torsion_frequencies_hz(r[0], r[-1], table(x), polar, 1)[0] - f_torsion_hz, 1e-3, 1e9,
                xtol=1e-12)
    stations = ", ".join(f"{x:g}" for x in r)

    def values(v, digits):
        return ", ".join(f"{x:.{digits}g}" for x in v)
    return [f"EI_oop_N_m2 = {{ r_m = [{stations}], values = [{values(ei * shape, 7)}] }}",
            f"EI_ip_N_m2 = {{ r_m = [{stations}], values = [{values(4 * ei * shape, 7)}] }}",
            f"GJ_N_m2 = {{ r_m = [{stations}], values = [{values(gj * shape, 6)}] }}",
            f"# first bending (oop) {bending_frequencies_hz(r[0], r[-1], table(ei), mass, 3)} Hz, "
            f"torsion {torsion_frequencies_hz(r[0], r[-1], table(gj), polar, 2)} Hz"]


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__.split("\n\n")[1].strip())
    print("\n".join(design(Path(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3]))))
