"""Running a study: every configuration identified at the study's operating points, then each
configuration evaluated, as its study kind says (``study.kind``; docs/studies.md#the-study-machinery).

Work is split into one identification per (configuration, operating point) and one evaluation
per configuration.  Each result is cached under a digest of everything it depends on, so an
interrupted study restarts where it stopped, and the same tasks run serially, on a local process
pool or on a Dask cluster with identical results.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from pathlib import Path

from ..errors import InputError, TmflutterError
from ..identify import inputs_digest
from ..io.cache import read_cached_result, read_cached_transfer_matrix
from ..io.files import directory_lock, ensure_directory, remove_partial_files, write_json
from ..io.hdf5 import write_transfer_matrix
from ..present.progress import Progress
from ..transfer_matrix import combine_operating_points
from .definition import Configuration, Study, StudyInputs
from .fingerprint import code_fingerprint
from .registry import kind_of
from .runners import make_runner
from .evaluate import run_evaluation
from .tasks import IdentificationTask, identification_fingerprint, run_identification, study_tasks


@dataclass(frozen=True)
class StudyPlan:
    """A study ready to run: prepared on its inputs by its kind, with its identification tasks.

    Attributes
    ----------
    study : Study
    inputs : StudyInputs
    kind : StudyKind
    tasks : dict of Configuration to list of IdentificationTask
        The identifications of each configuration, one per operating point.
    failures : dict of str to str
        Configurations that cannot be made (name → why).
    """

    study: Study
    inputs: StudyInputs
    kind: object
    tasks: dict
    failures: dict

    @property
    def n_identifications(self) -> int:
        """Identifications to run or reuse (an identification that configurations share, once)."""
        return len({t.key for tasks in self.tasks.values() for t in tasks})


def plan_study(study: Study, inputs: StudyInputs) -> StudyPlan:
    """The study as it runs on these inputs and its tasks: the study's own variants added to the
    inputs, the pylon map widened where the study asks, then what its kind prepares (all
    idempotent)."""
    study, inputs = prepare(study, inputs)
    kind = kind_of(study)
    tasks, failures = study_tasks(study, inputs, kind)
    return StudyPlan(study, inputs, kind, tasks, failures)


def run_study(study: Study, inputs: StudyInputs, out_dir: str | Path, jobs: int = 1, scheduler: str | None = None,
              progress: bool = False, on_identified=None):
    """Run (or resume) a study into ``out_dir`` (``run_plan`` of ``plan_study``); returns its
    kind's table (``outputs.write_outputs`` writes the report files)."""
    return run_plan(plan_study(study, inputs), out_dir, jobs, scheduler, progress, on_identified)


def run_plan(plan: StudyPlan, out_dir: str | Path, jobs: int = 1, scheduler: str | None = None,
             progress: bool = False, on_identified=None):
    """Run (or resume) a planned study into ``out_dir``: cache under ``out_dir/cache``, the
    configurations' transfer matrices under ``out_dir/transfer_matrices``; returns the table.

    Parameters
    ----------
    jobs : int
        Local worker processes (1: all in this process).
    scheduler : str, optional
        Address of a Dask distributed scheduler; the tasks run on its workers instead.
    on_identified : callable, optional
        ``on_identified(task, reused)`` after each identification is in the cache.
    """
    if jobs < 1:
        raise InputError("--jobs must be at least 1")
    with directory_lock(ensure_directory(out_dir)):
        return StudyRun(plan, Path(out_dir), on_identified).run(jobs, scheduler, progress)


def prepare(study: Study, inputs: StudyInputs) -> tuple[Study, StudyInputs]:
    """The study as it runs on these inputs: its own variants added to the inputs' (a name the
    variants file gives another variant refused), the pylon map widened where the study asks, then
    what its kind prepares (all idempotent)."""
    inputs = inputs.for_study(study)
    if study.variants:
        clash = [v.name for v in study.variants if inputs.variants.get(v.name, v) != v]
        if clash:
            raise InputError(f"the variants file already defines {clash[0]}, a name the {study.name} study gives "
                             "one of its combinations: rename it")
        inputs = replace(inputs, variants={**inputs.variants, **{v.name: v for v in study.variants}})
    return kind_of(study).prepare(study, inputs), inputs


