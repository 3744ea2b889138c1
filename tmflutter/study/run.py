"""Running a sensitivity study (SPEC §5–6): every blade-parameter variant, rigid and elastic,
identified at the airspeeds of the aircraft analysis; Δω_stab on the simplified pylon model, ΔV_F of
the generic twin turboprop and the relative change of each propeller derivative against the nominal
blade of the same blade model.

Work is split into one identification per (configuration, operating point) and one evaluation
(derivatives, pylon vertex, aircraft p-k sweep) per configuration.  Each result is cached under a
digest of everything it depends on, so an interrupted study restarts where it stopped, and the same
tasks run serially, on a local process pool or on a Dask cluster with identical results.
"""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

from ..errors import InputError, TmflutterError
from ..identify import inputs_digest
from ..io.cache import read_cached_result, read_cached_transfer_matrix
from ..io.files import directory_lock, ensure_directory, remove_partial_files, write_json
from ..io.hdf5 import write_transfer_matrix
from ..present.progress import Progress
from ..transfer_matrix import combine_operating_points
from .definition import WINGTIP_COLLECTIVE_AIRSPEED_M_S, WINGTIP_CRUISE_M_S, Configuration, Study, StudyInputs
from .evaluate import ConfigurationResult, WingtipResult
from .flap import FlapTable, reachable
from .interactions import InteractionTable
from .screening import ScreeningTable
from .thrust import ThrustTable
from .runners import make_runner
from .table import SensitivityTable
from .tasks import (IdentificationTask, evaluation_key, expected_fingerprints, run_evaluation, run_identification,
                    run_wingtip_evaluation, study_tasks)
from .wingtip import WingtipTable, resolve_collectives, rotor_at, wingtip_model_digest, wingtip_rotor


