"""What the tests share: the paths of the checkout and shorthands for cases and CSV comparisons
here; the independent answers they compare with in ``support.references`` (each written without
the project's code); the studies and inputs they run in ``support.helpers``."""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
G5 = ROOT / "propeller_models" / "g5.toml"
G5_ARTICULATED = ROOT / "propeller_models" / "g5_articulated.toml"
G5_GIMBAL = ROOT / "propeller_models" / "g5_gimbal.toml"
VARIANTS = ROOT / "propeller_models" / "variants.toml"
AIRCRAFT_MODEL = ROOT / "aircraft" / "generic_turboprop.h5"
AIRCRAFT_PARAMETERS = ROOT / "aircraft" / "generic_turboprop.toml"
REFERENCE = ROOT / "tests" / "reference"


def assert_same_csv(new: str, old: str, rel: float, abs_: float) -> None:
    """Two study CSVs have the same rows and text cells and their numbers agree to ``rel`` or
    ``abs_`` (for quantities at the rounding level: the isotropy self-check is itself a 1e-10
    difference of two equal derivatives, some derivative changes are zero to rounding)."""
    import csv
    rows_new, rows_old = list(csv.reader(new.splitlines())), list(csv.reader(old.splitlines()))
    assert len(rows_new) == len(rows_old) and rows_new[0] == rows_old[0]
    for row_new, row_old in zip(rows_new[1:], rows_old[1:]):
        for head, a, b in zip(rows_old[0], row_new, row_old):
            try:
                x, y = float(a), float(b)
            except ValueError:
                assert a == b, (row_old[:2], head)
                continue
            assert abs(x - y) <= max(rel * abs(y), abs_), (row_old[:2], head, a, b)


def checked(loaded):
    """A loaded (propeller, settings) pair whose fast identifications also pulse z and ψ and measure
    the isotropy error (the tests check every identification's self-checks; H is unchanged)."""
    from dataclasses import replace
    prop, settings = loaded
    return prop, replace(settings, isotropy_check=True)


def cases(prop, settings, blades="rigid", aero_model="unsteady", operating_points=None):
    """The cases of ``prop`` at ``operating_points`` (default: its reference point)."""
    from tmflutter.inputs.case import Case
    ops = operating_points if operating_points is not None else [prop.reference]
    return [Case(prop, op, blades, aero_model, settings) for op in ops]


def case(prop, settings, blades="rigid", aero_model="unsteady", operating_point=None):
    """One case of ``prop`` (default: at its reference point)."""
    from tmflutter.inputs.case import Case
    return Case(prop, operating_point or prop.reference, blades, aero_model, settings)
