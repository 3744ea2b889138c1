"""``tmflutter export-nastran``: the propeller as Nastran DMIG stiffness and damping matrices at a
hub grid, one pair per airspeed, with the hub frame as CORD2R (docs/exchange.md#exporting)."""

from __future__ import annotations

import argparse
import math

from ..errors import quoted
from ..inputs import arguments
from .common import analysable, check_output, err

NAME = "export-nastran"


def add_parser(sub) -> None:
    p = sub.add_parser(NAME, help="the propeller as Nastran DMIG stiffness and damping matrices at a hub "
                       "grid, one pair per airspeed, with the hub frame as CORD2R")
    p.add_argument("file", help="transfer-matrix HDF5 file")
    p.add_argument("--grid", type=arguments.grid_id, required=True, metavar="ID", help="the hub grid of your model")
    p.add_argument("--coord", type=arguments.grid_id, required=True, metavar="ID", help="the CORD2R id of the hub frame")
    p.add_argument("--origin", type=finite_number, nargs=3, default=(0.0, 0.0, 0.0), metavar=("X", "Y", "Z"),
                   help="the hub in the basic system [m], each coordinate within ±1e4 m (its axes are the basic "
                   "ones: x forward, y right, z down)")
    p.add_argument("--gyroscopic", action="store_true",
                   help="add the spinning rotor's gyroscopic coupling to every B2PP (default: left to your model)")
    p.add_argument("-o", "--output", required=True, help="output bulk data file (.bdf)")


def finite_number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{quoted(text)} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{quoted(text)} is not a finite number")
    return value


def run(args) -> int:
    from ..io.nastran import check_origin, transfer_matrix_bulk_data, write_bulk_data
    check_origin(args.origin)
    check_output(args.output, args)
    tm = analysable(args.file, "the Nastran export")
    lines, d = transfer_matrix_bulk_data(tm, args.grid, args.coord, args.origin, args.gyroscopic)
    write_bulk_data(args.output, lines)
    n = len(tm.airspeed_m_s)
    err(f"{tm.label}: K2PP/B2PP pairs KP1/BP1 … KP{n}/BP{n} at grid {args.grid} in CORD2R {args.coord} (fit "
        f"0–{d.band_hz:g} Hz); gyroscopic term {'included' if args.gyroscopic else 'left to your model'}",
        f"wrote {args.output}")
    return 0
