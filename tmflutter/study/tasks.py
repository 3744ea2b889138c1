"""The study's identifications and their cache keys: one per (configuration, operating point).  Each
key is the digest of the task's inputs and of the code that computes it (``fingerprint``); the
worker function returns the fingerprint of the code it ran, so that a cluster on other code cannot
fill this code's cache.  (An evaluation's key and worker function: ``study.evaluate``.)"""

from __future__ import annotations

import hashlib
import time
from dataclasses import dataclass, replace

from ..errors import InputError
from ..identify import identify, inputs_digest
from ..inputs.case import Case
from ..inputs.variants import find_variant
from ..transfer_matrix import TransferMatrix
from .definition import Configuration, Study, StudyInputs
from .fingerprint import IDENTIFICATION_ENTRIES, code_fingerprint


def _digest(*parts: str) -> str:
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()


@dataclass(frozen=True)
class IdentificationTask:
    """One identification: a configuration of the study at one operating point."""

    configuration: Configuration
    case: Case

    @property
    def inputs_sha256(self) -> str:
        """What the transfer-matrix file records as its inputs."""
        return inputs_digest(self.case)

    @property
    def key(self) -> str:
        """Cache key: the inputs and the code that turns them into H."""
        return _digest(self.inputs_sha256, code_fingerprint(IDENTIFICATION_ENTRIES))

    @property
    def cost(self) -> float:
        """Rough relative run time, for scheduling the long ones first."""
        return 10.0 if self.configuration.blades == "elastic" else 1.0


def study_tasks(study: Study, inputs: StudyInputs, kind) -> tuple[dict, dict]:
    """The identification tasks of each configuration of ``study`` (one per operating point, made by
    its ``kind``), and the configurations whose case cannot be made (name → why, e.g. elastic
    blades of a propeller without stiffness data): those fail on their own, the others run."""
    tasks, failures = {}, {}
    for config in study.configurations:
        prop = find_variant(inputs.variants, config.variant).apply(inputs.propeller, config.blades)
        settings = study.settings(inputs.settings, config.blades)
        try:
            tasks[config] = [IdentificationTask(config, case) for case in kind.cases(study, prop, settings, config)]
        except InputError as exc:
            tasks[config] = []
            failures[config.name] = f"identification: {exc}"
    return _with_isotropy_checks(study, tasks), failures


def _with_isotropy_checks(study: Study, tasks: dict) -> dict:
    """The fast method's six-DOF self-check (``isotropy_check``) on the identifications of the
    study's first nominal configuration of each blade model — and on every configuration that shares
    one of its identifications (which stays shared), all of that configuration's operating points
    alike (they combine into one file of one settings)."""
    digests = {c: {t.inputs_sha256 for t in ts if t.case.settings.method == "fast"} for c, ts in tasks.items()}
    checked = set()
    for blades in dict.fromkeys(c.blades for c in study.configurations):
        first = next((c for c in study.configurations if c.blades == blades and c.variant == "nominal" and tasks[c]),
                     None)
        if first is not None:
            checked |= digests[first]
    grown = True
    while grown:  # to the closure: a configuration sharing any checked identification is checked whole
        grown = False
        for c, d in digests.items():
            if d & checked and not d <= checked:
                checked |= d
                grown = True

    def check(task):
        settings = replace(task.case.settings, isotropy_check=True)
        return replace(task, case=replace(task.case, settings=settings)) if task.inputs_sha256 in checked else task

    return {config: [check(t) for t in ts] for config, ts in tasks.items()}


def run_identification(task: IdentificationTask) -> tuple[TransferMatrix, float, str]:
    """The worker's job: trim and identify one operating point (no inner parallelism); returns
    the transfer matrix, the time it took [s] and the fingerprint of the worker's code (a cluster
    may run another version than the one that computed the cache key)."""
    t0 = time.perf_counter()
    tm = identify(task.case, jobs=1)
    return tm, time.perf_counter() - t0, code_fingerprint(IDENTIFICATION_ENTRIES)


def identification_fingerprint() -> str:
    """This process's code fingerprint of an identification."""
    return code_fingerprint(IDENTIFICATION_ENTRIES)
