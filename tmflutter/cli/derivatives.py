"""``tmflutter derivatives``: the propeller derivatives of an identified H
(docs/cli.md#tmflutter-derivatives)."""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..inputs import arguments
from .common import check_plot_path, err, finish, warn

NAME = "derivatives"


def add_parser(sub) -> None:
    p = sub.add_parser(NAME, help="propeller derivatives of an identified H")
    p.add_argument("file", help="transfer-matrix HDF5 file")
    p.add_argument("--band", type=arguments.positive_float, help="fit band 0..BAND [Hz] (default: as identified)")
    p.add_argument("--json", action="store_true", help="print JSON on stdout")
    p.add_argument("--plot", help="Bode plot of the main H entries with the linear fit (PNG/PDF/SVG)")
    p.add_argument("--op", type=int, help="operating point index for --plot (default 0)")


def run(args) -> int:
    from ..derivatives import FIT_TOLERANCE, derivatives_report
    from ..io.hdf5 import read_transfer_matrix
    from ..transfer_matrix import self_check_failures
    if args.op is not None and not args.plot:
        raise InputError("--op selects the operating point of --plot; give --plot too")
    if args.plot:
        check_plot_path(args.plot, args)
    tm = read_transfer_matrix(args.file)
    failed = self_check_failures(tm)
    op = args.op or 0
    if args.plot and not 0 <= op < tm.n_operating_points:
        raise InputError(f"--op {op} is out of range: the file holds {tm.n_operating_points} operating points")
    d, out, miss = derivatives_report(tm, args.band)
    finish(args, out, (lambda: tm.plot(op=op)) if args.plot else None)
    if not args.json:
        err(f"{tm.label}, fit band 0–{d.band_hz:g} Hz", d.table())
    if np.any(miss > FIT_TOLERANCE):
        worst = int(np.argmax(miss))
        warn(f"the linear fit H0 + iωH1 misses H by {100 * miss[worst]:.0f} % of the pitch–yaw block over "
             f"0–{d.band_hz:g} Hz at V = {tm.airspeed_m_s[worst]:.4g} m/s (tolerance {100 * FIT_TOLERANCE:g} %): the "
             "derivatives summarize a frequency-dependent H only roughly; pylon and aircraft use the full H(iω)")
    if failed:  # the derivatives are shown (that is what inspection is for), the exit status says so
        warn(f"{args.file} failed its self-checks: {'; '.join(failed)}")
        return 1
    return 0
