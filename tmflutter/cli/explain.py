"""``tmflutter explain``: why ω_stab or V_F is what it is — its gradient with the propeller
derivatives, or a change against a reference split into the derivatives' shares
(docs/cli.md#tmflutter-explain)."""

from __future__ import annotations

from .common import analysable, check_op, check_plot_path, err, finish

NAME = "explain"


def add_parser(sub) -> None:
    p = sub.add_parser(NAME, help="why ω_stab or V_F is what it is: its gradient with the propeller derivatives, "
                       "or a change against a reference split into the derivatives' shares")
    p.add_argument("file", help="transfer-matrix HDF5 file (the aircraft: at several airspeeds)")
    p.add_argument("--reference", metavar="NOMINAL.h5", help="decompose the change against this file")
    p.add_argument("--model", choices=("pylon", "aircraft"), default="pylon",
                   help="the pylon's vertex ω_stab or the aircraft's flutter speed V_F (default: pylon)")
    p.add_argument("--pylon-model", help="pylon TOML file or shipped name (default: pylon)")
    p.add_argument("--aircraft-model", help="aircraft model file or shipped name (default: generic_turboprop)")
    p.add_argument("--op", type=int, default=0, help="operating point of the file for the pylon (default 0)")
    p.add_argument("--plot", help="bar chart of the shares or of the gradient (PNG/PDF/SVG)")
    p.add_argument("--json", action="store_true", help="print JSON on stdout")


def run(args) -> int:
    from ..analysis.explain import explain_aircraft, explain_pylon, explanation_lines
    if args.plot:
        check_plot_path(args.plot, args)
    what = "the pylon model" if args.model == "pylon" else "the aircraft"
    tm = analysable(args.file, what)
    ref = analysable(args.reference, what) if args.reference else None
    if args.model == "pylon":
        from ..inputs.pylon import PylonModel
        for t, path in ((tm, args.file), (ref, args.reference)):
            if t is not None:
                check_op(args.op, t, path)
        out = explain_pylon(tm, PylonModel.from_toml(args.pylon_model), ref, args.op)
    else:
        from ..io.hdf5 import read_aircraft_model
        out = explain_aircraft(tm, read_aircraft_model(args.aircraft_model), ref)
    finish(args, out, (lambda: plot_explanation(out)) if args.plot else None)
    if not args.json:
        err(*explanation_lines(out, what, args.reference))
    return 0


def plot_explanation(out: dict):
    from ..present.plots import plot_explain
    return plot_explain(out)
