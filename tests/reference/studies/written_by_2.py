"""The flap, thrust and wingtip reference runs on the grids their own tests run (old code)."""
import contextlib, io, json, shutil, sys
from pathlib import Path
OUT = Path(sys.argv[1])
from tmflutter.cli import main
from tmflutter.study.definition import Configuration, HubSetting, Study, StudyInputs
from tmflutter.study.run import run_study
from tmflutter.study.flap import write_flap_outputs
from tmflutter.study.thrust import write_thrust_outputs

ROOT = Path("/work/baseline")
def files(out):
    return sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.is_file())

def finish(name, out, table_dict):
    (out / "stdout.json").write_text(json.dumps(table_dict))
    (out / "files.txt").write_text("\n".join(files(out)) + "\n")

inputs = StudyInputs.from_files(ROOT / "propeller_models/g5.toml", ROOT / "propeller_models/variants.toml",
                                ROOT / "aircraft/pylon.toml", ROOT / "aircraft/generic_turboprop.h5")
# tests/study/test_flap_study.py's study
HUBS = (HubSetting("articulated", 0.12, None, 0.0), HubSetting("articulated", 0.12, 1.2, 0.05, precone_deg=5.0),
        HubSetting("gimbal", 0.0, 1.3, 0.1, delta3_deg=15.0))
out = OUT / "flap"; shutil.rmtree(out, ignore_errors=True)
study = Study("flap", tuple(Configuration("nominal", "rigid", h) for h in HUBS), "unsteady", airspeed_factors=(1.0,),
              aircraft=False, kind="flap", map_f_max_hz=40.0)
table = run_study(study, inputs, out)
write_flap_outputs(table, out, {"propeller": "g5"}, {})
finish("flap", out, table.to_dict())
# tests/study/test_thrust_study.py's study
FAST = {"rigid": {"record_s": 0.5, "df_hz": 0.5}}
configs = (Configuration("nominal", "rigid", aero_model="unsteady-inflow", trim=("power", 400e3)),
           Configuration("nominal", "rigid", aero_model="unsteady", trim=("windmilling", None)))
study = Study("thrust", configs, "unsteady", airspeed_factors=(0.75, 1.0), aircraft=False, kind="thrust",
              settings_overrides=FAST)
out = OUT / "thrust"; shutil.rmtree(out, ignore_errors=True)
table = run_study(study, inputs, out)
write_thrust_outputs(table, out, {"propeller": "g5"})
finish("thrust", out, table.to_dict())
# tests/study/test_wingtip_study.py's command line
GRID = ["--nacelle-scales", "1,0.05", "--rpm-fractions", "0.75", "--collective-offsets", "0", "--weakened-scale", "0.05"]
out = OUT / "wingtip"; shutil.rmtree(out, ignore_errors=True)
buf = io.StringIO()
with contextlib.redirect_stdout(buf):
    code = main(["sensitivity", "--study", "wingtip", *GRID, "--jobs", "2", "--quiet", "--json", "-o", str(out)])
assert code == 0
finish("wingtip", out, json.loads(buf.getvalue()))
print("done")
