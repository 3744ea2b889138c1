"""``tmflutter build-aircraft``: the aircraft model file from its parameter file
(docs/cli.md#tmflutter-build-aircraft)."""

from __future__ import annotations

from ..inputs import arguments
from .common import check_output, err

NAME = "build-aircraft"


def add_parser(sub) -> None:
    p = sub.add_parser(NAME, help="build the aircraft model file from its parameter file")
    p.add_argument("parameters", help="aircraft parameter TOML, or a shipped one by name (generic_turboprop)")
    p.add_argument("--propeller", help="propeller whose rotor mass the hubs carry (file or shipped name; default: the "
                   "parameter file's [aircraft] propeller, else g5)")
    p.add_argument("--nacelle-stiffness-scale", type=arguments.nacelle_scale, default=1.0, metavar="S",
                   help="factor on both engine mount springs (default 1)")
    p.add_argument("-o", "--output", required=True, help="output HDF5 file")


def run(args) -> int:
    from ..analysis.aircraft.build import aircraft_propeller, build_aircraft
    from ..inputs.propeller import load_propeller
    from ..io.hdf5 import write_aircraft_model
    from ..model.trim import rotor_properties
    check_output(args.output, args)
    prop, settings = load_propeller(args.propeller or aircraft_propeller(args.parameters))
    model = build_aircraft(args.parameters, rotor_properties(prop, settings), args.nacelle_stiffness_scale)
    write_aircraft_model(args.output, model)
    err(f"{model.name}: {model.n_modes} modes ({int(sum(model.rigid))} rigid-body), "
        f"{len(model.k_red)} reduced frequencies up to {model.k_red[-1]:g}, hubs {', '.join(model.hub_names)}",
        *mode_lines(model), f"wrote {args.output}")
    return 0


def mode_lines(model, n: int = 16) -> list[str]:
    """The first ``n`` modes of an aircraft model, with their labels."""
    return [f"  {f:8.3f} Hz  {label}" for f, label in list(zip(model.frequency_hz, model.labels))[:n]]
