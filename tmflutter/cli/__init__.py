"""Command line (docs/cli.md): one module per command, each with its parser (``add_parser``) and its
``run``, which parses, builds the inputs, calls the library and prints.

Human output and progress go to stderr; ``--json`` prints one JSON object on stdout.  Errors exit
non-zero with one clear line (``--debug`` prints the traceback before it; the exit status stays
that of the error: 2 refused, 3 internal).
"""

from __future__ import annotations

import argparse
import sys
import traceback

from .. import __version__
from ..errors import TmflutterError, one_line
from . import (aircraft, build_aircraft, derivatives, explain, export_model, export_nastran, identify, import_model,
               model, modes, pylon, sensitivity, timedomain)

COMMANDS = (identify, derivatives, pylon, explain, aircraft, build_aircraft, import_model, export_model,
            export_nastran, sensitivity, timedomain, modes, model)


class _Parser(argparse.ArgumentParser):
    """Argument errors as one line, like every other error."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {one_line(message)}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="tmflutter", description="Propeller whirl flutter with the Transfer-Matrix method "
                     "(docs/cli.md).")
    parser.add_argument("--version", action="version", version=f"tmflutter {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=_Parser)
    for command in COMMANDS:
        command.add_parser(sub)
        sub.choices[command.NAME].set_defaults(func=command.run)
    return parser


def main(argv=None) -> int:
    import matplotlib
    matplotlib.use("Agg")  # the command line draws into files only
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # an argument error (one line on stderr, exit 2), --help or --version (0)
        return exc.code if isinstance(exc.code, int) else 2
    try:
        return args.func(args)
    except TmflutterError as exc:
        return _refused(args, f"tmflutter: error: {exc}", 2)
    except KeyboardInterrupt:
        print("tmflutter: interrupted", file=sys.stderr)
        return 130
    except OSError as exc:  # a path the file system refuses (too long, no permission, …), or a full disk
        name = str(exc.filename or "")
        name = name if len(name) <= 60 else name[:57] + "..."
        return _refused(args, f"tmflutter: error: cannot use {name or 'a file'}: {exc.strerror or exc}", 2)
    except Exception as exc:  # an error the code did not foresee: still one line by default
        return _refused(args, f"tmflutter: internal error: {type(exc).__name__}: {exc}"
                        + ("" if args.debug else " (run with --debug for the traceback)"), 3)


def _refused(args, line: str, status: int) -> int:
    """The one line of an error on stderr (a user's text in it escaped, so that it stays one line),
    after the traceback with ``--debug``; the exit status is the error's either way (1 means a
    written result that failed a self-check, docs/cli.md#conventions)."""
    if args.debug:
        traceback.print_exc()
    print(one_line(line), file=sys.stderr)
    return status
