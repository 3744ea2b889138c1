"""Nastran OUTPUT4 matrix files (docs/exchange.md), formatted (ASCII) and unformatted (binary), dense columns.

Layout, per matrix (the DMAP module OUTPUT4's description):

- a header: NCOL, NROW, NF (form: 1 square, 2 rectangular, 6 symmetric, …), NTYPE (1 real single,
  2 real double, 3 complex single, 4 complex double) and an eight-character NAME;
- per non-null column: ICOL, IROW (the first row written), NW (the number of words that follow)
  and the column's values from row IROW on, real and imaginary parts interleaved;
- a closing column record with ICOL = NCOL + 1 and one dummy value.

ASCII: the header as ``4I8`` + ``A8`` + the value format (``1P,3E23.16`` double, ``1P,5E16.9``
single); column records as ``3I8`` and the values in that format, a word being one number. Binary:
Fortran sequential records (a 4-byte length before and after each), the header one record of six
4-byte words, each column one record of ICOL, IROW, NW and NW 4-byte words (a double takes two);
byte order read from the header record's length (24). Sparse (string or BIGMAT) columns, whose IROW
is 0 or NROW negative, are refused with the option that writes dense ones; so are a form code that is
none of ``FORMS`` and a column given twice (the file would not say which of the two holds the values).
"""

from __future__ import annotations

import math
import re
import struct
from pathlib import Path

import numpy as np

from ..errors import FileFormatError
from .files import atomic_path, check_readable

FORMS = {1: "square", 2: "rectangular", 3: "diagonal", 4: "lower triangular", 5: "upper triangular",
         6: "symmetric", 8: "identity", 9: "pseudo identity"}
# NTYPE → (bytes per real word, complex)
TYPES = {1: (4, False), 2: (8, False), 3: (4, True), 4: (8, True)}
MAX_ENTRIES = 50_000_000  # a larger matrix is no modal model (and would not fit comfortably)
NAME_PATTERN = re.compile(r"^[A-Za-z][A-Za-z0-9_]{0,7}$")
DENSE_HINT = "write the matrices dense (OUTPUT4 with a positive, non-sparse format parameter)"


def _fail(path, what: str):
    raise FileFormatError(f"{path}: not a readable OUTPUT4 file: {what}")


def _matrix_shape(path, name: str, ncol: int, nrow: int, form: int, ntype: int) -> None:
    if form not in FORMS:
        known = ", ".join(f"{code} {what}" for code, what in FORMS.items())
        _fail(path, f"matrix {name!r} has form {form}, none of the forms tmflutter reads ({known})")
    if ntype not in TYPES:
        _fail(path, f"matrix {name!r} has type {ntype} (1–4 are real/complex single/double)")
    if nrow == 0 or ncol <= 0:
        _fail(path, f"matrix {name!r} has {ncol} columns and {nrow} rows")
    if nrow < 0:
        _fail(path, f"matrix {name!r} is in sparse (BIGMAT) form: {DENSE_HINT}")
    if ncol * nrow > MAX_ENTRIES:
        _fail(path, f"matrix {name!r} has {ncol} × {nrow} entries, more than {MAX_ENTRIES:g}")


def _place(path, name: str, A: np.ndarray, icol: int, irow: int, values: np.ndarray, is_complex: bool,
           placed: set) -> None:
    """Column ``icol`` of ``A`` from row ``irow`` on; ``placed`` holds the columns given so far (a
    dense column comes once: a second record of it would silently replace the first)."""
    ncol, nrow = A.shape[1], A.shape[0]
    if irow == 0:
        _fail(path, f"matrix {name!r} has sparse (string) columns: {DENSE_HINT}")
    if not (1 <= icol <= ncol) or irow < 1:
        _fail(path, f"matrix {name!r}: column record {icol}, row {irow} outside its {nrow} × {ncol}")
    if icol in placed:
        _fail(path, f"matrix {name!r}: column {icol} is given twice (which one holds its values?)")
    placed.add(icol)
    if is_complex:
        if len(values) % 2:
            _fail(path, f"matrix {name!r}, column {icol}: an odd number of words for complex values")
        values = values[0::2] + 1j * values[1::2]
    if irow - 1 + len(values) > nrow:
        _fail(path, f"matrix {name!r}, column {icol}: {len(values)} values from row {irow} run past row {nrow}")
    if not np.all(np.isfinite(values)):
        _fail(path, f"matrix {name!r}, column {icol}: a value that is not a finite number")
    A[irow - 1:irow - 1 + len(values), icol - 1] = values