class StudyRun:
    """One run of a study into its directory: the tasks, what the cache already holds, what the
    workers are doing, and the tallies of the run.

    Attributes
    ----------
    tasks : dict of Configuration to list of IdentificationTask
        The identifications of each configuration, one per operating point.
    identified : dict of str to TransferMatrix
        Finished identifications by task key (from the cache or the workers).
    results : dict of Configuration to ConfigurationResult
    failures : dict of str to str
        Configuration name → why it has no result.
    remaining : dict of Configuration to int
        Identifications of each configuration not yet in.
    pending : dict of future to (stage, item, evaluation)
        Tasks on the workers: ``("identify", task, None)`` or ``("evaluate", configuration, evaluation)``.
    stats : dict
        Counts and worker time by stage [s] for the report.
    """

    def __init__(self, plan: StudyPlan, out: Path, on_identified=None):
        self.t0 = time.perf_counter()
        self.study, self.inputs, self.kind, self.on_identified = plan.study, plan.inputs, plan.kind, on_identified
        self.cache_tm = ensure_directory(out / "cache" / "identify")
        self.cache_ev = ensure_directory(out / "cache" / "evaluate")
        self.tm_dir = ensure_directory(out / "transfer_matrices")
        for folder in (self.cache_tm, self.cache_ev, self.tm_dir, out):
            remove_partial_files(folder)  # left by a run killed while writing
        self.tasks, self.failures = plan.tasks, dict(plan.failures)
        self.stats = {"identifications_computed": 0, "identifications_reused": 0, "evaluations_computed": 0,
                      "evaluations_reused": 0,
                      "task_s": {"identify_rigid": 0.0, "identify_elastic": 0.0, "derivatives": 0.0, "pylon": 0.0,
                                 "aircraft": 0.0}}
        self.identified: dict = {}
        self.results: dict = {}
        self.remaining: dict = {}
        self.pending: dict = {}
        self.identification_code = identification_fingerprint()
        self.runner = None
        self.bar = None
        # configurations that share an identification (same inputs: the wingtip study's mount
        # scales) wait for one run of it
        self.sharing: dict = {}
        for config, tasks in self.tasks.items():
            for task in tasks:
                self.sharing.setdefault(task.key, []).append(config)

    # ---- what the cache holds ------------------------------------------------------------
    def reuse_cached_identifications(self) -> list[IdentificationTask]:
        """Take every identification the cache holds; return the others, the long ones first
        (better packing on the workers)."""
        todo, seen = [], set()
        for tasks in self.tasks.values():
            for task in tasks:
                if task.key in seen:
                    continue
                seen.add(task.key)
                cached = read_cached_transfer_matrix(self.cache_tm / f"{task.key}.h5", task.inputs_sha256)
                if cached is not None:
                    self.identified[task.key] = cached
                    self.stats["identifications_reused"] += 1
                    if self.on_identified:
                        self.on_identified(task, True)
                else:
                    todo.append(task)
        todo.sort(key=lambda t: -t.cost)
        self.remaining = {config: sum(1 for t in tasks if t.key not in self.identified)
                          for config, tasks in self.tasks.items()}
        return todo

    # ---- the steps ----------------------------------------------------------------------
    def configuration_done(self, config: Configuration) -> None:
        """All identifications of ``config`` are in: merge them, then evaluate (or reuse)."""
        tasks = self.tasks[config]
        if config.name in self.failures:
            self.bar.update()
            return
        tm = combine_operating_points([self.identified[t.key] for t in tasks], inputs_digest([t.case for t in tasks]))
        write_transfer_matrix(self.tm_dir / f"{config.name}.h5", tm)
        if "fast_fallback" in tm.settings:
            self.stats.setdefault("fast_fallbacks", {})[config.name] = tm.settings["fast_fallback"]
        evaluation = self.kind.evaluation(self.study, self.inputs, config, tm)
        cached = read_cached_result(self.cache_ev / f"{evaluation.key}.json", evaluation.key)
        reused = evaluation.result_type.from_dict(cached) if cached is not None else None
        if reused is not None:
            self.results[config] = reused
            self.stats["evaluations_reused"] += 1
            self.bar.update()
            return
        fut = self.runner.submit(run_evaluation, evaluation.function, evaluation.args, evaluation.entries)
        self.pending[fut] = ("evaluate", config, evaluation)

    def keep(self, stage: str, item, evaluation, value) -> None:
        """Put a finished task's result into the cache (and the run's tallies)."""
        expected = self.identification_code if stage == "identify" else code_fingerprint(evaluation.entries)
        if value[-1] != expected:
            raise InputError(f"a worker ran other tmflutter code than this process ({self.runner.description}): its "
                             "results would be cached under this code's keys — install the same version everywhere")
        if stage == "identify":
            tm, seconds, _ = value
            self.stats["task_s"][f"identify_{item.configuration.blades}"] += seconds
            write_transfer_matrix(self.cache_tm / f"{item.key}.h5", tm)
            self.identified[item.key] = tm
            self.stats["identifications_computed"] += 1
            if self.on_identified:
                self.on_identified(item, False)
        else:
            res, times, _ = value
            for stage, seconds in times.items():
                self.stats["task_s"][stage] += seconds
            write_json(self.cache_ev / f"{evaluation.key}.json", {"key": evaluation.key, "result": res.to_dict()})
            self.results[item] = res
            self.stats["evaluations_computed"] += 1

    def cancel_configuration(self, config: Configuration) -> None:
        """A configuration failed: its identifications not yet started are not needed (unless a
        configuration that has not failed shares them)."""
        for f, (stage, item, _) in list(self.pending.items()):
            if stage != "identify" or config not in self.sharing[item.key]:
                continue
            if any(c.name not in self.failures for c in self.sharing[item.key]):
                continue
            if self.runner.cancel(f):
                del self.pending[f]
                self.bar.update()
                # (the sharers of the task that failed still count it: they finish in ``finish``)
                for c in self.sharing[item.key]:
                    self.remaining[c] -= 1
                    if self.remaining[c] == 0:
                        self.configuration_done(c)

    def finish(self, fut) -> None:
        """A task is done: keep its result or record the failure, and move its configuration on."""
        stage, item, evaluation = self.pending.pop(fut)
        exc = fut.exception()
        if exc is not None and not isinstance(exc, TmflutterError):
            raise exc
        if stage == "identify":
            configs = self.sharing[item.key]
            if exc is not None:
                for config in configs:
                    self.failures.setdefault(config.name, f"identification at V = "
                                             f"{item.case.operating_point.airspeed_m_s:.4g} m/s: {exc}")
                for config in configs:
                    self.cancel_configuration(config)
            else:
                self.keep(stage, item, evaluation, fut.result())
            self.bar.update()
            for config in configs:
                self.remaining[config] -= 1
                if self.remaining[config] == 0:
                    self.configuration_done(config)
        else:
            if exc is not None:
                self.failures[item.name] = f"evaluation: {exc}"
            else:
                self.keep(stage, item, evaluation, fut.result())
            self.bar.update()

    def run(self, jobs: int, scheduler: str | None, progress: bool):
        """Compute what the cache does not hold, on the runner that ``jobs``/``scheduler`` select."""
        todo = self.reuse_cached_identifications()
        n_tasks = len(self.sharing)
        self.runner = make_runner(jobs, scheduler)
        self.stats["workers"] = self.runner.description
        self.bar = Progress(n_tasks + len(self.tasks), progress, f"study {self.study.name}", unit="task",
                            initial=n_tasks - len(todo))
        try:
            for config, n in self.remaining.items():
                if n == 0:
                    self.configuration_done(config)
            for task in todo:
                self.pending[self.runner.submit(run_identification, task)] = ("identify", task, None)
            while self.pending:
                done, _ = self.runner.wait_first(set(self.pending))
                for fut in done:
                    self.finish(fut)
        except BaseException:
            # stopping (Ctrl-C, an error): keep what the workers have finished or are finishing
            for fut, (stage, item, evaluation) in self.runner.salvage(self.pending):
                if fut.exception() is None:
                    self.keep(stage, item, evaluation, fut.result())
            raise
        finally:
            self.bar.close()
            self.runner.close()
        self.stats["wall_s"] = time.perf_counter() - self.t0
        return self.kind.table(self.study, self.inputs, self.results, self.failures, self.stats)
