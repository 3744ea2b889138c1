"""The package's shape: every import points down (module level and inside functions), no cycle, no
private name imported across modules; the science below the study imports no MuJoCo; the package
list of pyproject.toml is the package tree."""

import shutil
import subprocess
import sys
import tomllib

import pytest

from support import ROOT
from support.references import import_graph

PACKAGE_DIR = ROOT / "tmflutter"


def test_every_import_points_down():
    assert import_graph.problems(PACKAGE_DIR) == []


def test_every_module_has_a_layer():
    for name in import_graph.modules(PACKAGE_DIR):
        import_graph.layer(name)
    with pytest.raises(KeyError):  # a new top-level module must be given its place
        import_graph.layer("tmflutter.something_new")


def _planted(tmp_path, module: str, line: str):
    """A copy of the package with ``line`` added to ``module`` inside a function."""
    copy = tmp_path / "tmflutter"
    shutil.copytree(PACKAGE_DIR, copy, ignore=shutil.ignore_patterns("__pycache__"))
    path = copy.joinpath(*module.split(".")[1:]).with_suffix(".py")
    path.write_text(path.read_text() + f"\n\ndef _planted():\n    {line}\n")
    return copy


@pytest.mark.parametrize("module, line, expected", [
    # the pylon analysis reaching up into the study, lazily
    ("tmflutter.analysis.pylon", "from ..study import run", "upward import: tmflutter.analysis.pylon -> tmflutter.study.run"),
    ("tmflutter.transfer_matrix", "import tmflutter.identify", "upward import: tmflutter.transfer_matrix -> tmflutter.identify"),
    # two modules of one layer importing each other
    ("tmflutter.model.trim", "from . import blade_modes", "import cycle"),
    ("tmflutter.study.run", "from ..identify.plan import _blade_mass",
     "private name: tmflutter.study.run imports _blade_mass"),
    ("tmflutter.study.run", "from ..identify import plan; plan._blade_mass(None)", "private name: tmflutter.study.run reads"),
    # other spellings of an upward import
    ("tmflutter.inputs.case", "import tmflutter.model.trim as trim", "upward import: tmflutter.inputs.case -> tmflutter.model.trim"),
    ("tmflutter.io.hdf5", "from ..study import outputs", "upward import: tmflutter.io.hdf5 -> tmflutter.study.outputs"),
    ("tmflutter.derivatives", "import importlib; importlib.import_module('tmflutter.cli')",
     "upward import: tmflutter.derivatives -> tmflutter.cli"),
])
def test_the_check_finds_a_planted_problem(tmp_path, module, line, expected):
    """The test of the test: each planted import is reported (and the clean tree reports none)."""
    if expected == "import cycle":  # blade_modes must import trim back for a cycle
        copy = _planted(tmp_path, module, line)
        other = copy / "model" / "blade_modes.py"
        other.write_text(other.read_text() + "\n\ndef _back():\n    from . import trim\n")
    else:
        copy = _planted(tmp_path, module, line)
    found = import_graph.problems(copy)
    assert any(p.startswith(expected) for p in found), found


def test_the_science_below_the_study_imports_no_mujoco():
    """Reading files, the derivatives, the matrix pencil, the worker pools' plumbing, the pylon and
    aircraft analyses load neither MuJoCo nor numba (they work on a machine that only
    post-processes)."""
    light = ["tmflutter.analysis.pylon", "tmflutter.analysis.aircraft.flutter", "tmflutter.analysis.aircraft.build",
             "tmflutter.io.hdf5", "tmflutter.io.cache", "tmflutter.io.shipped", "tmflutter.transfer_matrix",
             "tmflutter.derivatives", "tmflutter.modal_fit", "tmflutter.workers", "tmflutter.inputs.case",
             "tmflutter.inputs.variants", "tmflutter.inputs.pylon", "tmflutter.present.plots", "tmflutter.study.table",
             "tmflutter.study.evaluate"]
    graph = import_graph.edges(PACKAGE_DIR)
    reach = import_graph.closure(graph, light)
    assert not [m for m in reach if m.startswith(("tmflutter.model", "tmflutter.identify"))]
    # the command line imports each command's stages when it runs: `tmflutter --help` loads none
    code = "import sys\n" + "".join(f"import {m}\n" for m in light + ["tmflutter.cli"]) + \
        "print(sorted(m for m in ('mujoco', 'numba', 'llvmlite') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


# the commands that run MuJoCo (identifications, trims, blade and flap modes, the rotor's inertia of an
# aircraft model, time-domain runs, studies); every other command post-processes files
MUJOCO_COMMANDS = {"identify", "modes", "model", "timedomain", "sensitivity", "build_aircraft", "import_model"}


def test_only_the_commands_that_run_mujoco_import_it():
    """Through the import graph (imports inside functions included): the command modules of
    derivatives, pylon, explain, aircraft and the exports, and the shared helpers, reach neither
    MuJoCo's model nor the identification; the others may.  (The package's ``__init__`` imports every
    command module for its parser: it is held to loading no MuJoCo at run time, above.)"""
    graph = dict(import_graph.edges(PACKAGE_DIR), **{"tmflutter.cli": set()})
    commands = {name.rsplit(".", 1)[1] for name in import_graph.modules(PACKAGE_DIR)
                if name.startswith("tmflutter.cli.") and name != "tmflutter.cli.__main__"}
    assert MUJOCO_COMMANDS < commands and "common" in commands
    heavy = {}
    for command in sorted(commands - MUJOCO_COMMANDS):
        reach = import_graph.closure(graph, [f"tmflutter.cli.{command}"])
        heavy[command] = sorted(m for m in reach if m.startswith(("tmflutter.model", "tmflutter.identify")))
    assert heavy == {c: [] for c in heavy}
    # and the commands that do run it reach it (the check can tell them apart)
    for command in MUJOCO_COMMANDS:
        assert any(m.startswith("tmflutter.model") for m in import_graph.closure(graph, [f"tmflutter.cli.{command}"]))


def test_no_command_function_is_longer_than_40_lines():
    """A command parses, calls the library and prints: every function of tmflutter/cli/ is short."""
    import ast
    long = []
    for path in sorted((PACKAGE_DIR / "cli").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.FunctionDef) and node.end_lineno - node.lineno + 1 > 40:
                long.append(f"{path.name}:{node.name} ({node.end_lineno - node.lineno + 1} lines)")
    assert long == []


def test_the_package_list_is_the_package_tree():
    declared = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    tree = {".".join(p.parent.relative_to(ROOT).parts) for p in PACKAGE_DIR.rglob("__init__.py")}
    assert declared == tree | {"tmflutter.propeller_models", "tmflutter.aircraft_models"}