def _new_matrix(nrow: int, ncol: int, is_complex: bool) -> np.ndarray:
    return np.zeros((nrow, ncol), complex if is_complex else float)


# ---- binary -------------------------------------------------------------------------------------
class _Records:
    """Fortran sequential records of a binary file."""

    def __init__(self, path, data: bytes):
        self.path, self.data, self.pos = path, data, 0
        if len(data) < 4:
            _fail(path, "shorter than one record")
        little, = struct.unpack("<i", data[:4])
        big, = struct.unpack(">i", data[:4])
        if little == 24:
            self.endian = "<"
        elif big == 24:
            self.endian = ">"
        else:
            _fail(path, "the first record is not a 24-byte matrix header")

    def done(self) -> bool:
        return self.pos >= len(self.data)

    def next(self) -> bytes:
        e, d = self.endian, self.data
        if self.pos + 4 > len(d):
            _fail(self.path, "truncated (a record marker is cut off)")
        n, = struct.unpack(e + "i", d[self.pos:self.pos + 4])
        end = self.pos + 4 + n
        if n < 0 or end + 4 > len(d):
            _fail(self.path, "truncated or corrupt (a record runs past the end of the file)")
        closing, = struct.unpack(e + "i", d[end:end + 4])
        if closing != n:
            _fail(self.path, "corrupt (a record's closing length differs from its opening one)")
        record = d[self.pos + 4:end]
        self.pos = end + 4
        return record


def _read_binary(path, data: bytes) -> dict[str, np.ndarray]:
    records = _Records(path, data)
    e = records.endian
    out: dict[str, np.ndarray] = {}
    while not records.done():
        head = records.next()
        if len(head) != 24:
            _fail(path, "a matrix header is not 24 bytes")
        ncol, nrow, form, ntype = struct.unpack(e + "4i", head[:16])
        name = head[16:24].decode("ascii", "replace").strip()
        _matrix_shape(path, name, ncol, nrow, form, ntype)
        size, is_complex = TYPES[ntype]
        A, placed = _new_matrix(nrow, ncol, is_complex), set()
        while True:
            rec = records.next()
            if len(rec) < 12:
                _fail(path, f"matrix {name!r}: a column record shorter than its three integers")
            icol, irow, nw = struct.unpack(e + "3i", rec[:12])
            body = rec[12:]
            if nw < 0 or len(body) != 4 * nw:
                _fail(path, f"matrix {name!r}, column {icol}: {len(body)} bytes for {nw} words")
            if icol == ncol + 1:
                break
            if (4 * nw) % size:
                _fail(path, f"matrix {name!r}, column {icol}: {nw} words do not hold whole values")
            values = np.frombuffer(body, dtype=(e + ("f4" if size == 4 else "f8"))).astype(float)
            _place(path, name, A, icol, irow, values, is_complex, placed)
        _store(path, out, name, form, A)
    if not out:
        _fail(path, "no matrix in it")
    return out


def _store(path, out: dict, name: str, form: int, A: np.ndarray) -> None:
    if name in out:
        _fail(path, f"matrix {name!r} appears twice")
    if not name:
        _fail(path, "a matrix without a name")
    out[name] = A


