"""``tmflutter aircraft``: the p-k flutter sweep of an aircraft model with the propeller's H
(docs/cli.md#tmflutter-aircraft)."""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..inputs import arguments
from .common import analysable, check_outputs, check_plot_path, err, finish, json_text, warn

NAME = "aircraft"


def add_parser(sub) -> None:
    p = sub.add_parser(NAME, help="p-k flutter sweep of the generic twin turboprop with the propeller")
    p.add_argument("file", nargs="?", help="transfer-matrix HDF5 file (at several airspeeds)")
    p.add_argument("--model", help="aircraft model file or shipped name (default: generic_turboprop)")
    p.add_argument("--speeds", type=arguments.speeds, help="START:STOP:STEP [m/s] (default: the identified range, "
                   "1 m/s)")
    p.add_argument("--no-propeller", action="store_true", help="the bare aircraft")
    p.add_argument("--allow-extrapolation", action="store_true",
                   help="allow airspeeds outside the identified range (H extrapolated)")
    p.add_argument("--plot", help="V-g and V-f diagrams (PNG/PDF/SVG)")
    p.add_argument("--damping", choices=("zeta", "g"), default="zeta",
                   help="damping of the V-g plot and the JSON: zeta = −Re p/|p| (positive stable, default) or "
                   "Nastran's g = 2 Re p/Im p (positive unstable)")
    p.add_argument("--f06", metavar="FILE", help="write the flutter summary in Nastran's f06 layout (g, one block "
                   "per mode)")
    p.add_argument("--json", action="store_true", help="print JSON on stdout")


def run(args) -> int:
    from ..analysis.aircraft.flutter import aircraft_flutter, check_sweep_speeds
    from ..io.hdf5 import read_aircraft_model
    if args.plot:
        check_plot_path(args.plot, args)
    check_outputs(args, ("--plot", args.plot), ("--f06", args.f06))
    if args.file is None and not args.no_propeller:
        raise InputError("give the transfer-matrix file of the propeller, or --no-propeller for the bare aircraft")
    model = read_aircraft_model(args.model)
    tm = None if args.no_propeller else analysable(args.file, "the aircraft")
    if args.speeds is not None:
        speeds = args.speeds
        check_sweep_speeds(speeds, tm)
    elif tm is not None:
        speeds = np.arange(tm.airspeed_m_s.min(), tm.airspeed_m_s.max() + 1e-9, 1.0)
    else:
        raise InputError("--no-propeller needs --speeds START:STOP:STEP")
    result = aircraft_flutter(model, speeds, tm, allow_extrapolation=args.allow_extrapolation)
    warn(*result.warnings(model))
    out = result.to_dict(args.damping)
    if args.json:
        json_text(out)  # a JSON that would be refused is refused before the f06 is written
    if args.f06:
        from ..io.nastran import flutter_summary_points, write_flutter_summary
        density = float(tm.density_kg_m3[0]) if tm is not None else None
        points = flutter_summary_points(result.sweep, model.mach, model.reference_chord_m, density)
        write_flutter_summary(args.f06, points, f"{model.name} with {result.propeller or 'no propellers'}")
    finish(args, out, (lambda: result.plot(damping=args.damping)) if args.plot else None)
    early = result.start_warning()
    if early:  # (after the files: it is the reason for exit status 1)
        warn(early)
    if not args.json:
        err(result.summary(model))
    return 1 if early else 0
