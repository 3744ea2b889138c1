"""``tmflutter modes``: the natural frequencies of the elastic blade (non-rotating and rotating) and
a flapping hub's flap mode, in vacuum (docs/cli.md#tmflutter-modes)."""

from __future__ import annotations

from ..inputs import arguments
from .common import add_configuration, cases_of, check_plot_path, err, finish

NAME = "modes"


def add_parser(sub) -> None:
    p = sub.add_parser(NAME, help="natural frequencies of the elastic blade, non-rotating and rotating")
    add_configuration(p, speeds=False, blades=False)
    p.add_argument("--collective-deg", type=arguments.collective_deg, help="collective pitch [deg] (default: "
                   "windmilling trim)")
    p.add_argument("--n-modes", type=arguments.mode_count, default=6, help="number of modes (default 6)")
    p.add_argument("--json", action="store_true", help="print JSON on stdout")
    p.add_argument("--plot", help="Campbell diagram of blade frequencies against rpm (PNG/PDF/SVG)")
    p.add_argument("--max-rpm", type=arguments.positive_float, help="upper end of the Campbell diagram [rpm]")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args) -> int:
    from ..model.rotor_modes import campbell_of, collective_of, rotor_modes
    if args.plot:
        check_plot_path(args.plot, args)
    case = cases_of(args)[0]  # (rigid blades: the elastic chain's modes come from the stiffness data)
    modes = rotor_modes(case, collective_of(case, args.collective_deg), args.n_modes)
    diagram = campbell_of(modes, args.n_modes, args.max_rpm, progress=not args.quiet) if args.plot else None
    finish(args, modes.to_dict(), diagram.plot if diagram else None)
    if not args.json:
        err(*modes.lines())
    return 0
