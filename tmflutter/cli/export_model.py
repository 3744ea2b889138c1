"""``tmflutter export-model``: an aircraft model as OUTPUT4 matrices and the TOML that imports them
(docs/exchange.md#exporting)."""

from __future__ import annotations

from ..inputs import arguments
from .common import err, input_paths

NAME = "export-model"


def add_parser(sub) -> None:
    p = sub.add_parser(NAME, help="an aircraft model as OUTPUT4 matrices and the TOML that imports them")
    p.add_argument("model", help="aircraft model file or shipped name")
    p.add_argument("--name", default="model", help="base name of the .op4 and .toml files (default model)")
    p.add_argument("--binary", action="store_true", help="binary OUTPUT4 (default ASCII)")
    p.add_argument("--units", choices=("SI", "mm-t-s", "in-slinch-s"), default="SI", help="unit system (default SI)")
    p.add_argument("--modes", type=arguments.positive_int, help="keep the first N modes")
    p.add_argument("--propeller", default="g5", help="the propeller the TOML names for the hubs' spin (default g5)")
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="output directory")


def run(args) -> int:
    from ..inputs.propeller import load_propeller
    from ..io.files import check_directory, check_plain_name, created_directory
    from ..io.hdf5 import read_aircraft_model
    from ..io.modal_export import export_modal_model, kept_modes
    # every argument before the directory is made: a refused export leaves nothing behind
    check_plain_name(args.name, "--name")
    check_directory(args.output)
    model = read_aircraft_model(args.model)
    kept_modes(model, args.modes)
    load_propeller(args.propeller)  # the TOML names a propeller that import-model finds
    with created_directory(args.output) as out:
        paths = export_modal_model(model, out, args.name, binary=args.binary, units=args.units, n_modes=args.modes,
                                   propeller=args.propeller, inputs=input_paths(args))
    err(f"wrote {', '.join(str(p) for p in paths)} ({args.units}, {'binary' if args.binary else 'ASCII'} OUTPUT4)")
    return 0
