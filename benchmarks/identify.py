"""Speed of identification, measured against bare MuJoCo stepping of the same model in the same run.

    python benchmarks/identify.py [--repeat N]

Prints one JSON object: for the rigid and the elastic G5 model, steps per second of bare MuJoCo
(``mj_step`` with ``nstep``, pure C) and of the project's simulation loop with and without
aerodynamics, their ratios, and the wall time of one full identification (trim + 26 runs: reference
and six DOFs at two amplitudes, with and without air) at the reference point.  Also one operating
point of the articulated G5 (flap hinges free: its 7 runs with air at the first amplitude again at
half the step for the time-step extrapolation, 33 runs) against the rigid one, measured in the same
run (target ≤ 2×); and one rigid operating point at 400 kW of shaft power with ``unsteady-inflow``
(blade-element momentum trim, Pitt–Peters states in every step) against ``unsteady`` at the same
trim (target ≤ 1.3×).  And one rigid and one elastic operating point with both identification
methods, interleaved in the same run: full over fast (the targets: ≥ 3× rigid, ≥ 4× elastic).
Everything but that last block runs the full method (``--method full``), as measured before the fast
one became the default.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from dataclasses import replace
from pathlib import Path

import mujoco

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tmflutter.identify import identify  # noqa: E402
from tmflutter.inputs.case import Case  # noqa: E402
from tmflutter.inputs.propeller import load_propeller  # noqa: E402
from tmflutter.model.mjmodel import build_model  # noqa: E402
from tmflutter.model.simulate import Trajectory, simulate  # noqa: E402
from tmflutter.model.trim import trim_rotor  # noqa: E402
from tmflutter.units import DEG_TO_RAD  # noqa: E402


def best_rate(fn, n_steps: int, repeat: int) -> float:
    """Best of ``repeat`` runs, in steps per second."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return n_steps / best


def stepping(prop, settings, blades: str, n: int, repeat: int) -> dict:
    """Steps per second of one blade model: bare MuJoCo and the project's loop with and without air."""
    op = prop.reference
    cm = build_model(prop, 30 * DEG_TO_RAD, blades, settings)
    dt = cm.timestep_s
    traj = Trajectory.still(n, dt)
    data = mujoco.MjData(cm.model)
    data.qvel[cm.spin_dof] = prop.spin_sign * op.rotor_speed_rad_s

    def bare():
        mujoco.mj_step(cm.model, data, nstep=n)

    def loop(density, aero_model):
        return lambda: simulate(cm, traj, op.rotor_speed_rad_s, prop.spin_sign, op.airspeed_m_s, density, aero_model)

    t0 = time.perf_counter()
    loop(1.225, "unsteady")()  # first call: numba loads its cache (or compiles)
    first_call = time.perf_counter() - t0
    rates = {}
    # interleave the measurements so that machine noise hits all of them alike
    for _ in range(repeat):
        for name, fn in (("bare_mujoco", bare), ("loop_no_air", loop(0.0, "quasi-steady")),
                         ("aero_quasi_steady", loop(1.225, "quasi-steady")), ("aero_unsteady", loop(1.225, "unsteady"))):
            rates[name] = max(rates.get(name, 0.0), best_rate(fn, n, 1))
    return {
        "model": {"blades": blades, "nv": int(cm.model.nv), "nbody": int(cm.model.nbody),
                  "sections": int(cm.sections.n_sections), "timestep_s": dt},
        "steps_per_second": {k: round(v) for k, v in rates.items()},
        "ratio_to_bare": {k: round(v / rates["bare_mujoco"], 3) for k, v in rates.items() if k != "bare_mujoco"},
        "first_simulation_call_s": round(first_call, 3),
        "steps_per_run": int(round((settings.lead_s + settings.record_s) / dt)),
    }


def inflow_timing(prop, settings, repeat: int) -> dict:
    """Wall time of one rigid operating point at 400 kW (trim + 26 runs, one process) with and
    without induced inflow, interleaved, best of ``repeat``; the trim alone as well."""
    op = replace(prop.reference, trim="power", trim_target=400e3)
    best = {}
    for _ in range(max(2, repeat)):
        for aero in ("unsteady", "unsteady-inflow"):
            case = Case(prop, op, "rigid", aero, settings)
            t0 = time.perf_counter()
            trim_rotor(case)
            t1 = time.perf_counter()
            identify(case, jobs=1)
            t2 = time.perf_counter()
            best[f"{aero}_trim_s"] = min(best.get(f"{aero}_trim_s", float("inf")), t1 - t0)
            best[f"{aero}_s"] = min(best.get(f"{aero}_s", float("inf")), t2 - t1)
    out = {k: round(v, 3) for k, v in best.items()}
    out["ratio"] = round(best["unsteady-inflow_s"] / best["unsteady_s"], 3)
    return {"blades": "rigid", "trim": "power:400000", "jobs": 1, "identification_wall_s": out,
            "ratio": out["ratio"]}


