"""Planning and running an experiment: tasks, ``execute_run``, and the executors.

Every executor calls the same function, :func:`execute_run`, on the same small
:class:`~metaswarm.experiments.store.Task` objects, and each run is seeded from its own
derived seed alone, so results are identical number for number whatever the executor and the
number of workers. The parent process keeps only a bounded number of runs in flight and writes
each record as soon as it arrives, so its memory does not grow with the number of runs.

Executors:

* :class:`InProcessExecutor` (``--workers 1``),
* :class:`ProcessExecutor` (``--workers N``: a pool of N local processes, the default),
* :class:`DaskExecutor` (``--dask ADDRESS`` for an existing cluster, ``--dask local`` for a
  :class:`distributed.LocalCluster` of ``--workers`` processes).

One module because the run tasks, their executors (processes, Dask) and the resume logic share one record format and one seed derivation; splitting them is planned with the flight run kind.
"""

from __future__ import annotations

import functools
import os
import sys
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any

from metaswarm.tools.config import RunSpec
from metaswarm.base.errors import ConfigError, MetaswarmError, shorten
from metaswarm.base.limits import check_run_memory, check_runs
from metaswarm.experiments.seeds import run_seed
from metaswarm.experiments.spec import ExperimentSpec, SectionSpec
from metaswarm.experiments.store import Store, Task, canonical, plain, record_path, task_key


class RunFailed(MetaswarmError):
    """A run raised an exception; the records already written are kept."""


# ------------------------------------------------------------------------------------- planning
def section_tasks(section: SectionSpec, runs: int) -> list[Task]:
    """The tasks of a section, in report order (cell by cell, run by run)."""
    tasks = []
    seen: set[tuple[str, str]] = set()
    for cell in section.cells():
        ident = (cell.problem.label, cell.algorithm.label)
        if ident in seen:  # the base cell of a sweep appears once per swept parameter
            continue
        seen.add(ident)
        for run in range(runs):
            seed = run_seed(section.seed, cell.problem.label, cell.algorithm.label, run)
            handling = {} if cell.algorithm.constraint_handling is None else {
                "constraint_handling": cell.algorithm.constraint_handling,
                "constraint_params": dict(cell.algorithm.constraint_params)}
            spec = RunSpec(problem=cell.problem.spec, algorithm=cell.algorithm.spec,
                           termination=section.termination_for(cell), seed=seed, **section.run_for(cell), **handling)
            run_spec = spec.model_dump(mode="json")
            path = record_path(section.name, cell.problem.label, cell.algorithm.label, run)
            tasks.append(Task(section.name, cell.problem.label, cell.algorithm.label, run, seed, run_spec,
                              task_key(run_spec), path))
    return tasks


def planned_runs(experiment: ExperimentSpec, *, quick: bool = False, runs: int | None = None) -> int:
    """How many runs :func:`plan` would make (counted without making them)."""
    total = 0
    for section in experiment.sections:
        cells = {(c.problem.label, c.algorithm.label) for c in section.cells()}
        total += len(cells) * section.runs_for(quick=quick, override=runs)
    return total


def plan(experiment: ExperimentSpec, *, quick: bool = False, runs: int | None = None) -> list[Task]:
    """The tasks of every section; more than ``METASWARM_MAX_RUNS`` (:mod:`metaswarm.base.limits`) are refused."""
    check_runs(planned_runs(experiment, quick=quick, runs=runs), f"experiment '{experiment.name}'")
    tasks: list[Task] = []
    for section in experiment.sections:
        tasks += section_tasks(section, section.runs_for(quick=quick, override=runs))
    return tasks


