"""Speed of the aircraft p-k sweep, against Loads Kernel's PKMethodRodden in the same run.

    python benchmarks/aircraft.py [--lk-speeds N]

Prints one JSON object: the wall time of a sweep over the generic twin turboprop's 44 elastic modes
(50 modes in the matrices) at 136 airspeeds, without and with the G5 propellers (identified here at
five airspeeds), and the time of Loads Kernel's p-k (Nastran's formulation) on the same bare
matrices at N of those speeds (default 6; it needs several seconds per speed), with ours on the
same N speeds for the per-speed ratio.  And the studies' refined sweep (every fifth speed, the grid's
own speeds only where a damping may cross zero) against the full one on the propeller's study grid
(1 m/s over the identified range): time, ratio, and the flutter point of each (the same
V_F, cheaper).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from tmflutter.analysis.aircraft.flutter import aircraft_flutter  # noqa: E402
from tmflutter.identify import identify  # noqa: E402
from tmflutter.inputs.case import Case  # noqa: E402
from tmflutter.inputs.propeller import load_propeller  # noqa: E402
from tmflutter.io.hdf5 import read_aircraft_model  # noqa: E402


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--lk-speeds", type=int, default=6)
    args = parser.parse_args()
    from support.references.loads_kernel import loads_kernel_pk
    model = read_aircraft_model("generic_turboprop")
    prop, settings = load_propeller("g5")
    ops = [replace(prop.reference, airspeed_m_s=f * prop.reference.airspeed_m_s) for f in (0.25, 0.5, 0.75, 1.0, 1.2)]
    tm = identify([Case(prop, op, "rigid", "unsteady", settings) for op in ops], jobs=2)
    speeds = np.linspace(tm.airspeed_m_s.min(), tm.airspeed_m_s.max(), 136)
    bare, t_bare = timed(lambda: aircraft_flutter(model, speeds))
    coupled, t_coupled = timed(lambda: aircraft_flutter(model, speeds, tm))
    grid = np.arange(tm.airspeed_m_s.min(), tm.airspeed_m_s.max() + 1e-9, 1.0)  # the studies' grid
    full, t_full = timed(lambda: aircraft_flutter(model, grid, tm))
    refined, t_refined = timed(lambda: aircraft_flutter(model, grid, tm, refined=True))
    subset = np.linspace(speeds[0], speeds[-1], args.lk_speeds)
    n = model.n_modes
    K = np.diag(np.where(~model.rigid, model.omega_rad_s**2, 0.0))
    D = np.diag(2 * model.damping_ratio * model.omega_rad_s) + model.gyroscopic
    _, t_lk = timed(lambda: loads_kernel_pk(np.eye(n), D, K, model.k_red[1:], model.Q_gen[1:], model.reference_chord_m,
                                            1.225, subset))
    _, t_ours_subset = timed(lambda: aircraft_flutter(model, subset))
    out = {
        "benchmark": "aircraft",
        "modes": n, "tracked_elastic_modes": int(np.sum(~model.rigid)), "airspeeds": len(speeds),
        "sweep_bare_s": round(t_bare, 3), "sweep_with_propellers_s": round(t_coupled, 3),
        "V_F_m_s": coupled.V_F_m_s, "critical_mode": coupled.critical_label,
        "loads_kernel_speeds": args.lk_speeds, "loads_kernel_s": round(t_lk, 3),
        "ours_same_speeds_s": round(t_ours_subset, 3),
        "speedup_per_speed": round((t_lk / args.lk_speeds) / (t_bare / len(speeds)), 1),
        "study_sweep": {"airspeeds": len(grid), "full_s": round(t_full, 3), "refined_s": round(t_refined, 3),
                        "refined_airspeeds_solved": len(refined.sweep.airspeed_m_s),
                        "ratio": round(t_full / t_refined, 2), "V_F_full_m_s": full.V_F_m_s,
                        "V_F_refined_m_s": refined.V_F_m_s},
        "targets": {"sweep_max_s": 10.0, "speedup_min": 5.0, "refined_ratio_min": 2.0},
    }
    out["targets_met"] = bool(max(t_bare, t_coupled) <= 10.0 and out["speedup_per_speed"] >= 5.0
                              and out["study_sweep"]["ratio"] >= 2.0
                              and abs(refined.V_F_m_s - full.V_F_m_s) <= 1e-9 * full.V_F_m_s)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
