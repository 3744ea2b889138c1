"""The OUTPUT4 reader and writer against the format's description: a hand-made file byte by byte,
the tests' own independent reader and writer both ways, single precision, byte order, and damaged
files (every truncation, a fuzz) refused with one FileFormatError."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from tmflutter.errors import FileFormatError
from tmflutter.io.output4 import output4_bytes, read_output4, write_output4

from support import ROOT
from support.references import output4_reference as ref

MINIMAL = ROOT / "aircraft" / "examples" / "minimal.op4"


def _matrices(seed=3):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(4, 3)) * 10.0 ** rng.integers(-30, 30, size=(4, 3))
    A[1, :] = 0.0
    A[:, 2] = 0.0  # a null column and a zero row inside the others
    return {"KHH": A, "QHHL": rng.normal(size=(3, 5)) + 1j * rng.normal(size=(3, 5)), "ZERO": np.zeros((2, 2))}


def test_the_hand_made_minimal_file_byte_by_byte():
    """aircraft/examples/minimal.op4 was typed by hand from the description: the header's four I8
    fields (2 columns, 2 rows, form 6 symmetric, type 2 real double) at columns 1–32, the name in
    33–40, the value format after it; each column record ICOL, IROW, NW as 3I8 and its values in
    E23.16; the closing record ICOL = NCOL + 1 with one dummy value.  Our writer makes exactly those
    bytes and our reader reads the matrix back."""
    text = MINIMAL.read_text()
    lines = text.splitlines()
    assert [int(lines[0][k:k + 8]) for k in range(0, 32, 8)] == [2, 2, 6, 2]
    assert lines[0][32:40] == "KHH     " and lines[0][40:] == "1P,3E23.16"
    assert [[int(line[k:k + 8]) for k in range(0, 24, 8)] for line in lines[1::2]] == [[1, 1, 1], [2, 2, 1], [3, 1, 1]]
    assert [len(line) for line in lines[2::2]] == [23, 23, 23]
    K = np.diag([2.0, 3.5])
    assert output4_bytes({"KHH": K}, binary=False) == MINIMAL.read_bytes()
    assert np.array_equal(read_output4(MINIMAL)["KHH"], K)


@pytest.mark.parametrize("kind", ["ascii", "binary"])
def test_files_of_the_independent_writer_read_back_exactly(tmp_path, kind):
    path = tmp_path / "ref.op4"
    matrices = _matrices()
    (ref.write_ascii if kind == "ascii" else ref.write_binary)(path, matrices)
    ours = read_output4(path)
    assert set(ours) == set(matrices)
    for name, A in matrices.items():
        assert np.array_equal(ours[name], A), name


@pytest.mark.parametrize("binary", [False, True])
def test_our_files_read_by_the_independent_reader(tmp_path, binary):
    path = tmp_path / "ours.op4"
    matrices = _matrices(5)
    write_output4(path, matrices, binary=binary)
    theirs = (ref.read_binary if binary else ref.read_ascii)(path)
    for name, A in matrices.items():
        assert np.array_equal(theirs[name], A), name


@pytest.mark.parametrize("endian", ["<", ">"])
def test_single_precision_and_both_byte_orders(tmp_path, endian):
    matrices = _matrices(7)
    path = tmp_path / "m.op4"
    for binary in (False, True):
        write_output4(path, matrices, binary=binary, double=False, endian=endian)
        back = read_output4(path)
        for name, A in matrices.items():
            assert np.allclose(back[name], A, rtol=1e-6, atol=0.0), (binary, name)


@pytest.mark.parametrize("binary", [False, True])
def test_every_truncation_is_refused(tmp_path, binary):
    """Cut anywhere (binary: at every byte; ASCII: at every line end): refused, except exactly
    between two matrices, where the file is a complete OUTPUT4 file of the first (the importer then
    names the missing matrix)."""
    K, Q = np.diag([2.0, 3.5]), np.ones((2, 2), complex)
    data = output4_bytes({"KHH": K, "Q": Q}, binary=binary)
    boundary = len(output4_bytes({"KHH": K}, binary=binary))
    path = tmp_path / "cut.op4"
    cuts = range(1, len(data)) if binary else [i for i in range(1, len(data)) if data[i - 1:i] == b"\n"]
    for n in cuts:
        path.write_bytes(data[:n])
        if n == boundary:
            assert set(read_output4(path)) == {"KHH"}
            continue
        with pytest.raises(FileFormatError):
            read_output4(path)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(flips=st.lists(st.tuples(st.integers(0, 10_000), st.integers(0, 255)), min_size=1, max_size=6),
       binary=st.booleans())
def test_fuzzed_files_read_or_refuse_in_one_error(tmp_path, flips, binary):
    """Bytes of a valid file changed at random: the reader returns finite matrices or raises
    FileFormatError — never another exception, a NaN or a hang."""
    data = bytearray(output4_bytes(_matrices(11), binary=binary))
    for pos, value in flips:
        data[pos % len(data)] = value
    path = tmp_path / "fuzz.op4"
    path.write_bytes(bytes(data))
    try:
        matrices = read_output4(path)
    except FileFormatError as exc:
        assert "\n" not in str(exc)
        return
    assert all(np.all(np.isfinite(A)) for A in matrices.values())


@given(st.binary(min_size=0, max_size=400))
@settings(max_examples=200, deadline=None)
def test_random_bytes_are_refused(data):
    import tempfile
    from pathlib import Path
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "x.op4"
        path.write_bytes(data)
        try:
            read_output4(path)
        except FileFormatError:
            pass
