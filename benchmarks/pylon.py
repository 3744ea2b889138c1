"""Speed of the pylon stability map, against a batched eigensolution of the same points in the same run.

    python benchmarks/pylon.py

Prints one JSON object: wall time of a 200 × 200 stability map of rigid G5 (unsteady), with its
vertex search, and of one batched in-vacuo eigensolution of the same 40 000 support points
(numpy's LAPACK loop) as the baseline.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tmflutter.analysis.flutter import quadratic_eigenvalues  # noqa: E402
from tmflutter.analysis.pylon import find_f_stab, gyroscopic, pylon_modes, stability_map  # noqa: E402
from tmflutter.identify import identify  # noqa: E402
from tmflutter.inputs.case import Case  # noqa: E402
from tmflutter.inputs.propeller import load_propeller  # noqa: E402
from tmflutter.inputs.pylon import PylonModel  # noqa: E402


def best(fn, repeat=3):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main():
    prop, settings = load_propeller("g5")
    tm = identify(Case(prop, prop.reference, "rigid", "unsteady", settings))
    model = PylonModel()
    f = model.grid.frequencies_hz
    fp, fy = np.meshgrid(f, f)
    K = model.stiffness(fp, fy)
    stability_map(tm, model)  # warm-up
    out = {
        "benchmark": "pylon",
        "grid": [len(f), len(f)],
        "map_with_vertex_s": round(best(lambda: stability_map(tm, model)), 3),
        "map_modes_only_s": round(best(lambda: pylon_modes(tm, model, fp, fy)), 3),
        "vertex_search_s": round(best(lambda: find_f_stab(tm, model)), 3),
        "baseline_one_batched_eig_s": round(best(lambda: quadratic_eigenvalues(
            np.broadcast_to(model.inertia, K.shape), np.broadcast_to(gyroscopic(tm), K.shape), K)), 3),
        "target_map_s": 2.0,
    }
    out["map_over_baseline"] = round(out["map_with_vertex_s"] / out["baseline_one_batched_eig_s"], 2)
    out["target_met"] = out["map_with_vertex_s"] <= 2.0
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
