"""What every command shares: the output rules (JSON on stdout, all or nothing; human lines and
progress on stderr), the files a command may not write, the common options, and the checks a
command makes of its inputs before any work (docs/cli.md#conventions)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ..errors import InputError, one_line
from ..inputs import arguments


def err(*lines: str) -> None:
    """Lines for the user, on stderr."""
    for line in lines:
        print(line, file=sys.stderr)


def warn(*lines: str) -> None:
    """One ``tmflutter: warning:`` line each (a user's text in it escaped, so that it stays one line)."""
    err(*(one_line(f"tmflutter: warning: {line}") for line in lines))


def json_text(out) -> str:
    """One JSON object; never NaN or Infinity (the results give None where a number does not exist —
    anything else non-finite is refused)."""
    try:
        return json.dumps(out, allow_nan=False)
    except ValueError:
        raise InputError("the result holds a non-finite number: refusing to print it as JSON") from None


def finish(args, out, plot=None) -> None:
    """The outputs of a command, all or nothing: the JSON text checked first, then the plot file,
    then the JSON on stdout."""
    text = json_text(out) if args.json else None
    if plot is not None:
        save_plot(plot(), args.plot)
    if text is not None:
        print(text)


def save_plot(axes, path: str) -> None:
    from ..io.files import save_figure
    save_figure(axes, path)
    err(f"wrote {path}")


# Arguments that name input files (with the kind of shipped model a bare name stands for): an output
# may be none of them.
INPUT_ARGUMENTS = (("propeller", "propeller"), ("variants", None), ("file", None), ("overlay", None),
                   ("reference", None), ("transfer_matrix", None), ("parameters", "aircraft parameters"),
                   ("pylon_model", "pylon"), ("aircraft_model", "aircraft model"))


def input_paths(args) -> list:
    """The input files of a command line (shipped names resolved), the variants file beside the
    propeller, and every shipped model (package data is never an output)."""
    from ..inputs.variants import variants_path
    from ..io.shipped import locate, shipped_files
    out = list(shipped_files())
    if getattr(args, "propeller", None) or args.command in ("build-aircraft", "sensitivity"):
        try:
            out.append(variants_path(args.propeller, getattr(args, "variants", None)))
        except InputError:
            pass
    named = list(INPUT_ARGUMENTS) + [("model", "aircraft model" if args.command in ("aircraft", "export-model")
                                      else "pylon")]
    for name, kind in named:
        value = getattr(args, name, None)
        for given in value if isinstance(value, list) else [value]:
            if not given:
                continue
            try:
                out.append(locate(given, kind) if kind else Path(given))
            except InputError:
                out.append(Path(given))  # refused by its reader, later
    return out


def check_output(path, args) -> None:
    """Refuse an output path that is an input of the command line, a link, a directory …"""
    from ..io.files import check_writable
    check_writable(path, input_paths(args))


def check_outputs(args, *named) -> None:
    """Every output of a command line, ``(option, path)`` pairs (a None path: not asked for): each
    as ``check_output``, and no two of them one file (the later write would replace the earlier)."""
    from ..io.files import same_file
    given = [(option, path) for option, path in named if path]
    for option, path in given:
        check_output(path, args)
    for i, (option, path) in enumerate(given):
        for other, other_path in given[:i]:
            if same_file(path, other_path):
                raise InputError(f"{other} and {option} name one file, {path}: give each output its own")


def check_plot_path(path: str, args) -> None:
    check_output(path, args)
    if Path(path).suffix.lower() not in (".png", ".pdf", ".svg") or str(path).endswith(("/", "\\")):
        raise InputError(f"plot file {path} must end in .png, .pdf or .svg")


def check_op(op: int, tm, path) -> None:
    if not 0 <= op < tm.n_operating_points:
        raise InputError(f"--op {op} is out of range: {path} holds {tm.n_operating_points} operating points")


def analysable(path, what: str = "an analysis"):
    """A transfer-matrix file whose self-checks pass (one that failed them was written for
    inspection, not for ``what``)."""
    from ..io.hdf5 import read_transfer_matrix
    from ..transfer_matrix import self_check_failures
    tm = read_transfer_matrix(path)
    failed = self_check_failures(tm)
    if failed:
        raise InputError(f"{path} failed its self-checks ({failed[0]}{' …' if len(failed) > 1 else ''}): it is for "
                         f"inspection with 'tmflutter derivatives', not for {what}")
    return tm


def cases_of(args) -> list:
    """The cases of the common propeller options (``add_configuration``, ``add_aero``, ``add_trim``)."""
    from ..inputs.case import load_cases
    return load_cases(args.propeller, args.variant, args.variants, getattr(args, "blades", "rigid"),
                      getattr(args, "aero", "quasi-steady"),
                      getattr(args, "airspeed", None), getattr(args, "rpm", None), getattr(args, "density", None),
                      getattr(args, "trim", None), getattr(args, "timestep", None))


# ---- options several commands take -----------------------------------------------------------
def add_configuration(p: argparse.ArgumentParser, speeds: bool = True, blades: bool = True) -> None:
    p.add_argument("propeller", help="propeller TOML file, or a shipped propeller by name (g5)")
    p.add_argument("--variant", default="nominal", help="blade-parameter variant (default: nominal)")
    p.add_argument("--variants", help="variants TOML file (default: variants.toml beside the propeller file)")
    if blades:
        p.add_argument("--blades", choices=("rigid", "elastic"), default="rigid", help="blade model (default: rigid)")
    p.add_argument("--rpm", type=arguments.positive_float, help="rotor speed [rpm] (default: the propeller's reference)")
    p.add_argument("--density", type=arguments.positive_float, help="air density [kg/m^3] (default: the reference)")
    if speeds:
        p.add_argument("--airspeed", type=arguments.positive_float, nargs="+", action="extend", metavar="V",
                       help="airspeed(s) [m/s]; repeat or list several (default: the reference)")


def add_aero(p: argparse.ArgumentParser) -> None:
    from ..conventions import AERO_MODELS
    p.add_argument("--aero", choices=AERO_MODELS, default="unsteady",
                   help="blade aerodynamics: unsteady-inflow adds induced inflow (BEM + Pitt–Peters) (default: unsteady)")


def add_method(p: argparse.ArgumentParser) -> None:
    p.add_argument("--method", choices=("full", "fast"), help="identification method: full (six DOFs, two "
                   "amplitudes, the file's record; the reference) or fast (four DOFs and the rotor's isotropy, "
                   "short records with a fitted modal tail) (default: the propeller file's, fast)")


def add_trim(p: argparse.ArgumentParser) -> None:
    p.add_argument("--trim", metavar="KIND[:TARGET]", help="windmilling, collective:DEG, thrust:N or power:W "
                   "(shaft power, positive driving the rotor) (default: the propeller file's operating point)")


def add_output_options(p: argparse.ArgumentParser, json_help: str = "print JSON on stdout",
                       plot_help: str | None = None) -> None:
    if plot_help:
        p.add_argument("--plot", help=plot_help)
    p.add_argument("--json", action="store_true", help=json_help)
