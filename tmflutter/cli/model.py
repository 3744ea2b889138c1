"""``tmflutter model``: the MuJoCo model (MJCF) of a propeller, for MuJoCo's viewer
(docs/cli.md#tmflutter-model)."""

from __future__ import annotations

from ..inputs import arguments
from .common import add_configuration, cases_of, check_output, err

NAME = "model"


def add_parser(sub) -> None:
    p = sub.add_parser(NAME, help="write the MuJoCo model (MJCF) of a propeller for the viewer")
    add_configuration(p, speeds=False)
    p.add_argument("--collective-deg", type=arguments.collective_deg, help="collective pitch [deg] (default: "
                   "windmilling trim)")
    p.add_argument("--mjcf", required=True, help="output MJCF file")


def run(args) -> int:
    from ..io.files import write_text
    from ..model.mjmodel import describe_model
    from ..model.rotor_modes import collective_of
    from ..units import DEG_TO_RAD
    check_output(args.mjcf, args)
    case = cases_of(args)[0]
    prop = case.propeller
    collective = collective_of(case, args.collective_deg)
    write_text(args.mjcf, describe_model(prop, collective, args.blades, case.settings).mjcf)
    err(f"wrote {args.mjcf} ({prop.name}/{prop.variant}/{args.blades}, collective "
        f"{collective / DEG_TO_RAD:.4f} deg); view it with: python -m mujoco.viewer --mjcf={args.mjcf}")
    return 0
