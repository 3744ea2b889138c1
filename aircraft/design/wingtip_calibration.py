"""Calibrate the semi-span wing of aircraft/wingtip_semispan.toml to the modes of docs/models.md#the-wingtip-propeller-on-a-semi-span-wing.

    python aircraft/design/wingtip_calibration.py

Keeps the file's geometry, nacelle and mounts, the wing's taper (stiffness tip/root 0.5, mass
tip/root 0.6) and solves four wing parameters — the root out-of-plane bending stiffness, the root
mass per length, the in-plane and the torsion stiffness (as multiples of the out-of-plane one) —
so that the assembly's first out-of-plane, in-plane, second out-of-plane and first torsion modes
without air fall on 2.389, 7.033, 15.19 and 16.78 Hz, each identified by its label (where its
strain energy sits), by least squares on the logarithms through the builder's structure.  Prints
the [wing] lines.
"""

import re
import sys
import tempfile
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from tmflutter.analysis.aircraft.build import structural_modes
from tmflutter.inputs.propeller import load_propeller
from tmflutter.model.trim import rotor_properties

FILE = Path(__file__).resolve().parents[1] / "wingtip_semispan.toml"
TARGETS = {"wing out-of-plane 1": 2.389, "wing in-plane 1": 7.033, "wing out-of-plane 2": 15.19,
           "wing torsion 1": 16.78}
STIFFNESS_TAPER, MASS_TAPER = 0.5, 0.6


def wing_values(x) -> dict:
    ei, mass, ip, gj = np.exp(x)
    return {"mass_root_kg_m": mass, "mass_tip_kg_m": mass * MASS_TAPER,
            "EI_bending_root_N_m2": ei, "EI_bending_tip_N_m2": ei * STIFFNESS_TAPER,
            "EI_inplane_root_N_m2": ip * ei, "EI_inplane_tip_N_m2": ip * ei * STIFFNESS_TAPER,
            "GJ_root_N_m2": gj * ei, "GJ_tip_N_m2": gj * ei * STIFFNESS_TAPER}


def with_values(text: str, values: dict) -> str:
    for name, value in values.items():
        text, n = re.subn(rf"^{name} = \S+", f"{name} = {value:.6e}", text, flags=re.M)
        assert n == 1, name
    return text


def frequencies(text: str, rotor: dict) -> dict:
    """The lowest frequency of each label stem (e.g. "wing torsion 1") [Hz]."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "wing.toml"
        path.write_text(text)
        labels, f = structural_modes(path, rotor)
    return dict(zip(labels, f))


def main() -> None:
    text = FILE.read_text()
    rotor = rotor_properties(*load_propeller("x3"))

    def residual(x):
        f = frequencies(with_values(text, wing_values(x)), rotor)
        return [np.log(f.get(k, 10 * v) / v) for k, v in TARGETS.items()]

    now = {k: float(re.search(rf"^{k} = (\S+)", text, re.M).group(1))
           for k in ("EI_bending_root_N_m2", "mass_root_kg_m", "EI_inplane_root_N_m2", "GJ_root_N_m2")}
    x0 = np.log([now["EI_bending_root_N_m2"], now["mass_root_kg_m"],
                 now["EI_inplane_root_N_m2"] / now["EI_bending_root_N_m2"],
                 now["GJ_root_N_m2"] / now["EI_bending_root_N_m2"]])
    fit = least_squares(residual, x0, xtol=1e-12, ftol=1e-12, diff_step=1e-3, x_scale=1.0)
    values = wing_values(fit.x)
    f = frequencies(with_values(text, values), rotor)
    for name, value in values.items():
        print(f"{name} = {value:.6e}")
    print("# " + ", ".join(f"{k}: {f[k]:.4f} Hz ({100 * (f[k] / v - 1):+.3f} %)" if k in f else f"{k}: missing"
                           for k, v in TARGETS.items()))
    if np.max(np.abs(fit.fun)) > 0.01:
        sys.exit("calibration missed a target by more than 1 %")


if __name__ == "__main__":
    main()
