"""Wall time of the sensitivity study on this machine, by stage, against bare MuJoCo stepping of the
same simulations and against the full identification method, both measured in the same run.

    python benchmarks/sensitivity.py [--study paper|quick] [--jobs N] [--dir DIR] [--no-full]

Runs the study from an empty cache (in a temporary directory, or DIR if given — then an existing
cache there is reused and the figures say so) with the default (fast) identification and prints one
JSON object: the wall time; the time the workers spent in each stage (identification of rigid and
of elastic configurations, pylon vertex, aircraft p-k sweep) and in writing the outputs; the floor
set by bare ``mj_step`` of every step the full method would simulate, spread over the workers;
and the study's results (``sensitivity.csv`` as rows).

Then the study's two nominal configurations (rigid and elastic) again from an empty cache with
``--method full``: their identification time per operating point, with the fast run's own per
blade model, estimates the full study's wall time — the fast wall time plus, per blade model, the
difference of the two per-operating-point times × the study's operating points / N workers (the
targets: fast ≤ 4 min and ≥ 3.5× faster for the paper study with two workers).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import mujoco

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tmflutter.model.mjmodel import build_model  # noqa: E402
from tmflutter.study.kind import StudyRequest  # noqa: E402
from tmflutter.study.outputs import write_outputs  # noqa: E402
from tmflutter.study.registry import kind_named  # noqa: E402
from tmflutter.study.run import run_study  # noqa: E402
from tmflutter.units import DEG_TO_RAD  # noqa: E402

TARGET_S = 4 * 60.0  # the paper study in at most 4 minutes on this 2-core machine (the full method: 20 min)
TARGET_RATIO = 3.5  # full over fast (docs/theory.md#fast-identification)


def bare_rate(prop, settings, blades: str, n: int = 20000) -> tuple[float, float]:
    """Best-of-three bare ``mj_step`` rate [steps/s] of a blade model, and its time step [s]."""
    cm = build_model(prop, 30 * DEG_TO_RAD, blades, settings)
    data = mujoco.MjData(cm.model)
    data.qvel[cm.spin_dof] = prop.spin_sign * prop.reference.rotor_speed_rad_s
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        mujoco.mj_step(cm.model, data, nstep=n)
        best = min(best, time.perf_counter() - t0)
    return n / best, cm.timestep_s


def full_estimate(study, inputs, fast_stats: dict, fast_wall: float, jobs: int) -> dict:
    """The full method's wall time for ``study``, estimated from its nominal configurations run with
    ``--method full`` from an empty cache now (see the module's docstring)."""
    from dataclasses import replace
    from tmflutter.conventions import BLADE_MODELS
    nominal = tuple(c for c in study.configurations if c.variant == "nominal" and c.point is None)
    counts = {b: len(study.airspeed_factors) * sum(1 for c in study.configurations if c.blades == b)
              for b in BLADE_MODELS}
    subset = replace(study, configurations=nominal,
                     settings_overrides={b: dict(study.settings_overrides.get(b, {}), method="full") for b in BLADE_MODELS})
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        sub = run_study(subset, inputs, Path(tmp) / "full", jobs=jobs, progress=True)
        sub_wall = time.perf_counter() - t0
    sub_counts = {b: len(subset.airspeed_factors) * sum(1 for c in nominal if c.blades == b) for b in BLADE_MODELS}
    per_op = {}
    extra = 0.0
    for b in BLADE_MODELS:
        if not counts[b] or not sub_counts[b]:
            continue
        t_full = sub.statistics["task_s"][f"identify_{b}"] / sub_counts[b]
        t_fast = fast_stats["task_s"][f"identify_{b}"] / counts[b]
        per_op[b] = {"full_s": round(t_full, 3), "fast_s": round(t_fast, 3), "ratio": round(t_full / t_fast, 2)}
        extra += counts[b] * (t_full - t_fast) / jobs
    estimate = fast_wall + extra
    return {"measured_configurations": [c.name for c in nominal], "measured_wall_s": round(sub_wall, 1),
            "identification_worker_s_per_operating_point": per_op, "operating_points": counts,
            "estimated_wall_s": round(estimate, 1), "ratio": round(estimate / fast_wall, 2)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--study", choices=("paper", "quick"), default="paper")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--dir", help="study directory (default: a new temporary one)")
    parser.add_argument("--no-full", action="store_true", help="skip the full-method estimate")
    args = parser.parse_args()
    study, inputs = kind_named(args.study).make(StudyRequest("g5", pylon_model="pylon",
                                                             aircraft_model="generic_turboprop"))
    prop = inputs.propeller

    # the floor: every pulse/reference run of the study stepped by bare MuJoCo, spread over the workers
    rates = {b: bare_rate(prop, inputs.settings, b) for b in ("rigid", "elastic")}
    runs_per_op = 26  # the full method: with and without air, a reference and six DOFs at two amplitudes
    floor_s = 0.0
    for config in study.configurations:
        settings = study.settings(inputs.settings, config.blades)
        dt = settings.timestep_for(config.blades)
        steps = round((settings.lead_s + settings.record_s) / dt)
        n_ops = len(study.airspeed_factors)
        if config.blades == "rigid":
            floor_s += n_ops * runs_per_op * steps / rates["rigid"][0]
        else:  # half the runs on the elastic model, the no-air half on the locked-rigid one at the same step
            floor_s += n_ops * runs_per_op / 2 * steps * (1.0 / rates["elastic"][0] + 1.0 / rates["rigid"][0])
    floor_s /= args.jobs

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(args.dir) if args.dir else Path(tmp) / "study"
        t0 = time.perf_counter()
        table = run_study(study, inputs, out, jobs=args.jobs, progress=True)
        t1 = time.perf_counter()
        write_outputs(table, out, {"propeller": "g5", "created_utc": "", "airspeeds": ""})
        t2 = time.perf_counter()
        csv_rows = table.to_csv().splitlines()
    st = table.statistics
    wall = t2 - t0
    full = None if args.no_full else full_estimate(study, inputs, st, wall, args.jobs)
    result = {
        "benchmark": "sensitivity",
        "study": study.name,
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version(), "mujoco": mujoco.__version__},
        "jobs": args.jobs,
        "configurations": len(study.configurations),
        "identifications": {"computed": st["identifications_computed"], "reused": st["identifications_reused"]},
        "wall_s": round(wall, 1),
        "target_s": TARGET_S,
        # only a paper study computed from scratch is measured against the target
        "within_target": (bool(wall <= TARGET_S) if study.name == "paper" and not st["identifications_reused"]
                          else None),
        "worker_s_by_stage": {k: round(v, 1) for k, v in st["task_s"].items()},
        "study_s": round(t1 - t0, 1),
        "write_outputs_s": round(t2 - t1, 1),
        "baseline": {"bare_mujoco_steps_per_s": {b: round(r) for b, (r, _) in rates.items()},
                     "bare_stepping_floor_full_method_s": round(floor_s, 1),
                     "wall_over_floor": round(wall / floor_s, 2)},
        "full_method": full,
        "within_ratio_target": (bool(full["ratio"] >= TARGET_RATIO) if full and study.name == "paper"
                                and not st["identifications_reused"] else None),
        "failures": table.failures,
        "sensitivity_csv": [row.split(",") for row in csv_rows],
    }
    print(json.dumps(result))


if __name__ == "__main__":
    main()