def validate_buildable(experiment: ExperimentSpec, registry) -> None:
    """Build every problem and algorithm once, in the parent, so bad names and values fail before
    any run (with the section and label in the message)."""
    built: dict[str, Any] = {}
    checked: set[tuple[str, str]] = set()
    for section in experiment.sections:
        for cell in section.cells():
            objects = []
            for kind, item in (("problem", cell.problem), ("algorithm", cell.algorithm)):
                key = kind + canonical(item.spec.model_dump(mode="json"))
                if key not in built:
                    try:
                        built[key] = item.spec.build(registry)
                    except (MetaswarmError, ValueError, TypeError) as exc:
                        raise ConfigError(f"section '{section.name}', {kind} '{shorten(item.label)}': {exc}") from None
                objects.append(key)
            if tuple(objects) not in checked:  # the swarm of this pair must fit in memory
                checked.add(tuple(objects))
                try:
                    check_run_memory(built[objects[1]], built[objects[0]])
                except ConfigError as exc:
                    raise ConfigError(f"section '{section.name}', {shorten(cell.algorithm.label)} on "
                                      f"{shorten(cell.problem.label)}: {exc}") from None
            run = section.run_for(cell)
            if run:
                try:
                    registry.run_kind(run["kind"]).validate(run["run"])
                except MetaswarmError as exc:
                    raise ConfigError(f"section '{section.name}', cell {shorten(cell.algorithm.label)} on "
                                      f"{shorten(cell.problem.label)}: {exc}") from None


# ------------------------------------------------------------------------------------- one run
@functools.lru_cache(maxsize=16)
def _problem(problem_json: str):
    from metaswarm.tools.config import ProblemSpec
    from metaswarm.registry import get_registry

    import json

    return ProblemSpec.model_validate(json.loads(problem_json)).build(get_registry())


def execute_run(task: Task) -> dict[str, Any]:
    """Do one run; returns its payload ``{"key", "result", "metrics", "cpu_s"}`` (plain JSON data).

    ``cpu_s`` is the CPU time of the run and its solution metrics in the worker (the wall time
    is the result's ``elapsed_s``; on a busy machine the two differ).

    The same function in every executor. The problem is built once per worker process and
    reused (problems are immutable); the optimizer is built anew for each run.
    """
    from metaswarm.registry import get_registry

    cpu0 = time.process_time()
    registry = get_registry()
    spec = RunSpec.model_validate(task.run_spec)
    problem = _problem(canonical(task.run_spec["problem"]))
    result, metrics = spec.execute_kind(registry, problem)
    return {"key": task.key, "result": plain(result.to_dict()), "metrics": plain(metrics or {}),
            "cpu_s": time.process_time() - cpu0}


def _safe_execute(task: Task, execute: Callable[[Task], dict[str, Any]] | None = None) -> dict[str, Any]:
    try:
        return (execute or execute_run)(task)
    except Exception as exc:  # carried back as data: every executor reports failures alike
        return {"key": task.key, "error": f"{type(exc).__name__}: {exc}"}


def init_worker(parent_pid: int | None = None) -> None:
    """Build the registry once per worker; exit when the parent process is gone.

    A pool worker waits on its task queue forever once its parent is killed (SIGKILL runs no
    clean-up), so a watchdog thread ends it, and with it the last user of the fork server.
    """
    from metaswarm.registry import get_registry

    get_registry()
    if parent_pid is not None:
        import threading

        def watch() -> None:
            while True:
                time.sleep(0.5)
                try:
                    os.kill(parent_pid, 0)
                except ProcessLookupError:
                    os._exit(1)
                except PermissionError:  # the pid was reused by another user's process
                    os._exit(1)

        threading.Thread(target=watch, name="metaswarm-parent-watch", daemon=True).start()


# ------------------------------------------------------------------------------------- executors
def process_context():
    """How run and report workers start (:func:`metaswarm.core.parallel.process_context`), from a fork
    server that imported this module once."""
    from metaswarm.core.parallel import process_context as start_method

    return start_method("metaswarm.experiments.runner")


class InProcessExecutor:
    """Runs the tasks one after the other in this process (``--workers 1``)."""

    description = "1 worker (this process)"

    def __init__(self):
        self.workers = 1

    def map_unordered(self, fn: Callable, tasks: Iterable[Task]) -> Iterator[dict]:
        for task in tasks:
            yield fn(task)

    def close(self) -> None:
        pass


class _WindowedExecutor:
    """Keeps at most ``window`` tasks in flight; yields results as they complete."""

    workers: int

    def _window(self) -> int:
        return max(2, 2 * self.workers)


