"""Reference files of every study kind, written by the code before the study-kind refactor.

Run with PYTHONPATH pointing at the old tree:  python make_refs_old.py OUTDIR

1. keys/<kind>.json: each kind's full default grid — configuration names in order, the
   identification task keys and the evaluation keys with the code fingerprint held at a constant
   (the keys then depend on the inputs only, which is what must not change).
2. runs/<kind>/: the files of a reduced grid run through the command line (serially, in process),
   CSV, JSON and the --json output on stdout.
"""

import contextlib
import io
import json
import shutil
import sys
from dataclasses import replace
from pathlib import Path

OUT = Path(sys.argv[1])
FIXED = "fingerprint-held-constant"

import tmflutter.study.tasks as tasks_mod  # noqa: E402

tasks_mod.code_fingerprint = lambda entries: FIXED

from tmflutter.identify import inputs_digest  # noqa: E402
from tmflutter.study import definition as d  # noqa: E402
from tmflutter.study.definition import Study, StudyInputs, HubSetting, Configuration  # noqa: E402
from tmflutter.study.run import prepare  # noqa: E402
from tmflutter.study.tasks import evaluation_key, study_tasks  # noqa: E402
from tmflutter.study.wingtip import rotor_at, wingtip_model_digest, wingtip_rotor  # noqa: E402
from tmflutter.study.interactions import interactions_study  # noqa: E402
from tmflutter.study.screening import morris_study  # noqa: E402


def keys_of(study, inputs):
    study, inputs = prepare(study, inputs)
    tasks, failures = study_tasks(study, inputs)
    ident = sorted({t.key for ts in tasks.values() for t in ts})
    evaluate = {}
    rotor = wingtip_rotor(inputs) if study.kind == "wingtip" else None
    for config, ts in tasks.items():
        if not ts:
            continue
        digest = inputs_digest([t.case for t in ts])
        if study.kind == "wingtip":
            key = evaluation_key(digest, inputs.pylon,
                                 wingtip_model_digest(inputs, config, rotor_at(rotor, config.rpm_fraction)), 0,
                                 study.speed_step_m_s)
        else:
            key = evaluation_key(digest, inputs.pylon, inputs.aircraft_sha256 if study.aircraft else "none",
                                 study.reference_index, study.speed_step_m_s)
        evaluate[config.name] = key
    return {"configurations": [c.name for c in study.configurations], "identify": ident, "evaluate": evaluate,
            "failures": failures,
            "inputs_sha256": {c.name: [t.inputs_sha256 for t in ts] for c, ts in tasks.items()}}


def write_keys():
    (OUT / "keys").mkdir(parents=True, exist_ok=True)
    base = StudyInputs.from_files()
    studies = {name: (Study.named(name, base.variants), base) for name in ("paper", "quick", "flap", "thrust")}
    wt = StudyInputs.for_wingtip()
    studies["wingtip"] = (Study.named("wingtip", wt.variants), wt)
    studies["interactions"] = (interactions_study(base), base)
    studies["interactions_rigid_quick"] = (interactions_study(base, blades="rigid", quick=True), base)
    studies["morris"] = (morris_study(base), base)
    studies["morris_rigid_quick"] = (morris_study(base, blades="rigid", quick=True), base)
    for name, (study, inputs) in studies.items():
        print("keys", name, flush=True)
        (OUT / "keys" / f"{name}.json").write_text(json.dumps(keys_of(study, inputs), indent=1) + "\n")


REDUCED_FLAP = (HubSetting("articulated", 0.12, 1.1, 0.0), HubSetting("articulated", 0.0, None, 0.05),
                HubSetting("gimbal", 0.0, 1.3, 0.1, delta3_deg=15.0))
REDUCED_THRUST = (Configuration("nominal", "rigid", aero_model="unsteady", trim=("windmilling", None)),
                  Configuration("nominal", "rigid", aero_model="unsteady-inflow", trim=("power", 400e3)))


def run_cli(name, argv, cache_from=None):
    from tmflutter.cli import main
    out = OUT / "runs" / name
    if out.exists():
        shutil.rmtree(out)
    if cache_from is not None:
        shutil.copytree(OUT / "runs" / cache_from / "cache", out / "cache")
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = main(["sensitivity"] + argv + ["--json", "--quiet", "-o", str(out)])
    print(name, "exit", code, flush=True)
    sys.stderr.write(stderr.getvalue()[-3000:])
    (out / "stdout.json").write_text(stdout.getvalue())
    (out / "exit_code").write_text(f"{code}\n")
    files = sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.is_file())
    (out / "files.txt").write_text("\n".join(files) + "\n")


def write_runs():
    run_cli("quick", ["--study", "quick"])
    d.flap_configurations = lambda: tuple(Configuration("nominal", "rigid", h) for h in REDUCED_FLAP)
    run_cli("flap", ["--study", "flap"])
    d.thrust_configurations = lambda: REDUCED_THRUST
    d.THRUST_AIRSPEED_FACTORS = (0.75, 1.0)
    run_cli("thrust", ["--study", "thrust"])
    run_cli("wingtip", ["--study", "wingtip", "--nacelle-scales", "0.15", "--rpm-fractions", "0.9",
                        "--collective-offsets", "4", "--weakened-scale", "0.05"])
    run_cli("interactions", ["--study", "interactions", "--blades", "rigid", "--quick", "--pairs", "CMa:sweep",
                             "--levels", "2"], cache_from="quick")
    run_cli("morris", ["--study", "morris", "--blades", "rigid", "--quick", "--parameters", "CMa,sweep",
                       "--trajectories", "2"], cache_from="quick")


if __name__ == "__main__":
    what = sys.argv[2:] or ["keys", "runs"]
    if "keys" in what:
        write_keys()
    if "runs" in what:
        write_runs()
