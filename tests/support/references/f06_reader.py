"""A reader of Nastran f06 flutter summaries of the tests' own, written from the layout (the
FLUTTER SUMMARY heading, POINT/MACH/DENSITY RATIO/METHOD line, the column heading and one row of
seven numbers per velocity) — not from the library's writer."""

import re

ROW = re.compile(r"^\s*(" + r"\s+".join([r"[-+]?\d\.\d+E[-+]\d+"] * 7) + r")\s*$")


def read_flutter_summary(text):
    """[(point, mach, density ratio, method, [row dicts])] in file order."""
    blocks, current = [], None
    for line in text.splitlines():
        head = re.search(r"POINT =\s*(\d+)\s+MACH NUMBER =\s*(\S+)\s+DENSITY RATIO =\s*(\S+)\s+METHOD =\s*(\S+)", line)
        if head:
            current = (int(head.group(1)), float(head.group(2)), float(head.group(3)), head.group(4), [])
            blocks.append(current)
            continue
        match = ROW.match(line)
        if match and current is not None:
            k, ik, v, g, f, re_p, im_p = (float(x) for x in match.group(1).split())
            current[4].append({"KFREQ": k, "1./KFREQ": ik, "VELOCITY": v, "DAMPING": g, "FREQUENCY": f,
                               "REAL": re_p, "IMAG": im_p})
    return blocks
