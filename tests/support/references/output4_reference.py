"""An OUTPUT4 reader and writer of the tests' own, written from the format's description (the DMAP
module OUTPUT4), not from the library: binary records through scipy's Fortran-file reader and
writer, ASCII by a regular expression for the Ew.d fields.  It writes every column whole (IROW = 1,
NW = all rows), a layout the library's writer never makes (it skips null columns and leading
zeros), so each side reads a layout the other did not write."""

import re

import numpy as np
from scipy.io import FortranFile

NUMBER = re.compile(r"[-+ ]?\d\.\d+(?:E[-+]\d\d|[-+]\d{3})")


def _type(A, double):
    return {(False, False): 1, (False, True): 2, (True, False): 3, (True, True): 4}[(np.iscomplexobj(A), double)]


def _words(column, is_complex):
    if not is_complex:
        return np.asarray(column, float)
    return np.column_stack([column.real, column.imag]).ravel()


def write_binary(path, matrices, double=True):
    real = "<f8" if double else "<f4"
    with FortranFile(path, "w", header_dtype=np.uint32) as f:
        for name, A in matrices.items():
            nrow, ncol = A.shape
            is_complex = np.iscomplexobj(A)
            f.write_record(np.array([ncol, nrow, 2, _type(A, double)], "<i4"),
                           np.frombuffer(name.ljust(8).encode(), np.uint8))
            per_word = 2 if double else 1
            for j in range(ncol):
                words = _words(A[:, j], is_complex).astype(real)
                f.write_record(np.array([j + 1, 1, per_word * len(words)], "<i4"), words)
            f.write_record(np.array([ncol + 1, 1, per_word], "<i4"), np.ones(1, real))


def _e23(x):
    text = np.format_float_scientific(x, precision=16, unique=False, exp_digits=2).upper()
    return text.rjust(23)


def write_ascii(path, matrices):
    out = []
    for name, A in matrices.items():
        nrow, ncol = A.shape
        is_complex = np.iscomplexobj(A)
        out.append("%8d%8d%8d%8d%-8s1P,3E23.16" % (ncol, nrow, 2, _type(A, True), name))
        for j in list(range(ncol)) + [ncol]:
            words = _words(A[:, j], is_complex) if j < ncol else np.ones(1)
            out.append("%8d%8d%8d" % (j + 1, 1, len(words)))
            out += ["".join(_e23(w) for w in words[k:k + 3]) for k in range(0, len(words), 3)]
    with open(path, "w") as f:
        f.write("\n".join(out) + "\n")


def _assemble(nrow, ncol, ntype, columns):
    A = np.zeros((nrow, ncol), complex if ntype > 2 else float)
    for icol, irow, words in columns:
        values = words[0::2] + 1j * words[1::2] if ntype > 2 else words
        A[irow - 1:irow - 1 + len(values), icol - 1] = values
    return A


def read_binary(path):
    out = {}
    with FortranFile(path, "r", header_dtype=np.uint32) as f:
        while True:
            try:
                head = f.read_record(np.uint8)
            except (EOFError, TypeError):
                return out
            ncol, nrow, _, ntype = np.frombuffer(head[:16].tobytes(), "<i4")
            name = head[16:24].tobytes().decode().strip()
            real = "<f8" if ntype in (2, 4) else "<f4"
            columns = []
            while True:
                rec = f.read_record(np.uint8).tobytes()
                icol, irow, _ = np.frombuffer(rec[:12], "<i4")
                if icol == ncol + 1:
                    break
                columns.append((icol, irow, np.frombuffer(rec[12:], real).astype(float)))
            out[name] = _assemble(nrow, ncol, ntype, columns)


def read_ascii(path):
    lines = open(path).read().splitlines()
    out, i = {}, 0
    while i < len(lines):
        head = lines[i]
        ncol, nrow, _, ntype = (int(head[k:k + 8]) for k in range(0, 32, 8))
        name = head[32:40].strip()
        i += 1
        columns = []
        while True:
            icol, irow, nw = (int(lines[i][k:k + 8]) for k in range(0, 24, 8))
            i += 1
            words = []
            while len(words) < nw:
                words += [float(re.sub(r"(\d)([-+]\d{3})$", r"\1E\2", t.strip())) for t in NUMBER.findall(lines[i])]
                i += 1
            if icol == ncol + 1:
                break
            columns.append((icol, irow, np.array(words)))
        out[name] = _assemble(nrow, ncol, ntype, columns)
    return out
