"""Experiments: specs, seeds, runner and executors, store, statistics and reports.

Generic: nothing here knows a problem or an algorithm by name. Bundled experiments come from
plugins through the ``metaswarm_experiments`` hook.

A spec file run from Python (``metaswarm experiment bench.toml`` on the command line)::

    from metaswarm.experiments import load_experiment, run_experiment
    report = run_experiment(load_experiment("bench.toml"), "results/bench", workers=2)
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from metaswarm.experiments.spec import ExperimentSpec

# loaded on first use, so that importing the commands (every ``metaswarm`` start) stays light
_LAZY = {
    **dict.fromkeys(("DaskExecutor", "InProcessExecutor", "ProcessExecutor", "RunFailed", "execute_run",
                     "make_executor", "plan"), "runner"),
    "run_seed": "seeds",
    **dict.fromkeys(("ExperimentSpec", "SectionSpec", "load_experiment", "parse_section"), "spec"),
    **dict.fromkeys(("CorruptRecord", "Store", "Task", "read_record"), "store"),
}


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def run_experiment(
    experiment: "ExperimentSpec",
    out: str | Path,
    *,
    workers: int | None = None,
    dask: str | None = None,
    runs: int | None = None,
    quick: bool = False,
    resume: bool = False,
    progress: bool | None = None,
) -> Path:
    """Run (what is missing of) an experiment into ``out`` and write its report; returns REPORT.md."""
    return run_and_report(experiment, out, workers=workers, dask=dask, runs=runs, quick=quick, resume=resume,
                          progress=progress)[0]


def run_and_report(experiment: "ExperimentSpec", out: str | Path, *, workers: int | None = None,
                   dask: str | None = None, runs: int | None = None, quick: bool = False, resume: bool = False,
                   progress: bool | None = None, command: str | None = None, overwrite: bool = False):
    """:func:`run_experiment`, returning ``(REPORT.md path, run summary, tasks)``; ``command`` is the
    command line the report names; ``overwrite`` discards an earlier experiment's records and report
    in ``out``, once everything has been checked and the directory's lock is held
    (:func:`.store.prepare_out`). The one sequence behind ``metaswarm experiment``/``reproduce``."""
    from metaswarm.base.io import out_dir_lock, prepare_out_dir
    from metaswarm.registry import get_registry
    from metaswarm.experiments.report import write_report
    from metaswarm.experiments.runner import default_workers, make_executor, plan, run_tasks, validate_buildable
    from metaswarm.experiments.store import Store, prepare_out

    out = Path(out)
    registry = get_registry()
    validate_buildable(experiment, registry)
    tasks = plan(experiment, quick=quick, runs=runs)
    prepare_out_dir(out)
    with out_dir_lock(out):  # a second process on this --out is refused
        prepare_out(out, resume, overwrite)
        store = Store(out)
        summary = run_tasks(tasks, store, resume=resume, progress=progress,
                            executor_factory=lambda: make_executor(workers, dask))
        invocation = {"executed": summary.executed, "reused": summary.reused, "shared": summary.shared,
                      "executor": summary.executor, "run_seconds": round(summary.seconds, 2),
                      "redone_corrupt": summary.redone_corrupt}
        if command:
            invocation = {"command": command, **invocation}
        report = write_report(experiment, tasks, store, out, registry=registry, invocation=invocation,
                              workers=1 if workers == 1 else (workers or default_workers()), progress=progress)
    return report, summary, tasks


__all__ = [
    "CorruptRecord", "DaskExecutor", "ExperimentSpec", "InProcessExecutor", "ProcessExecutor", "RunFailed",
    "SectionSpec", "Store", "Task", "execute_run", "load_experiment", "make_executor", "parse_section", "plan",
    "read_record", "run_and_report", "run_experiment", "run_seed",
]
