"""What the study machinery asks of a study kind (docs/studies.md#adding-a-study-kind).

A study kind is one module of ``tmflutter.study.kinds`` with one object that has:

- ``name`` (the ``--study`` choice), ``summary`` (one line for ``--help``) and ``options`` (the
  command-line options it adds, ``Option``);
- ``make(request) -> (Study, StudyInputs)``: its configurations and the models they run on, from the
  options every study takes and its own (``StudyRequest``);
- ``prepare(study, inputs) -> Study``: the study as it runs on these inputs (idempotent: a grid
  point the rotor cannot reach dropped, a trim resolved, the configurations checked);
- ``cases(study, propeller, settings, config) -> list[Case]``: the identifications of one
  configuration (one per operating point), the variant already applied to ``propeller``;
- ``evaluation(study, inputs, config, tm) -> Evaluation``: how one configuration's transfer matrix
  is evaluated, under which cache key;
- ``table(study, inputs, results, failures, statistics)``: its results table, which the output
  scaffold (``study.outputs``) writes as CSV, JSON, charts and ``report.md``.

The machinery (``study.run``, ``study.outputs``, the command line) names no kind: it finds them
through ``study.registry``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Callable, Protocol

from ..conventions import BLADE_MODELS
from ..errors import InputError
from ..inputs.case import Case
from .definition import Configuration, Study
from .evaluate import Evaluation


@dataclass(frozen=True)
class Option:
    """A command-line option of a study kind.

    Parameters
    ----------
    flag : str
        ``--pairs``; its ``dest`` is the flag without dashes, ``-`` as ``_``, unless given.
    help : str
        What it means for this kind (the parser joins the help of every kind that takes it).
    type : callable, optional
        Text → value (an ``inputs.arguments`` type: one line on a bad value).
    metavar : str, optional
    choices : tuple, optional
    action : {"store", "store_true", "append"}
    dest : str, optional
    """

    flag: str
    help: str
    type: Callable | None = None
    metavar: str | None = None
    choices: tuple | None = None
    action: str = "store"
    dest: str | None = None

    @property
    def name(self) -> str:
        return self.dest or self.flag.lstrip("-").replace("-", "_")


@dataclass(frozen=True)
class StudyRequest:
    """What a study is asked for: the options every study takes, and the kind's own.

    Parameters
    ----------
    propeller, variants, pylon_model, aircraft_model : str or None
        Files or shipped names (None: the shipped defaults).
    aero_model : str
    trim : tuple (kind, target) or None
        A trim for every configuration (None: the propeller file's).
    method : {"fast", "full"} or None
        The identification method of every configuration (None: the propeller file's).
    options : dict
        The kind's own options by name (an option not given is absent or None).
    """

    propeller: str | None = None
    variants: str | None = None
    pylon_model: str | None = None
    aircraft_model: str | None = None
    aero_model: str = "unsteady"
    trim: tuple | None = None
    method: str | None = None
    options: dict = field(default_factory=dict)

    def option(self, name: str, default=None):
        """The kind's option ``name``, or ``default`` when it was not given."""
        value = self.options.get(name)
        return default if value is None else value

    def refuse(self, kind: str, names: dict) -> None:
        """Refuse the common options ``names`` (name → why) that the study ``kind`` has no use for."""
        for name, why in names.items():
            if getattr(self, name) is not None:
                raise InputError(f"the {kind} study has no --{name.replace('_', '-')}: {why}")


class StudyKind(Protocol):
    """The protocol of a study kind (the module docstring says what each member does)."""

    name: str
    summary: str
    options: tuple

    def make(self, request: StudyRequest) -> tuple: ...

    def prepare(self, study: Study, inputs) -> Study: ...

    def cases(self, study: Study, propeller, settings, config) -> list: ...

    def evaluation(self, study: Study, inputs, config, tm) -> Evaluation: ...

    def table(self, study: Study, inputs, results: dict, failures: dict, statistics: dict) -> Any: ...


def with_request_settings(study: Study, request: StudyRequest, own_trim: bool = False) -> Study:
    """The study with the request's identification method and trim (``own_trim``: the kind sets its
    trims itself and refuses one)."""
    if request.method is not None:
        study = replace(study, settings_overrides={b: dict(study.settings_overrides.get(b, {}), method=request.method)
                                                   for b in BLADE_MODELS})
    if request.trim is not None:
        if own_trim:
            raise InputError(f"the {study.kind} study sets its own trims: drop --trim")
        study = replace(study, trim=request.trim)
    return study


def check_nominals(study: Study) -> None:
    """Refuse a study of changes against the nominal blade whose configurations lack the nominal of
    a blade model they use."""
    for blades in dict.fromkeys(c.blades for c in study.configurations):
        if Configuration("nominal", blades) not in study.configurations:
            raise InputError(f"study {study.name}: {blades} configurations need the nominal {blades} blade as their "
                             "reference")


def variant_cases(study: Study, prop, settings, config: Configuration, aero_model: str | None = None,
                  **operating_points) -> list[Case]:
    """The cases of a configuration: ``prop`` on its blade model at the study's operating points
    (``operating_points``: ``Study.operating_points``' keywords), with the study's aerodynamic model
    unless ``aero_model`` is given."""
    return [Case(prop, op, config.blades, aero_model or study.aero_model, settings)
            for op in study.operating_points(prop, **operating_points)]
