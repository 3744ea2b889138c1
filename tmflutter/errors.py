"""Exceptions that the command line turns into one clear line and a non-zero exit."""


class TmflutterError(Exception):
    """Base class: an error the user can act on (bad input, failed trim, diverged simulation)."""


class InputError(TmflutterError):
    """A malformed or unphysical input file or argument."""


class TrimError(TmflutterError):
    """The windmilling trim did not converge."""


class SimulationError(TmflutterError):
    """A MuJoCo simulation diverged or produced non-finite loads."""


class FileFormatError(TmflutterError):
    """A file that is not, or not a readable version of, a tmflutter file."""


def one_line(text) -> str:
    """``text`` as one line for a message: every character that would break or hide the line (a
    newline, a carriage return, another control character) escaped as Python escapes it in a string
    (``\\n``); everything else, a plain path or name included, unchanged."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in str(text))


def quoted(text, limit: int = 40) -> str:
    """A user's text quoted for a message, the way ``inputs.arguments.quoted`` quotes an argument:
    its repr (one line whatever it holds: a newline shows as ``\\n``), cut to ``limit`` characters."""
    text = str(text)
    return repr(text) if len(text) <= limit else repr(text[:limit - 3] + "...")
