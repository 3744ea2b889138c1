import subprocess
import sys
from pathlib import Path

import pytest

from support import G5, ROOT, VARIANTS, cases, checked


@pytest.fixture(scope="session")
def g5():
    """G5 and its settings: the default (fast) method with the isotropy measured."""
    from tmflutter.inputs.propeller import load_propeller
    return checked(load_propeller(G5))


@pytest.fixture(scope="session")
def variants():
    from tmflutter.inputs.variants import load_variants
    return load_variants(VARIANTS)


@pytest.fixture(scope="session")
def g5_quasi_steady(g5):
    """Rigid G5 identified at the reference point with quasi-steady aerodynamics."""
    from tmflutter.identify import identify
    prop, settings = g5
    return identify(cases(prop, settings, "rigid", "quasi-steady"))


@pytest.fixture(scope="session")
def g5_unsteady(g5):
    """Rigid G5 identified at the reference point with unsteady aerodynamics."""
    from tmflutter.identify import identify
    prop, settings = g5
    return identify(cases(prop, settings, "rigid", "unsteady"))


@pytest.fixture(scope="session")
def g5_elastic(g5):
    """Elastic G5 identified at the reference point with unsteady aerodynamics (two workers)."""
    from tmflutter.identify import identify
    prop, settings = g5
    return identify(cases(prop, settings, "elastic", "unsteady"), jobs=2)


@pytest.fixture(scope="session")
def quick_study_dir(tmp_path_factory):
    """The README's main job: the quick sensitivity study from the project directory; its output
    directory and the finished process."""
    out = tmp_path_factory.mktemp("quick_study")
    script = Path(sys.executable).with_name("tmflutter")
    cmd = [str(script)] if script.exists() else [sys.executable, "-m", "tmflutter.cli"]
    proc = subprocess.run(cmd + ["sensitivity", "--study", "quick", "--jobs", "2", "--quiet", "-o", str(out)],
                          cwd=ROOT, capture_output=True, text=True, timeout=1800)
    return out, proc


# The suite runs on every core (pytest-xdist: ``-n auto --dist loadgroup`` in pyproject.toml).  The
# tests of a file stay on one worker, as do all the tests that read one of the session's expensive
# runs — the README's quick study and the studies run on its cache, each study kind's reduced grid —
# so that each runs once.
SHARED_RUNS = {"quick_study_dir": "quick", "screening_runs": "quick", "wingtip_run": "wingtip", "flap_run": "flap",
               "thrust_run": "thrust"}


def pytest_collection_modifyitems(config, items):
    if not config.pluginmanager.hasplugin("xdist"):
        return
    for item in items:
        group = next((g for fixture, g in SHARED_RUNS.items() if fixture in item.fixturenames), None)
        item.add_marker(pytest.mark.xdist_group(group or item.nodeid.split("::")[0]))