# ---- ASCII --------------------------------------------------------------------------------------
_FORMAT = re.compile(r"1P,\s*(\d+)E(\d+)\.(\d+)", re.I)


def _ascii_number(path, text: str) -> float:
    t = text.strip().upper().replace("D", "E")
    # a three-digit exponent drops the E in Fortran's Ew.d edit: 1.234-100
    t = re.sub(r"(?<=[0-9.])([+-]\d{3})$", r"E\1", t)
    try:
        v = float(t)
    except ValueError:
        _fail(path, f"{text.strip()!r} is not a number")
    if not math.isfinite(v):
        _fail(path, f"{text.strip()!r} is not a finite number")
    return v


def _ints(path, line: str, count: int, what: str) -> list[int]:
    fields = [line[8 * i:8 * i + 8] for i in range(count)]
    try:
        return [int(f) for f in fields]
    except ValueError:
        _fail(path, f"{what} {line.rstrip()!r} does not start with {count} integers of 8 columns")


def _read_ascii(path, text: str) -> dict[str, np.ndarray]:
    lines = text.splitlines()
    i, out = 0, {}
    while i < len(lines):
        if not lines[i].strip():
            i += 1
            continue
        head = lines[i]
        ncol, nrow, form, ntype = _ints(path, head, 4, "header")
        name = head[32:40].strip()
        match = _FORMAT.search(head[40:])
        if not match:
            _fail(path, f"matrix {name!r}: no value format (e.g. 1P,3E23.16) in its header")
        per_line, width = int(match.group(1)), int(match.group(2))
        if not (1 <= per_line <= 20 and 8 <= width <= 40):
            _fail(path, f"matrix {name!r}: value format {match.group(0)!r} out of range")
        _matrix_shape(path, name, ncol, nrow, form, ntype)
        _, is_complex = TYPES[ntype]
        A, placed = _new_matrix(nrow, ncol, is_complex), set()
        i += 1
        while True:
            if i >= len(lines):
                _fail(path, f"matrix {name!r} is truncated (no closing column record)")
            icol, irow, nw = _ints(path, lines[i], 3, "column record")
            i += 1
            if nw < 0 or nw > 2 * nrow + 2:
                _fail(path, f"matrix {name!r}, column {icol}: {nw} words")
            n_lines = -(-nw // per_line)
            if i + n_lines > len(lines):
                _fail(path, f"matrix {name!r} is truncated (column {icol} has fewer value lines than its {nw} words)")
            values = []
            for line in lines[i:i + n_lines]:
                for k in range(min(per_line, nw - len(values))):
                    field = line[k * width:(k + 1) * width]
                    if len(field) != width or not field.strip():
                        _fail(path, f"matrix {name!r}, column {icol}: a value line ends early (a field shorter "
                                    f"than {width} characters)")
                    values.append(_ascii_number(path, field))
            i += n_lines
            if icol == ncol + 1:
                break
            _place(path, name, A, icol, irow, np.array(values, float), is_complex, placed)
        _store(path, out, name, form, A)
    if not out:
        _fail(path, "no matrix in it")
    return out


def read_output4(path: str | Path) -> dict[str, np.ndarray]:
    """Every matrix of an OUTPUT4 file, ASCII or binary: name → (n_rows, n_cols) float or complex
    array (single precision widened to double)."""
    path = check_readable(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise FileFormatError(f"{path}: cannot read: {exc.strerror or exc}") from None
    if len(data) >= 4 and 24 in (struct.unpack("<i", data[:4])[0], struct.unpack(">i", data[:4])[0]):
        return _read_binary(path, data)
    try:
        text = data.decode("ascii")
    except UnicodeDecodeError:
        _fail(path, "neither a binary OUTPUT4 file (first record 24 bytes) nor ASCII text")
    return _read_ascii(path, text)


# ---- writing ------------------------------------------------------------------------------------
def fortran_e(value: float, width: int, digits: int) -> str:
    """``value`` in Fortran's 1P,Ew.d edit: one digit before the point, a two-digit exponent with E,
    a three-digit one without (what Nastran writes)."""
    text = f"{value:.{digits}E}"
    mantissa, exponent = text.split("E")
    e = int(exponent)
    body = f"{mantissa}E{e:+03d}" if abs(e) < 100 else f"{mantissa}{e:+04d}"
    if len(body) > width:
        raise ValueError(f"{value!r} does not fit E{width}.{digits}")
    return body.rjust(width)


def _columns(A: np.ndarray):
    """(icol, first row, values) of each non-null column (1-based), values from the first to the
    last non-zero row."""
    for j in range(A.shape[1]):
        nz = np.flatnonzero(A[:, j])
        if nz.size:
            yield j + 1, int(nz[0]) + 1, A[nz[0]:nz[-1] + 1, j]


def _words(values: np.ndarray, is_complex: bool) -> np.ndarray:
    if not is_complex:
        return np.asarray(values, float)
    out = np.empty(2 * len(values))
    out[0::2], out[1::2] = values.real, values.imag
    return out


def _form(A: np.ndarray) -> int:
    if A.shape[0] != A.shape[1]:
        return 2
    return 6 if np.array_equal(A, A.T) else 1


def output4_bytes(matrices: dict[str, np.ndarray], binary: bool, double: bool = True, endian: str = "<") -> bytes:
    """The OUTPUT4 file of ``matrices`` (name → 2-D real or complex array), dense columns."""
    chunks = []
    for name, A in matrices.items():
        A = np.asarray(A)
        if not NAME_PATTERN.match(name):
            raise ValueError(f"matrix name {name!r}: one to eight letters, digits or _, starting with a letter")
        if A.ndim != 2 or A.size == 0 or not np.all(np.isfinite(A)):
            raise ValueError(f"matrix {name!r} must be a finite non-empty 2-D array")
        is_complex = np.iscomplexobj(A)
        ntype = (4 if double else 3) if is_complex else (2 if double else 1)
        nrow, ncol = A.shape
        form = _form(A)
        if binary:
            def record(payload: bytes) -> bytes:
                n = struct.pack(endian + "i", len(payload))
                return n + payload + n
            real = endian + ("f8" if double else "f4")
            chunks.append(record(struct.pack(endian + "4i", ncol, nrow, form, ntype) + name.ljust(8).encode()))
            per_value = 2 if double else 1
            for icol, irow, values in _columns(A):
                words = _words(values, is_complex).astype(real)
                chunks.append(record(struct.pack(endian + "3i", icol, irow, per_value * len(words)) + words.tobytes()))
            chunks.append(record(struct.pack(endian + "3i", ncol + 1, 1, per_value) + np.ones(1, real).tobytes()))
        else:
            per_line, width, digits = (3, 23, 16) if double else (5, 16, 9)
            lines = [f"{ncol:8d}{nrow:8d}{form:8d}{ntype:8d}{name:<8s}1P,{per_line}E{width}.{digits}"]

            def column(icol, irow, words):
                lines.append(f"{icol:8d}{irow:8d}{len(words):8d}")
                for k in range(0, len(words), per_line):
                    lines.append("".join(fortran_e(float(w), width, digits) for w in words[k:k + per_line]))
            for icol, irow, values in _columns(A):
                column(icol, irow, _words(values, is_complex))
            column(ncol + 1, 1, np.ones(1))
            chunks.append(("\n".join(lines) + "\n").encode("ascii"))
    return b"".join(chunks)


def write_output4(path: str | Path, matrices: dict[str, np.ndarray], binary: bool = False, double: bool = True,
                  endian: str = "<") -> None:
    """Write ``matrices`` to an OUTPUT4 file (atomically)."""
    data = output4_bytes(matrices, binary, double, endian)
    with atomic_path(path) as tmp:
        Path(tmp).write_bytes(data)