class ProcessExecutor(_WindowedExecutor):
    """A pool of local worker processes (``--workers N``)."""

    def __init__(self, workers: int):
        from concurrent.futures import ProcessPoolExecutor

        self.workers = workers
        self.description = f"{workers} local worker processes"
        self._pool = ProcessPoolExecutor(max_workers=workers, mp_context=process_context(), initializer=init_worker,
                                         initargs=(os.getpid(),))

    def map_unordered(self, fn: Callable, tasks: Iterable[Task]) -> Iterator[dict]:
        from concurrent.futures import FIRST_COMPLETED, wait

        it = iter(tasks)
        pending = set()
        for task in it:
            pending.add(self._pool.submit(fn, task))
            if len(pending) >= self._window():
                break
        from concurrent.futures.process import BrokenProcessPool

        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                try:
                    result = future.result()
                except BrokenProcessPool:
                    raise RunFailed("a worker process died (killed, out of memory, or, from a Python script, a "
                                    "call not guarded by `if __name__ == \"__main__\":`); the records written "
                                    "so far are kept: continue with --resume") from None
                nxt = next(it, None)
                if nxt is not None:
                    pending.add(self._pool.submit(fn, nxt))
                yield result

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)


#: Variables the Dask nanny would set for its workers and that the LocalCluster we start leaves
#: unset (the workers then run with glibc's default allocator settings, as pool workers do).
DASK_UNSET_ENV = ("MALLOC_TRIM_THRESHOLD_",)
#: Dask settings of the LocalCluster we start. A worker's event loop wakes up for its
#: statistical profiler (every 10 ms), its loop-health tick (20 ms), memory monitor (100 ms) and
#: system monitor (500 ms); each wake-up takes the GIL from the run. Runs are long tasks that
#: need none of these: the profiler is off and the monitors look once a second or less.
DASK_LOCAL_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.admin.system-monitor.gil.enabled": False,
}


class DaskExecutor(_WindowedExecutor):
    """Dask distributed: an existing scheduler (``tcp://host:8786``) or ``local`` (a LocalCluster)."""

    def __init__(self, address: str, workers: int):
        try:
            import logging

            from distributed import Client, LocalCluster
        except ImportError:
            raise ConfigError("--dask needs the 'distributed' package: pip install 'metaswarm[dask]'") from None
        self._cluster = None
        if address == "local":
            import dask

            # The nanny sets MALLOC_TRIM_THRESHOLD_=65536 for its workers by default: glibc then
            # returns freed memory to the system at once and takes it back at the next run, a
            # page fault storm that costs PPPIO runs ~1.6x the CPU time of a process pool.
            settings = {f"distributed.nanny.pre-spawn-environ.{k}": None for k in DASK_UNSET_ENV}
            environ = dict(os.environ)
            try:
                with dask.config.set({**settings, **DASK_LOCAL_CONFIG}):
                    self._cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                                 dashboard_address=":0", silence_logs=logging.ERROR)
            finally:
                # the nanny writes its pre-spawn variables into this process's environment, where
                # every process started later would inherit them: put it back as it was
                for key in set(os.environ) - set(environ):
                    del os.environ[key]
                os.environ.update(environ)
            self._client = Client(self._cluster)
            self.description = f"Dask LocalCluster of {workers} worker processes"
        else:
            try:
                self._client = Client(address, timeout="15s")
            except (OSError, TimeoutError, ValueError) as exc:
                raise ConfigError(f"--dask {address}: cannot reach the Dask scheduler ({type(exc).__name__}: {exc})") from None
            info = self._client.scheduler_info()
            n = len(info.get("workers", {}))
            self.description = f"Dask cluster at {address} ({n} workers)"
        self.workers = max(1, sum(w.get("nthreads", 1) for w in self._client.scheduler_info().get("workers", {}).values()))

    def map_unordered(self, fn: Callable, tasks: Iterable[Task]) -> Iterator[dict]:
        from distributed import as_completed

        it = iter(tasks)
        futures = as_completed()
        n = 0
        for task in it:
            futures.add(self._client.submit(fn, task, pure=False))
            n += 1
            if n >= self._window():
                break
        for future in futures:
            result = future.result()
            future.release()
            nxt = next(it, None)
            if nxt is not None:
                futures.add(self._client.submit(fn, nxt, pure=False))
            yield result

    def close(self) -> None:
        try:
            self._client.close()
        finally:
            if self._cluster is not None:
                self._cluster.close()


