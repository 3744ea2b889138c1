"""One run of each study kind's reduced grid, shared by the kind's own tests and by the check that
the study-kind refactor changed nothing (test_unchanged.py)."""

import shutil
import subprocess
import sys

import pytest

from support import AIRCRAFT_MODEL, G5, ROOT, VARIANTS

from support.helpers.studies import FAST, MAPS, MORRIS, WINGTIP_GRID, flap_hubs, thrust_configurations

PYLON = ROOT / "aircraft" / "pylon.toml"
CLI = [sys.executable, "-m", "tmflutter.cli", "sensitivity"]


@pytest.fixture(scope="session")
def study_inputs():
    from tmflutter.study.definition import StudyInputs
    return StudyInputs.from_files(G5, VARIANTS, PYLON, AIRCRAFT_MODEL)


def _run(study, inputs, out):
    from tmflutter.study.outputs import context_of, write_outputs
    from tmflutter.study.run import plan_study, run_plan
    plan = plan_study(study, inputs)
    table = run_plan(plan, out)
    write_outputs(table, out, context_of(plan.study, plan.inputs, "g5"))
    return table


@pytest.fixture(scope="session")
def flap_run(tmp_path_factory, study_inputs):
    """Three hubs of the flap study (serially): its directory, study and table."""
    from tmflutter.study.kinds.flap import flap_study
    out = tmp_path_factory.mktemp("flap")
    study = flap_study(hubs=flap_hubs())
    return out, study, _run(study, study_inputs, out)


@pytest.fixture(scope="session")
def thrust_run(tmp_path_factory, study_inputs):
    """Windmilling and 400 kW of the thrust study at two airspeeds, coarse settings, no aircraft."""
    from tmflutter.study.kinds.thrust import thrust_study
    from dataclasses import replace
    out = tmp_path_factory.mktemp("thrust")
    study = replace(thrust_study(configurations=thrust_configurations(), airspeed_factors=(0.75, 1.0)),
                    aircraft=False, settings_overrides=FAST)
    return out, study, _run(study, study_inputs, out)


@pytest.fixture(scope="session")
def wingtip_run(tmp_path_factory):
    """The wingtip study's reduced grid from the command line on two processes: its directory."""
    from tmflutter.cli import main
    out = tmp_path_factory.mktemp("wingtip") / "study"
    assert main(["sensitivity", "--study", "wingtip", *WINGTIP_GRID, "--jobs", "2", "--quiet", "-o", str(out)]) == 0
    return out


def _with_cache_of(source, out):
    shutil.copytree(source / "cache", out / "cache")
    return out


@pytest.fixture(scope="session")
def screening_runs(quick_study_dir, tmp_path_factory):
    """The README's CMa × sweep map on the quick study's cache, then a two-parameter Morris
    screening on the map's: the two directories and the finished processes."""
    maps = _with_cache_of(quick_study_dir[0], tmp_path_factory.mktemp("maps") / "out")
    maps_proc = subprocess.run(CLI + MAPS + ["--jobs", "2", "--quiet", "-o", str(maps)], capture_output=True, text=True,
                               cwd=ROOT, timeout=900)
    morris = _with_cache_of(maps, tmp_path_factory.mktemp("morris") / "out")
    morris_proc = subprocess.run(CLI + MORRIS + ["--jobs", "2", "--quiet", "-o", str(morris)], capture_output=True,
                                 text=True, cwd=ROOT, timeout=900)
    return maps, maps_proc, morris, morris_proc
