"""The blade-parameter sensitivity study (docs/studies.md#sensitivity-study): every variant of the
variants file on every blade model it is defined for (``paper``), or a few at coarse settings
(``quick``) — Δω_stab on the pylon model, ΔV_F of the aircraft and the change of each pitch
derivative against the nominal blade of the same blade model."""

from __future__ import annotations

from ...conventions import BLADE_MODELS
from ...errors import InputError
from ..definition import Configuration, Study, StudyInputs
from ..evaluate import standard_evaluation
from ..kind import StudyRequest, check_nominals, variant_cases, with_request_settings
from ..table import SensitivityTable

# The quick study: one aerodynamic pair (rigid and elastic) and the sweep, at coarse settings.
QUICK_CONFIGURATIONS = (("nominal", "rigid"), ("CMa_const_plus", "rigid"), ("CMa_const_minus", "rigid"),
                        ("sweep_plus", "rigid"), ("nominal", "elastic"), ("CMa_const_plus", "elastic"),
                        ("CMa_const_minus", "elastic"))
# Rigid blades: everything has decayed after 0.5 s (H identical to rounding against 1 s). Elastic
# blades keep the file's 1 s: the in-plane mode (ζ ≈ 2 %, τ ≈ 0.065 s) leaves 4 % of H below 5 Hz
# at 0.5 s, 0.08 % at 0.75 s, 2e-5 at 1 s.
QUICK_SETTINGS = {"rigid": {"record_s": 0.5, "df_hz": 0.5}}


def paper_study(variants: dict, aero_model: str = "unsteady") -> Study:
    """Every variant of the file on every blade model it is defined for."""
    configs = tuple(Configuration(v.name, b) for b in BLADE_MODELS for v in variants.values() if b in v.blades)
    return Study("paper", configs, aero_model, kind="paper")


def quick_study(variants: dict, aero_model: str = "unsteady") -> Study:
    """A few variants at coarse settings, for CI and a first look."""
    missing = [v for v, _ in QUICK_CONFIGURATIONS if v not in variants]
    if missing:
        raise InputError(f"the quick study needs the variants {', '.join(sorted(set(missing)))}, "
                         "which the variants file does not define")
    return Study("quick", tuple(Configuration(v, b) for v, b in QUICK_CONFIGURATIONS), aero_model,
                 settings_overrides={b: dict(v) for b, v in QUICK_SETTINGS.items()}, kind="quick")


class BladeParameterKind:
    """A study of blade-parameter variants against the nominal of each blade model; its results
    are a ``SensitivityTable``.  The two-parameter maps and the Morris screening build on it."""

    options = ()

    def __init__(self, name: str, summary: str, make_study):
        self.name, self.summary, self._make_study = name, summary, make_study

    def make(self, request: StudyRequest) -> tuple[Study, StudyInputs]:
        inputs = StudyInputs.from_files(request.propeller, request.variants, request.pylon_model,
                                        request.aircraft_model)
        return with_request_settings(self._make_study(inputs.variants, request.aero_model), request), inputs

    def prepare(self, study: Study, inputs: StudyInputs) -> Study:
        check_nominals(study)
        return study

    def cases(self, study: Study, propeller, settings, config: Configuration) -> list:
        return variant_cases(study, propeller, settings, config)

    def evaluation(self, study: Study, inputs: StudyInputs, config: Configuration, tm):
        return standard_evaluation(study, inputs, tm)

    def table(self, study: Study, inputs: StudyInputs, results: dict, failures: dict, statistics: dict):
        return SensitivityTable.from_results(study, results, failures, statistics, inputs)


PAPER = BladeParameterKind("paper", "every variant of the variants file on every blade model it is defined for",
                           paper_study)
QUICK = BladeParameterKind("quick", "a few variants at coarse settings", quick_study)