def default_workers() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def make_executor(workers: int | None = None, dask: str | None = None):
    workers = workers or default_workers()
    if dask is not None:
        return DaskExecutor(dask, workers)
    if workers == 1:
        return InProcessExecutor()
    return ProcessExecutor(workers)


# ------------------------------------------------------------------------------------- running
@dataclass
class RunSummary:
    total: int = 0
    reused: int = 0
    executed: int = 0
    shared: int = 0  # records written from a run of another section with the same key
    redone_corrupt: list[str] = field(default_factory=list)
    seconds: float = 0.0
    executor: str = ""


def run_tasks(
    tasks: list[Task],
    store: Store,
    *,
    resume: bool,
    executor_factory: Callable[[], Any],
    progress: bool | None = None,
    warn: Callable[[str], None] = lambda msg: print(msg, file=sys.stderr),
    execute: Callable[[Task], dict[str, Any]] | None = None,
) -> RunSummary:
    """Run what is not done yet and write one record per task as results arrive.

    ``execute`` replaces :func:`execute_run` (a picklable function of a task returning the same
    payload), for runs that need more than a run spec, such as an observer.
    """
    summary = RunSummary(total=len(tasks))
    t0 = time.perf_counter()
    todo: list[Task] = []
    corrupt: list[tuple[Task, str]] = []
    if resume:
        store.check_holds_only({task.section for task in tasks})
        removed = store.clean_temporary()
        if removed:
            warn(f"resume: removed {removed} temporary file(s) of interrupted writes")
        for task in tasks:
            state, why = store.status(task)
            if state == "done":
                summary.reused += 1
            elif state == "other":
                raise ConfigError(
                    f"--resume: {store.path(task)}: {why}; the experiment file changed since those records "
                    f"were made. Use another --out directory (nothing was changed)"
                )
            else:
                todo.append(task)
                if state == "corrupt":
                    corrupt.append((task, why))
        for task, why in corrupt:  # only once no record of another configuration was found
            moved = store.quarantine(task)
            summary.redone_corrupt.append(f"{task.path} ({why})")
            warn(f"resume: {task.path} is corrupt ({why}); moved to {moved.name}, the run is redone")
    else:
        todo = list(tasks)

    by_key: dict[str, list[Task]] = {}
    for task in todo:
        by_key.setdefault(task.key, []).append(task)
    unique = [group[0] for group in by_key.values()]
    summary.shared = len(todo) - len(unique)
    if not unique:
        summary.seconds = time.perf_counter() - t0
        return summary

    executor = executor_factory()
    summary.executor = executor.description
    from metaswarm.tools.progress import ProgressReport

    # a bar on a terminal, a line every few seconds when stderr is piped (CI, tee)
    bar = ProgressReport(len(unique), "runs", "runs", mode="off" if progress is False else "auto")
    try:
        run = _safe_execute if execute is None else functools.partial(_safe_execute, execute=execute)
        for payload in executor.map_unordered(run, unique):
            if "error" in payload:
                task = by_key[payload["key"]][0]
                raise RunFailed(
                    f"run {task.run} of {task.algorithm_label} on {task.problem_label} (section {task.section}, "
                    f"seed {task.seed}) failed: {payload['error']}. The {summary.executed} records written so far "
                    f"are kept; fix the cause and continue with --resume"
                )
            for task in by_key.pop(payload["key"]):
                store.write(task, payload)
            summary.executed += 1
            bar.update(summary.executed)
    finally:
        bar.close()
        store.sync()
        executor.close()
    summary.seconds = time.perf_counter() - t0
    return summary

