"""Write the reduced-grid reference runs again with the code of this checkout (a change meant to
move their numbers; README.md says when): the same grids as tests/study/conftest.py runs.

    python tests/reference/studies/regenerate.py            (from the repository's root)

The cache keys (keys/) are not rewritten here: they change only with the inputs."""

import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[2]
sys.path.insert(0, str(ROOT / "tests"))

from support.helpers.studies import FAST, MAPS, MORRIS, WINGTIP_GRID, flap_hubs, thrust_configurations  # noqa: E402

CLI = [sys.executable, "-m", "tmflutter.cli", "sensitivity"]


def keep(out: Path, kind: str, csv_names, json_name: str) -> None:
    target = HERE / kind
    for old in target.iterdir():
        old.unlink()
    for name in csv_names:
        shutil.copy(out / name, target / name)
    table = json.loads((out / json_name).read_text())
    (target / "table.json").write_text(json.dumps(table, indent=1) + "\n")
    files = sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.is_file())
    (target / "files.txt").write_text("\n".join(files) + "\n")


def cli(argv, out: Path, cache_from: Path | None = None) -> None:
    if cache_from is not None:
        shutil.copytree(cache_from / "cache", out / "cache")
    subprocess.run(CLI + argv + ["--jobs", "2", "--quiet", "-o", str(out)], check=True, cwd=ROOT)


def library(study, out: Path) -> None:
    from tmflutter.study.definition import StudyInputs
    from tmflutter.study.outputs import context_of, write_outputs
    from tmflutter.study.run import plan_study, run_plan
    inputs = StudyInputs.from_files(ROOT / "propeller_models" / "g5.toml", ROOT / "propeller_models" / "variants.toml",
                                    ROOT / "aircraft" / "pylon.toml", ROOT / "aircraft" / "generic_turboprop.h5")
    plan = plan_study(study, inputs)
    write_outputs(run_plan(plan, out), out, context_of(plan.study, plan.inputs, "g5"))


def main() -> None:
    from dataclasses import replace
    from tmflutter.study.kinds.flap import flap_study
    from tmflutter.study.kinds.thrust import thrust_study
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        cli(["--study", "quick"], tmp / "quick")
        keep(tmp / "quick", "quick", ["sensitivity.csv"], "sensitivity.json")
        cli(MAPS, tmp / "interactions", tmp / "quick")
        keep(tmp / "interactions", "interactions", ["interactions.csv"], "interactions.json")
        cli(MORRIS, tmp / "morris", tmp / "interactions")
        keep(tmp / "morris", "morris", ["morris_runs.csv", "morris.csv"], "morris.json")
        cli(["--study", "wingtip", *WINGTIP_GRID], tmp / "wingtip")
        keep(tmp / "wingtip", "wingtip", ["wingtip_study.csv"], "wingtip_study.json")
        library(flap_study(hubs=flap_hubs()), tmp / "flap")
        keep(tmp / "flap", "flap", ["flap_study.csv"], "flap_study.json")
        study = replace(thrust_study(configurations=thrust_configurations(), airspeed_factors=(0.75, 1.0)),
                        aircraft=False, settings_overrides=FAST)
        library(study, tmp / "thrust")
        keep(tmp / "thrust", "thrust", ["thrust_study.csv"], "thrust_study.json")


if __name__ == "__main__":
    main()
