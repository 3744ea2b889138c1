"""``tmflutter import-model``: an aircraft model file from a user's modal model (Nastran OUTPUT4
matrices or a Loads Kernel model, named in a small TOML file; docs/exchange.md#importing-a-modal-model)."""

from __future__ import annotations

from .build_aircraft import mode_lines
from .common import check_output, err, input_paths

NAME = "import-model"


def add_parser(sub) -> None:
    p = sub.add_parser(NAME, help="an aircraft model file from your modal model (Nastran OUTPUT4 matrices "
                       "named in a small TOML file, docs/exchange.md)")
    p.add_argument("model", help="the import TOML file (names the OUTPUT4 files beside it)")
    p.add_argument("--propeller", help="propeller whose spin the hubs carry (default: the file's [rotor] propeller)")
    p.add_argument("-o", "--output", required=True, help="output aircraft model HDF5 file")


def run(args) -> int:
    from ..analysis.aircraft.imported import import_modal_model
    from ..inputs.modal_model import ModalModelSpec
    from ..inputs.propeller import load_propeller
    from ..io.files import check_readable, check_writable, read_text
    from ..io.hdf5 import write_aircraft_model
    from ..model.trim import rotor_properties
    spec_path = check_readable(args.model)
    spec = ModalModelSpec.from_toml(spec_path)
    check_writable(args.output, input_paths(args) + [spec.matrices_file, spec.shapes_file])
    prop, settings = load_propeller(args.propeller or spec.propeller)
    model = import_modal_model(spec, rotor_properties(prop, settings), read_text(spec_path))
    write_aircraft_model(args.output, model)
    coupled = "" if model.damping_matrix is None else ", a full damping matrix"
    err(f"{model.name}: {model.n_modes} modes ({int(sum(model.rigid))} rigid-body{coupled}) from "
        f"{spec.matrices_file.name} ({spec.units}), {len(model.k_red)} reduced frequencies, hubs "
        f"{', '.join(model.hub_names)}, rotor {prop.name} ({spec.rotation or prop.rotation})",
        *mode_lines(model), f"wrote {args.output}")
    return 0
