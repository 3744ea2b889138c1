"""A reader of large-field Nastran bulk data of the tests' own (DMIG and CORD2R), written from the
card layout: ``NAME*`` in columns 1–8, four 16-column fields per line, ``*`` continuation lines."""

import numpy as np


def cards(text):
    """[(card name, [fields as text])] of the large-field entries, comments skipped."""
    out = []
    for line in text.splitlines():
        if line.startswith("$") or not line.strip():
            continue
        head = line[:8].strip()
        fields = [line[8 + 16 * k:24 + 16 * k].strip() for k in range(4)]
        if head.startswith("*") and out:
            out[-1][1].extend(fields)
        else:
            out.append((head.rstrip("*"), fields))
    return out


def dmig_matrices(text, size=6):
    """name → (size × size) real matrix of the DMIG entries at one grid (components 1–6)."""
    out = {}
    for name, f in cards(text):
        if name != "DMIG":
            continue
        matrix = f[0]
        if f[1] == "0":  # the header entry
            assert f[2] == "1" and f[3] == "2", "square, real double expected"
            out[matrix] = np.zeros((size, size))
            continue
        col = int(f[2]) - 1
        rest = f[4:]
        for k in range(0, len(rest) - 2, 4):
            if rest[k]:
                out[matrix][int(rest[k + 1]) - 1, col] = float(rest[k + 2])
    return out
