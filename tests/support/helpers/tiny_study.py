"""A tiny sensitivity study (two rigid configurations at three airspeeds, coarse settings: seconds,
not minutes) for the study's tests — also run in child processes that the tests kill."""

from tmflutter.study.definition import Configuration, Study, StudyInputs
from tmflutter.study.run import plan_study, run_study
from tmflutter.study.table import SensitivityTable

from support import AIRCRAFT_MODEL as AIRCRAFT
from support import G5, ROOT, VARIANTS

PYLON = ROOT / "aircraft" / "pylon.toml"
TINY = ("nominal", "CMa_const_plus")


def tiny_study() -> Study:
    """Two rigid configurations at three airspeeds around V_F, coarse settings: seconds, not minutes."""
    return Study("tiny", tuple(Configuration(v, "rigid") for v in TINY), "unsteady", airspeed_factors=(0.75, 1.0, 1.2),
                 settings_overrides={"rigid": {"record_s": 0.5, "df_hz": 0.5}}, speed_step_m_s=2.0)


def tiny_inputs() -> StudyInputs:
    return StudyInputs.from_files(G5, VARIANTS, PYLON, AIRCRAFT)


def tiny_tasks():
    """The tiny study's identification tasks, per configuration (as run_study makes them)."""
    return list(plan_study(tiny_study(), tiny_inputs()).tasks.items())


def run_tiny(out, jobs=1, scheduler=None, on_identified=None) -> SensitivityTable:
    return run_study(tiny_study(), tiny_inputs(), out, jobs=jobs, scheduler=scheduler, on_identified=on_identified)