def method_timing(prop, settings, repeat: int) -> dict:
    """Wall time of one operating point (trim included, one process) with ``--method full`` and
    ``fast``, interleaved, best of ``repeat``, and full over fast, rigid and elastic blades."""
    out = {}
    for blades in ("rigid", "elastic"):
        best = {}
        for _ in range(max(2, repeat) if blades == "rigid" else max(1, repeat // 2)):
            for method in ("full", "fast"):
                case = Case(prop, prop.reference, blades, "unsteady", replace(settings, method=method))
                t0 = time.perf_counter()
                identify(case, jobs=1)
                best[method] = min(best.get(method, float("inf")), time.perf_counter() - t0)
        out[blades] = {"full_s": round(best["full"], 3), "fast_s": round(best["fast"], 3),
                       "ratio": round(best["full"] / best["fast"], 3)}
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    prop, settings = load_propeller(ROOT / "propeller_models" / "g5.toml")
    # the figures before "methods" are the full method's (26 runs), as they were measured before
    # the fast one became the default; "methods" compares the two
    settings = replace(settings, method="full")
    op = prop.reference
    out = {"benchmark": "identify",
           "machine": {"cpus": os.cpu_count(), "python": platform.python_version(), "mujoco": mujoco.__version__}}
    out["rigid"] = stepping(prop, settings, "rigid", 20000, args.repeat)
    out["elastic"] = stepping(prop, settings, "elastic", 5000, max(2, args.repeat // 2))
    for blades, cases in (("rigid", (("unsteady", 1), ("unsteady", 2), ("quasi-steady", 1), ("quasi-steady", 2))),
                          ("elastic", (("unsteady", 2), ("unsteady", 1)))):
        walls = {}
        for aero_model, jobs in cases:
            t0 = time.perf_counter()
            identify(Case(prop, op, blades, aero_model, settings), jobs=jobs)
            walls[f"{aero_model}_jobs{jobs}_s"] = round(time.perf_counter() - t0, 3)
        out[blades]["identification_wall_s"] = walls
    out["identification_runs"] = 26
    articulated, art_settings = load_propeller(ROOT / "propeller_models" / "g5_articulated.toml")
    art_settings = replace(art_settings, method="full")
    walls = {}
    best = {}
    for _ in range(max(2, args.repeat // 2)):  # interleaved: machine noise hits both alike
        for name, (p, s) in (("rigid_hub", (prop, settings)), ("articulated", (articulated, art_settings))):
            t0 = time.perf_counter()
            identify(Case(p, p.reference, "rigid", "unsteady", s), jobs=1)
            best[name] = min(best.get(name, float("inf")), time.perf_counter() - t0)
    for name, value in best.items():
        walls[f"{name}_s"] = round(value, 3)
    walls["ratio"] = round(walls["articulated_s"] / walls["rigid_hub_s"], 3)
    out["flapping_hub"] = {"blades": "rigid", "aero_model": "unsteady", "jobs": 1, "identification_wall_s": walls,
                           "runs": {"rigid_hub": 26, "articulated": 33}}
    out["inflow"] = inflow_timing(prop, settings, max(1, args.repeat // 2))
    out["methods"] = method_timing(prop, settings, args.repeat)
    out["targets"] = {"fast_rigid_ratio_min": 3.0, "fast_elastic_ratio_min": 4.0, "rigid_aero_ratio_min": 0.5,
                      "rigid_operating_point_max_s": 5.0,
                      "elastic_operating_point_jobs2_max_s": 30.0, "articulated_to_rigid_max": 2.0,
                      "inflow_to_unsteady_max": 1.3}
    rigid, elastic = out["rigid"], out["elastic"]
    out["targets_met"] = bool(min(rigid["ratio_to_bare"]["aero_quasi_steady"], rigid["ratio_to_bare"]["aero_unsteady"]) >= 0.5
                              and max(rigid["identification_wall_s"].values()) <= 5.0
                              and elastic["identification_wall_s"]["unsteady_jobs2_s"] <= 30.0
                              and walls["ratio"] <= 2.0 and out["inflow"]["ratio"] <= 1.3
                              and out["methods"]["rigid"]["ratio"] >= 3.0 and out["methods"]["elastic"]["ratio"] >= 4.0)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