def run_study(study: Study, inputs: StudyInputs, out_dir: str | Path, jobs: int = 1, scheduler: str | None = None,
              progress: bool = False, on_identified=None) -> SensitivityTable | FlapTable:
    """Run (or resume) a study into ``out_dir``: cache under ``out_dir/cache``, the configurations'
    transfer matrices under ``out_dir/transfer_matrices``; returns the table (``report.write_outputs``
    writes the report files).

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
    study, inputs = prepare(study, inputs)
    with directory_lock(ensure_directory(out_dir)):
        return StudyRun(study, inputs, Path(out_dir), on_identified).run(jobs, scheduler, progress)


def prepare(study: Study, inputs: StudyInputs) -> tuple[Study, StudyInputs]:
    """The study as it runs on these inputs: the flap study without the ν_β below a hub's lowest,
    the wingtip study's pitch offsets as collective trims, the pylon map widened where the study
    asks (all idempotent)."""
    inputs = inputs.for_study(study)
    if study.variants:
        clash = [v.name for v in study.variants if inputs.variants.get(v.name, v) != v]
        if clash:
            raise InputError(f"the variants file already defines {clash[0]}, a name the {study.name} study gives "
                             "one of its combinations: rename it")
        inputs = replace(inputs, variants={**inputs.variants, **{v.name: v for v in study.variants}})
    if study.kind == "flap":
        study = replace(study, configurations=reachable(study.configurations, inputs.propeller, inputs.settings))
    if study.kind == "wingtip":
        if inputs.aircraft_parameters is None:
            raise InputError("the wingtip study builds its aircraft from a parameter file (StudyInputs.for_wingtip)")
        study = resolve_collectives(study, inputs)
    return study, inputs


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
    pending : dict of future to (kind, item, key)
        Tasks on the workers: ``("identify", task, None)`` or ``("evaluate", configuration, key)``.
    stats : dict
        Counts and worker time by stage [s] for the report.
    """

    def __init__(self, study: Study, inputs: StudyInputs, out: Path, on_identified=None):
        self.t0 = time.perf_counter()
        self.study, self.inputs, self.on_identified = study, inputs, on_identified
        self.cache_tm = ensure_directory(out / "cache" / "identify")
        self.cache_ev = ensure_directory(out / "cache" / "evaluate")
        self.tm_dir = ensure_directory(out / "transfer_matrices")
        for folder in (self.cache_tm, self.cache_ev, self.tm_dir, out):
            remove_partial_files(folder)  # left by a run killed while writing
        self.tasks, self.failures = study_tasks(study, inputs)
        self.stats = {"identifications_computed": 0, "identifications_reused": 0, "evaluations_computed": 0,
                      "evaluations_reused": 0,
                      "task_s": {"identify_rigid": 0.0, "identify_elastic": 0.0, "derivatives": 0.0, "pylon": 0.0,
                                 "aircraft": 0.0}}
        self.identified: dict = {}
        self.results: dict = {}
        self.remaining: dict = {}
        self.pending: dict = {}
        self.expected_code = expected_fingerprints()
        self.runner = None
        self.bar = None
        # configurations that share an identification (same inputs: the wingtip study's mount
        # scales) wait for one run of it
        self.sharing: dict = {}
        for config, tasks in self.tasks.items():
            for task in tasks:
                self.sharing.setdefault(task.key, []).append(config)
        self.rotor = wingtip_rotor(inputs) if study.kind == "wingtip" else None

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
        study, inputs = self.study, self.inputs
        if study.kind == "wingtip":
            self.wingtip_done(config, tm)
            return
        key = evaluation_key(tm.inputs_sha256, inputs.pylon, inputs.aircraft_sha256 if study.aircraft else "none",
                             study.reference_index, study.speed_step_m_s)
        cached = read_cached_result(self.cache_ev / f"{key}.json", key)
        reused = ConfigurationResult.from_dict(cached) if cached is not None else None
        if reused is not None:
            self.results[config] = reused
            self.stats["evaluations_reused"] += 1
            self.bar.update()
            return
        fut = self.runner.submit(run_evaluation, tm, inputs.pylon, inputs.aircraft if study.aircraft else None,
                                 study.reference_index, study.speed_step_m_s)
        self.pending[fut] = ("evaluate", config, key)

    def wingtip_done(self, config: Configuration, tm) -> None:
        """Evaluate (or reuse) a wingtip configuration: its aircraft is built by the worker."""
        rotor = rotor_at(self.rotor, config.rpm_fraction)
        key = evaluation_key(tm.inputs_sha256, self.inputs.pylon, wingtip_model_digest(self.inputs, config, rotor),
                             0, self.study.speed_step_m_s)
        cached = read_cached_result(self.cache_ev / f"{key}.json", key)
        reused = WingtipResult.from_dict(cached) if cached is not None else None
        if reused is not None:
            self.results[config] = reused
            self.stats["evaluations_reused"] += 1
            self.bar.update()
            return
        fut = self.runner.submit(run_wingtip_evaluation, tm, str(self.inputs.aircraft_parameters),
                                 self.inputs.aircraft_sha256, config.nacelle_stiffness_scale, config.rpm_fraction, rotor,
                                 config.collective_offset_deg, WINGTIP_CRUISE_M_S, WINGTIP_COLLECTIVE_AIRSPEED_M_S,
                                 self.study.speed_step_m_s)
        self.pending[fut] = ("evaluate", config, key)

    def keep(self, kind: str, item, key: str | None, value) -> None:
        """Put a finished task's result into the cache (and the run's tallies)."""
        if value[-1] != self.expected_code[kind]:
            raise InputError(f"a worker ran other tmflutter code than this process ({self.runner.description}): its "
                             "results would be cached under this code's keys — install the same version everywhere")
        if kind == "identify":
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
            write_json(self.cache_ev / f"{key}.json", {"key": key, "result": res.to_dict()})
            self.results[item] = res
            self.stats["evaluations_computed"] += 1

    def cancel_configuration(self, config: Configuration) -> None:
        """A configuration failed: its identifications not yet started are not needed (unless a
        configuration that has not failed shares them)."""
        for f, (kind, item, _) in list(self.pending.items()):
            if kind != "identify" or config not in self.sharing[item.key]:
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
        kind, item, key = self.pending.pop(fut)
        exc = fut.exception()
        if exc is not None and not isinstance(exc, TmflutterError):
            raise exc
        if kind == "identify":
            configs = self.sharing[item.key]
            if exc is not None:
                for config in configs:
                    self.failures.setdefault(config.name, f"identification at V = "
                                             f"{item.case.operating_point.airspeed_m_s:.4g} m/s: {exc}")
                for config in configs:
                    self.cancel_configuration(config)
            else:
                self.keep(kind, item, key, fut.result())
            self.bar.update()
            for config in configs:
                self.remaining[config] -= 1
                if self.remaining[config] == 0:
                    self.configuration_done(config)
        else:
            if exc is not None:
                self.failures[item.name] = f"evaluation: {exc}"
            else:
                self.keep(kind, item, key, fut.result())
            self.bar.update()

    def run(self, jobs: int, scheduler: str | None, progress: bool) -> SensitivityTable:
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
            for fut, (kind, item, key) in self.runner.salvage(self.pending):
                if fut.exception() is None:
                    self.keep(kind, item, key, fut.result())
            raise
        finally:
            self.bar.close()
            self.runner.close()
        self.stats["wall_s"] = time.perf_counter() - self.t0
        if self.study.kind == "wingtip":
            return WingtipTable.from_results(self.study, self.results, self.failures, self.stats)
        if self.study.kind == "thrust":
            return ThrustTable.from_results(self.study, self.results, self.failures, self.stats)
        if self.study.kind == "flap":
            return FlapTable.from_results(self.study, self.results, self.failures, self.stats, self.inputs.propeller,
                                          self.inputs.settings)
        table = SensitivityTable.from_results(self.study, self.results, self.failures, self.stats)
        if self.study.kind == "interactions":
            return InteractionTable.from_sensitivity(table)
        if self.study.kind == "morris":
            return ScreeningTable.from_sensitivity(table)
        return table
