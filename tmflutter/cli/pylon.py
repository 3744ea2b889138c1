"""``tmflutter pylon``: the stability map and ω_stab of the simplified 2-DOF pylon model, or its
whirl modes at one support point (docs/cli.md#tmflutter-pylon)."""

from __future__ import annotations

from ..errors import InputError
from ..inputs import arguments
from .common import analysable, check_op, check_plot_path, err, finish, warn

NAME = "pylon"


def add_parser(sub) -> None:
    p = sub.add_parser(NAME, help="stability map and ω_stab of the simplified 2-DOF pylon model")
    p.add_argument("file", help="transfer-matrix HDF5 file")
    p.add_argument("--model", help="pylon TOML file or shipped name (default: pylon, docs/models.md#the-pylon-model-file)")
    p.add_argument("--plot", help="stability map (PNG/PDF/SVG)")
    p.add_argument("--overlay", nargs="+", metavar="H.h5", help="further transfer-matrix files drawn on the map")
    p.add_argument("--reference", metavar="H.h5", help="reference file for Δω_stab")
    p.add_argument("--at", nargs=2, type=arguments.support_frequency, metavar=("F_PITCH", "F_YAW"),
                   help="eigenvalues at one support point [Hz]")
    p.add_argument("--op", type=int, default=0, help="operating point of the file (default 0)")
    p.add_argument("--json", action="store_true", help="print JSON on stdout")


def run(args) -> int:
    from ..analysis.pylon import map_lines, map_result, pylon_point, point_lines, stability_map
    from ..inputs.pylon import PylonModel
    if args.at and (args.plot or args.overlay or args.reference):
        raise InputError("--at gives the modes at one point; --plot, --overlay and --reference belong to the map")
    if args.overlay and not args.plot:
        raise InputError("--overlay draws on the map of --plot; give --plot too")
    if args.plot:
        check_plot_path(args.plot, args)
    model = PylonModel.from_toml(args.model)
    tm = opened(args.file, args.op)
    if args.at:
        out = pylon_point(tm, model, *args.at, args.op)
        finish(args, out)
        if not args.json:
            err(*point_lines(out, tm, args.op))
        return 0
    ref = opened(args.reference, args.op) if args.reference else None
    smap, out, warnings = map_result(tm, model, args.op, ref, args.file, args.reference)
    overlays = [stability_map(opened(path, args.op), model, args.op) for path in (args.overlay or ()) if args.plot]
    warn(*warnings)
    finish(args, out, (lambda: smap.plot(overlay=overlays)) if args.plot else None)
    if not args.json:
        err(*map_lines(smap, out, args.reference))
    return 0


def opened(path, op: int):
    """A transfer-matrix file for the pylon model, with the operating point ``op``."""
    tm = analysable(path, "the pylon model")
    check_op(op, tm, path)
    return tm
