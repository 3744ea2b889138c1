"""``tmflutter identify``: trim and identify the hub transfer matrix H(iω) into an HDF5 file
(docs/cli.md#tmflutter-identify)."""

from __future__ import annotations

import math
from dataclasses import replace

from ..inputs import arguments
from .common import add_aero, add_configuration, add_method, add_trim, cases_of, check_output, err, warn

NAME = "identify"


def add_parser(sub) -> None:
    p = sub.add_parser(NAME, help="trim and identify the hub transfer matrix H(iω) into an HDF5 file")
    add_configuration(p)
    add_aero(p)
    add_trim(p)
    p.add_argument("--timestep", type=arguments.positive_float, help="simulation time step [s] (default: from the file)")
    add_method(p)
    p.add_argument("--check-isotropy", action="store_true", help="fast method: pulse z and ψ too and measure the "
                   "isotropy error (H still takes those columns from the isotropy; the full method always measures it)")
    p.add_argument("--jobs", type=arguments.jobs, default=1, help="worker processes for the pulse runs")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("-o", "--output", required=True, help="output HDF5 file")


def run(args) -> int:
    from ..identify import check_operating_points, identify
    from ..io.hdf5 import write_transfer_matrix
    from ..model.trim import trim_rotor
    from ..transfer_matrix import self_check_failures
    check_output(args.output, args)
    cases = cases_of(args)
    if args.method is not None or args.check_isotropy:  # (the full method always measures the isotropy)
        changes = dict({"method": args.method} if args.method else {}, **({"isotropy_check": True}
                                                                          if args.check_isotropy else {}))
        cases = [replace(c, settings=replace(c.settings, **changes)) for c in cases]
    warn(*check_operating_points(cases))
    trims = [trim_rotor(c) for c in cases]  # a target the rotor cannot reach is refused before anything else
    if not args.quiet:
        err(f"identifying {cases[0].label} at {', '.join(f'{c.operating_point.airspeed_m_s:g}' for c in cases)} m/s")
    tm = identify(cases, jobs=args.jobs, progress=not args.quiet, trims=trims)
    write_transfer_matrix(args.output, tm)
    err(f"trim: {cases[0].operating_point.trim_label}", *operating_point_lines(tm), tm.derivatives().table())
    if "fast_fallback" in tm.settings:
        err(f"tmflutter: note: {tm.settings['fast_fallback']}: a response tail of the fast method did not fit "
            "decaying modes there")
    err(f"wrote {args.output}")
    failed = self_check_failures(tm)
    if failed:
        warn(f"self-check failed: {'; '.join(failed)} (file written for inspection)")
        return 1
    return 0


def operating_point_lines(tm) -> list[str]:
    """Each operating point's trim and self-checks."""
    from ..units import DEG_TO_RAD
    return [f"V = {tm.airspeed_m_s[k]:7.4g} m/s: collective {tm.collective_rad[k] / DEG_TO_RAD:8.4f} deg, "
            f"thrust {tm.thrust_N[k]:9.4g} N, torque {tm.torque_Nm[k]:9.3g} N m | "
            f"linearity {100 * tm.linearity_error[k]:.3f} %, isotropy "
            + (f"{100 * tm.isotropy_error[k]:.3f} %" if math.isfinite(tm.isotropy_error[k])
               else "not measured (fast method; --check-isotropy measures it)") for k in range(tm.n_operating_points)]
