"""The interaction and Morris reference runs as their tests run them: --jobs 2 on the quick study's
cache (the README's main job, --jobs 2), the Morris screening on the map's (old code)."""
import json, shutil, subprocess, sys
from pathlib import Path
OUT = Path(sys.argv[1]); QUICK = Path(sys.argv[2])
CLI = [sys.executable, "-m", "tmflutter.cli", "sensitivity"]
MAPS = ["--study", "interactions", "--blades", "rigid", "--pairs", "CMa:sweep", "--levels", "2", "--quick"]
MORRIS = ["--study", "morris", "--blades", "rigid", "--quick", "--parameters", "CMa,sweep", "--trajectories", "2"]
for name, argv, source in (("interactions", MAPS, QUICK), ("morris", MORRIS, OUT / "interactions")):
    out = OUT / name
    shutil.rmtree(out, ignore_errors=True)
    shutil.copytree(source / "cache", out / "cache")
    proc = subprocess.run(CLI + argv + ["--jobs", "2", "--quiet", "--json", "-o", str(out)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    (out / "stdout.json").write_text(proc.stdout)
    (out / "files.txt").write_text("\n".join(sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.is_file())) + "\n")
print("done")
