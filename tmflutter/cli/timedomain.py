"""``tmflutter timedomain``: the propeller on the pylon simulated directly — whirl modes from the
transient next to the transfer-matrix prediction, or the validation sweep along the diagonal
(docs/cli.md#tmflutter-timedomain)."""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..inputs import arguments
from .common import add_aero, add_configuration, add_trim, analysable, cases_of, check_plot_path, err, finish

NAME = "timedomain"


def add_parser(sub) -> None:
    p = sub.add_parser(NAME, help="direct time simulation of the propeller on the pylon: whirl modes "
                       "from the transient next to the TM prediction")
    add_configuration(p)
    add_aero(p)
    add_trim(p)
    p.add_argument("--f-pitch", type=arguments.support_frequency, metavar="HZ", help="pitch support frequency [Hz]")
    p.add_argument("--f-yaw", type=arguments.support_frequency, metavar="HZ", help="yaw support frequency [Hz]")
    p.add_argument("--sweep", nargs=3, type=arguments.positive_float, metavar=("F_MIN", "F_MAX", "N"),
                   help="validation sweep on the diagonal f_pitch = f_yaw with the time-domain ω_stab")
    p.add_argument("--model", help="pylon TOML file or shipped name (default: pylon)")
    p.add_argument("--transfer-matrix", metavar="H.h5", help="identified H of the same configuration for the TM "
                   "prediction (default: identify it now)")
    p.add_argument("--duration", type=arguments.positive_float, default=4.0, help="simulated time [s] (default 4)")
    p.add_argument("--jobs", type=arguments.jobs, default=1, help="worker processes for the identification")
    p.add_argument("--plot", help="transient with the fitted modes, or the sweep's damping plot (PNG/PDF/SVG)")
    p.add_argument("--json", action="store_true", help="print JSON on stdout")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args) -> int:
    from ..identify import check_identified_as, identify
    from ..inputs.pylon import PylonModel
    from ..validation.timedomain import TransientSettings, time_domain_comparison, validation_sweep
    check_arguments(args)
    case = cases_of(args)[0]
    pylon, transient = PylonModel.from_toml(args.model), TransientSettings(duration_s=args.duration)
    if args.transfer_matrix:
        tm = analysable(args.transfer_matrix, "the time-domain comparison")
        check_identified_as(tm, case, args.transfer_matrix)
    else:
        err(f"identifying H of {case.label} at {case.operating_point.airspeed_m_s:g} m/s for the TM prediction")
        tm = identify(case, jobs=args.jobs, progress=not args.quiet)
    if args.sweep is not None:
        f_min, f_max, n = args.sweep
        sweep = validation_sweep(case, pylon, tm, np.linspace(f_min, f_max, int(n)), transient,
                                 progress=not args.quiet)
        finish(args, sweep.to_dict(), sweep.plot if args.plot else None)
        if not args.json:
            err(*sweep.lines())
        return 0
    comparison = time_domain_comparison(case, pylon, tm, args.f_pitch, args.f_yaw, transient)
    finish(args, comparison.to_dict(), comparison.modes.plot if args.plot else None)
    if not args.json:
        err(*comparison.lines())
    return 0


def check_arguments(args) -> None:
    """The support point or the sweep, one of them, in range; one airspeed; a writable plot."""
    if args.sweep is None and (args.f_pitch is None or args.f_yaw is None):
        raise InputError("give --f-pitch and --f-yaw, or --sweep F_MIN F_MAX N for the validation sweep")
    if args.sweep is not None and (args.f_pitch is not None or args.f_yaw is not None):
        raise InputError("--sweep runs the diagonal f_pitch = f_yaw itself; leave out --f-pitch and --f-yaw")
    if args.sweep is not None:
        f_min, f_max, n = args.sweep
        if not (0.0 < f_min < f_max <= 1000.0 and 2 <= n <= 200 and n == int(n)):
            raise InputError("--sweep needs 0 < F_MIN < F_MAX ≤ 1000 Hz and an integer 2 ≤ N ≤ 200 points")
    if args.plot:
        check_plot_path(args.plot, args)
    if args.airspeed and len(args.airspeed) > 1:
        raise InputError("timedomain runs one operating point: give one --airspeed")
