"""The ``metaswarm experiment`` and ``metaswarm reproduce`` commands.

They follow the rules of :mod:`metaswarm.tools.cliargs`: ``--out``/``--overwrite`` (an output
folder that holds run records is refused unless ``--resume`` keeps them or ``--overwrite``
discards them), ``--quiet``, and after Ctrl-C the records kept and the exact ``--resume``
command line that continues. Seeds, algorithms and their hyperparameters come from the
experiment file: every run's seed derives from the file's base seed (:mod:`.seeds`).
"""

from __future__ import annotations

import argparse
import shlex
from pathlib import Path

from metaswarm.tools.cliargs import (
    InterruptSummary, UsageError, add_allow_module_option, add_out_options, add_quiet_option, allowed_modules_of,
    on_interrupt,
)
from metaswarm.tools.cliargs import positive_int as _positive_int
from metaswarm.registry.entries import Command
from metaswarm.base.errors import ConfigError


def _add_execution_options(p: argparse.ArgumentParser, default_out: str) -> None:
    add_out_options(p, default=default_out, writes="the run records and the report")
    p.add_argument("--runs", type=_positive_int, metavar="N", help="runs per cell, overriding the experiment file")
    p.add_argument("--workers", type=_positive_int, metavar="N",
                   help="worker processes (default: all cores); with --dask local, the LocalCluster's workers")
    p.add_argument("--dask", metavar="ADDRESS|local",
                   help="run on Dask distributed: a scheduler address (tcp://host:8786) or 'local' for a LocalCluster")
    p.add_argument("--resume", action="store_true",
                   help="keep the sound records already in --out and do only the missing or corrupt runs")
    add_allow_module_option(p)
    add_quiet_option(p)


def records_kept(out: Path) -> list[str]:
    """What an interrupted experiment leaves in ``out``: the number of run records, if any."""
    root = out / "records"
    count = sum(1 for _ in root.rglob("run-*.json")) if root.is_dir() else 0
    return [f"{count} run record{'s' if count != 1 else ''} in {out / 'records'}"] if count else []


def execute(spec_path: Path, args: argparse.Namespace, *, quick: bool, default_out: Path, command_line: str) -> int:
    """Load, validate, run (what is missing), and report. Shared by both commands."""
    from metaswarm.experiments import run_and_report
    from metaswarm.experiments.spec import load_experiment
    from metaswarm.tools.sizing import experiment_work, worker_work

    experiment = load_experiment(spec_path, allowed_modules=allowed_modules_of(args))
    from metaswarm.registry import get_registry

    experiment_work(experiment, quick=quick, runs=args.runs, registry=get_registry())  # sized before any run is planned
    if args.workers is not None:
        worker_work(args.workers, "--workers", "the experiment")
    if args.dask is not None and not args.dask.strip():
        raise ConfigError("--dask: give a scheduler address (tcp://host:8786) or 'local'")
    out = args.out if args.out is not None else default_out
    from metaswarm.experiments.store import check_resume_or_overwrite

    check_resume_or_overwrite(args.resume, args.overwrite, UsageError)
    resume_line = command_line if args.resume else command_line + " --resume"

    def summarize() -> InterruptSummary:
        kept = records_kept(out)
        return InterruptSummary(f"{experiment.title}", kept, resume_line if kept else None,
                                "no run had finished: nothing to resume")

    with on_interrupt(summarize):
        report, summary, tasks = run_and_report(experiment, out, workers=args.workers, dask=args.dask,
                                                runs=args.runs, quick=quick, resume=args.resume,
                                                command=command_line, progress=False if args.quiet else None,
                                                overwrite=args.overwrite)
    done = f"{summary.executed} executed" + (f", {summary.reused} reused" if summary.reused else "") + \
        (f", {summary.shared} shared" if summary.shared else "")
    print(f"{experiment.title}: {len(tasks)} runs ({done}) in {summary.seconds:.1f} s"
          + (f" on {summary.executor}" if summary.executor else ""))
    print(f"report: {report}")
    return 0


