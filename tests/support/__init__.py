"""Shared helpers of the tests: paths of the checkout and a shorthand for cases.  The independent
references live beside this module: ``strip_theory`` (quasi-steady strip theory from the propeller
data alone), ``goland`` (Goland's wing), ``loads_kernel`` (DLR's p-k on given matrices) and
``import_graph`` (the package's imports read from its source)."""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
G5 = ROOT / "propeller_models" / "g5.toml"
VARIANTS = ROOT / "propeller_models" / "variants.toml"
AIRCRAFT_MODEL = ROOT / "aircraft" / "generic_turboprop.h5"
AIRCRAFT_PARAMETERS = ROOT / "aircraft" / "generic_turboprop.toml"
REFERENCE = ROOT / "tests" / "reference"


def cases(prop, settings, blades="rigid", aero_model="unsteady", operating_points=None):
    """The cases of ``prop`` at ``operating_points`` (default: its reference point)."""
    from tmflutter.inputs.case import Case
    ops = operating_points if operating_points is not None else [prop.reference]
    return [Case(prop, op, blades, aero_model, settings) for op in ops]


def case(prop, settings, blades="rigid", aero_model="unsteady", operating_point=None):
    """One case of ``prop`` (default: at its reference point)."""
    from tmflutter.inputs.case import Case
    return Case(prop, operating_point or prop.reference, blades, aero_model, settings)
