"""A plain (non-editable) install works: the wheel built from the checkout, installed in a fresh
virtual environment, runs the commands from an unrelated directory with the shipped models found by
name and by default."""

import json
import os
import re
import shutil
import site
import subprocess
import sys
import tomllib
import zipfile
from importlib.metadata import packages_distributions

import pytest

from support import ROOT
from support.references import import_graph

IGNORE = shutil.ignore_patterns(".git", ".venv", "build", "dist", "*.egg-info", "__pycache__", ".pytest_cache",
                                ".hypothesis", "sensitivity_quick", "sensitivity_paper", "results")


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(python, tmflutter script, environment) of a fresh venv with the wheel installed; the
    dependencies come from this environment's site-packages (as plain path entries, so that an
    editable install of tmflutter here is not seen there)."""
    base = tmp_path_factory.mktemp("install")
    source = base / "source"
    shutil.copytree(ROOT, source, ignore=IGNORE)
    # the build backend of this environment (the dev extra's setuptools), nothing fetched: the default
    # suite needs no network
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--no-build-isolation", "--no-index",
                    "-w", str(base / "dist"), str(source)], check=True, capture_output=True, text=True)
    wheel = next((base / "dist").glob("tmflutter-*.whl"))
    venv = base / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    python = venv / "bin" / "python"
    subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "--quiet", "--no-deps",
                    "--no-index", str(wheel)], check=True, capture_output=True, text=True)
    purelib = subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                             check=True, capture_output=True, text=True).stdout.strip()
    dependencies = [p for p in site.getsitepackages() + [site.getusersitepackages()] if os.path.isdir(p)]
    with open(os.path.join(purelib, "dependencies.pth"), "w") as fh:
        fh.write("\n".join(dependencies) + "\n")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    work = base / "elsewhere"
    work.mkdir()
    return python, venv / "bin" / "tmflutter", env, work, wheel


def test_the_wheel_holds_the_shipped_models_and_no_scripts(installed):
    names = zipfile.ZipFile(installed[4]).namelist()
    for shipped in ("tmflutter/propeller_models/g5.toml", "tmflutter/propeller_models/variants.toml",
                    "tmflutter/aircraft_models/pylon.toml", "tmflutter/aircraft_models/generic_turboprop.toml",
                    "tmflutter/aircraft_models/generic_turboprop.h5"):
        assert shipped in names
    assert not [n for n in names if "design" in n or n.startswith("tests/")]


def test_commands_run_from_anywhere_with_shipped_names(installed):
    python, tmflutter, env, work, _ = installed
    where = subprocess.run([str(python), "-c", "import tmflutter; print(tmflutter.__file__)"], cwd=work, env=env,
                           capture_output=True, text=True, check=True).stdout
    assert str(ROOT) not in where and "site-packages" in where

    def run(*argv):
        proc = subprocess.run([str(tmflutter), *argv], cwd=work, env=env, capture_output=True, text=True, timeout=900)
        assert proc.returncode == 0, proc.stderr
        return proc

    run("identify", "g5", "--airspeed", "120", "142", "--aero", "quasi-steady", "--quiet", "-o", "h.h5")
    derivatives = json.loads(run("derivatives", "h.h5", "--json").stdout)
    assert derivatives["propeller"] == "g5" and derivatives["derivatives"]["Cz_theta"][1] == pytest.approx(-0.3602,
                                                                                                       abs=1e-3)
    assert json.loads(run("pylon", "h.h5", "--op", "1", "--json").stdout)["omega_stab_rad_s"] == pytest.approx(65.48,
                                                                                                            rel=1e-3)
    aircraft = json.loads(run("aircraft", "h.h5", "--speeds", "120:142:2", "--json").stdout)  # the shipped model
    assert "modes" in aircraft
    run("model", "g5", "--variant", "sweep_plus", "--collective-deg", "30", "--mjcf", "g5.xml")  # shipped variants
    assert (work / "g5.xml").read_text().startswith("<mujoco")
    assert sorted(p.name for p in work.iterdir()) == ["g5.xml", "h.h5"]


def _canonical(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def test_every_third_party_import_is_a_declared_dependency():
    """The venv above takes its dependencies from this environment; that the wheel declares them
    is checked here: every module outside the standard library that the package imports comes
    from a distribution of [project.dependencies] (or of the optional extra that the code asks
    for by name when it is missing)."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    declared = {_canonical(re.split(r"[<>=!~ \[;]", d)[0]) for d in project["dependencies"]}
    extras = {_canonical(re.split(r"[<>=!~ \[;]", d)[0]) for d in project["optional-dependencies"]["dask"]}
    providers = packages_distributions()
    missing = []
    for top in sorted(import_graph.external_imports(ROOT / "tmflutter")):
        if top in sys.stdlib_module_names:
            continue
        dists = {_canonical(d) for d in providers.get(top, ())}
        if not dists & (declared | extras):
            missing.append(f"{top} ({', '.join(sorted(dists)) or 'no installed distribution'})")
    assert missing == []