def _command_line(name: str, target: str | None, args: argparse.Namespace, extra: list[str]) -> str:
    parts = ["metaswarm", name] + ([target] if target else []) + extra
    for flag in ("out", "runs", "workers", "dask"):
        value = getattr(args, flag, None)
        if value is not None:
            parts += [f"--{flag}", str(value)]
    for name in getattr(args, "allow_module", None) or ():
        parts += ["--allow-module", name]
    if args.resume:
        parts.append("--resume")
    return shlex.join(parts)


# ------------------------------------------------------------------------------------- experiment
def _configure_experiment(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", type=Path, metavar="FILE.toml", help="experiment spec (a section or a suite of parts)")
    _add_execution_options(p, "results/<FILE name without .toml>")
    p.add_argument("--quick", action="store_true", help="use each section's quick_runs instead of runs")


def _run_experiment(args: argparse.Namespace) -> int:
    default_out = Path("results") / args.file.stem
    extra = ["--quick"] if args.quick else []
    return execute(args.file, args, quick=args.quick, default_out=default_out,
                   command_line=_command_line("experiment", str(args.file), args, extra))


# ------------------------------------------------------------------------------------- reproduce
def _configure_reproduce(p: argparse.ArgumentParser) -> None:
    p.add_argument("name", nargs="?", default="paper", metavar="NAME",
                   help="bundled experiment (default: paper); see --list")
    _add_execution_options(p, "results/NAME, or results/NAME-full with --full")
    p.add_argument("--full", action="store_true",
                   help="each section's full number of runs per cell (the paper: 30, its readings study: 20)")
    p.add_argument("--list", action="store_true", help="list the bundled experiments and exit")


def _run_reproduce(args: argparse.Namespace) -> int:
    from metaswarm.registry import get_registry

    registry = get_registry()
    if args.list:
        width = max((len(name) for name in registry.experiments), default=0)
        for r in sorted(registry.experiments.values(), key=lambda r: r.name):
            print(f"{r.name:<{width}}  [{r.provider}]  {r.description}")
        if not registry.experiments:
            print("no bundled experiments installed")
        return 0
    entry = registry.experiment(args.name)
    path = Path(str(entry.path))
    default_out = Path("results") / (args.name + ("-full" if args.full else ""))
    extra = ["--full"] if args.full else []
    return execute(path, args, quick=not args.full, default_out=default_out,
                   command_line=_command_line("reproduce", args.name, args, extra))


experiment_command = Command(
    "experiment", "run an experiment file: problems × algorithms × runs, with a statistical report",
    _configure_experiment, _run_experiment,
    "Run every cell (problem × algorithm) of an experiment file the given number of times, in local\n"
    "processes (default: all cores) or on Dask, store one record per run and write REPORT.md,\n"
    "summary.csv, summary.json and figures into --out. Results are the same whatever the executor.\n"
    "Examples:\n"
    "  metaswarm experiment bench.toml --out results/bench --workers 2\n"
    "  metaswarm experiment bench.toml --out results/bench --resume          # after an interruption\n"
    "  metaswarm experiment bench.toml --out results/bench --dask tcp://scheduler:8786",
)

reproduce_command = Command(
    "reproduce", "run a bundled experiment (default: the paper's comparison)",
    _configure_reproduce, _run_reproduce,
    "Run a bundled experiment and write its report. 'metaswarm reproduce' runs the paper's\n"
    "comparison with a reduced number of runs per cell; --full runs each section's full number\n"
    "(30 per cell for the paper's parts (a)-(d), 20 for the readings study (e)).\n"
    "Examples:\n"
    "  metaswarm reproduce                      # results/paper/REPORT.md\n"
    "  metaswarm reproduce --full --workers 2   # results/paper-full/REPORT.md",
)

COMMANDS = (experiment_command, reproduce_command)
