"""``metaswarm coco``: the bbob suite for one or more algorithms, through the experiment runner.

It follows the command-line rules of :mod:`metaswarm.tools.cliargs`: ``--set`` for
hyperparameters, ``--out``/``--overwrite``, ``--quiet``, and after Ctrl-C the records kept and
the ``--resume`` command that continues. It needs the ``coco`` extra (``pip install
'metaswarm[coco]'``: ``cocoex`` for the suite, ``cocopp`` for COCO's post-processing, which it
announces before it starts, and which ``--no-cocopp`` skips).
"""

from __future__ import annotations

import argparse
import shlex
from importlib import resources
from pathlib import Path

from metaswarm import Command, ConfigError

from .bbob import BBOB_DIMENSIONS
from .suite import (
    COCO_SUITES, CONSTRAINED, CocoSuite, check_budget_multiplier, load_suite, parse_algorithms, parse_indices,
)

#: Suite files shipped with the plugin, run by name: ``metaswarm coco --suite bbob-paper``.
BUNDLED = {"bbob-paper": "bbob-paper.toml"}
#: The highest instance number ``--instances`` accepts.
MAX_INSTANCE = 10_000


def bundled_suite_path(name: str):
    return resources.files(__package__).joinpath("experiments", BUNDLED[name])


def _configure(p: argparse.ArgumentParser) -> None:
    from metaswarm.tools.cliargs import add_out_options, add_quiet_option, add_seed_option, add_set_option, positive_int

    p.add_argument("algorithms", nargs="*", metavar="ALGORITHM",
                   help="registered algorithm(s), side by side in the report (or give --suite)")
    p.add_argument("--suite", metavar="FILE.toml|NAME",
                   help=f"a suite file (algorithms with labels and parameters, dims, functions...), or a bundled one: "
                        f"{', '.join(BUNDLED)}; the options below override it")
    p.add_argument("--dims", metavar="LIST", help=f"dimensions, from {','.join(map(str, BBOB_DIMENSIONS))} (default: 2,3,5,10,20)")
    p.add_argument("--functions", metavar="LIST", help="bbob functions, e.g. 1-24 or 1,8,15 (default: 1-24)")
    p.add_argument("--instances", metavar="LIST", help="instances, one run each (default: 1-15)")
    p.add_argument("--budget-multiplier", type=float, metavar="B", help="budget B x d FEs per run (default: 1e4)")
    p.add_argument("--constraint-handling", metavar="NAME",
                   help="with --suite bbob-constrained: the constraint method of every algorithm (feasibility, epsilon, "
                        "stochastic_ranking, penalty, or a plugin's), over the suite file's; default: the file's, else "
                        "feasibility")
    add_set_option(p, what="hyperparameter of every ALGORITHM named on the command line, e.g. population_size=40")
    add_seed_option(p, default_text="the suite file's, else 2009; every run's seed derives from it")
    add_out_options(p, default="results/coco-<algorithms>", writes="the run records, COCO's data and the report")
    p.add_argument("--workers", type=positive_int, metavar="N",
                   help="worker processes (default: all cores); with --dask local, the LocalCluster's workers")
    p.add_argument("--dask", metavar="ADDRESS|local", help="run on Dask: a scheduler address or 'local'")
    p.add_argument("--resume", action="store_true", help="keep the sound records in --out and do only the missing runs")
    p.add_argument("--no-cocopp", action="store_true",
                   help="do not run cocopp's post-processing after the runs (it can take minutes)")
    add_quiet_option(p)


def suite_from_args(args: argparse.Namespace) -> CocoSuite:
    """The suite of a command line: a suite file (if any) with the command-line options over it."""
    import dataclasses

    from metaswarm.tools.cliargs import assignments

    overrides = assignments(getattr(args, "algorithm_set", None))
    if overrides and not args.algorithms:
        raise ConfigError("--set applies to the algorithms named on the command line; with --suite alone, "
                          "set the parameters in the suite file")
    named = [{"name": name, **overrides} for name in args.algorithms] if overrides else list(args.algorithms)
    if args.suite:
        path = bundled_suite_path(args.suite) if args.suite in BUNDLED else Path(args.suite)
        if not Path(str(path)).is_file():
            raise ConfigError(f"--suite {args.suite}: no such file (bundled suites: {', '.join(BUNDLED)})")
        suite = load_suite(Path(str(path)))
        if args.algorithms:
            suite = dataclasses.replace(suite, algorithms=parse_algorithms(named, "command line"))
    else:
        if not args.algorithms:
            raise ConfigError("give at least one ALGORITHM (e.g. metaswarm coco cmaes) or --suite FILE")
        suite = CocoSuite(algorithms=parse_algorithms(named, "command line"))
    from metaswarm.tools.sizing import coco_work, index_ranges

    changes = {}
    # index_ranges checks each range against its bounds before expanding it (1-10**12 is refused at once)
    if args.dims is not None:
        dims = index_ranges(args.dims, "--dims", high=max(BBOB_DIMENSIONS))
        changes["dims"] = parse_indices(list(dims), "--dims", BBOB_DIMENSIONS)
    if args.functions is not None:
        changes["functions"] = index_ranges(args.functions, "--functions", high=COCO_SUITES[suite.suite])
    if getattr(args, "constraint_handling", None) is not None:
        from metaswarm.experiments.spec.items import check_constraint_handling

        if not suite.constrained:
            raise ConfigError(f"--constraint-handling applies to a constrained suite (--suite {CONSTRAINED}); "
                              f"the {suite.suite} suite has no constraints")
        check_constraint_handling(args.constraint_handling, {}, "--constraint-handling")
        changes["handling"] = tuple((label, args.constraint_handling, ()) for label in suite.labels)
    if args.instances is not None:
        changes["instances"] = index_ranges(args.instances, "--instances", high=MAX_INSTANCE)
    if args.budget_multiplier is not None:
        check_budget_multiplier(args.budget_multiplier, "--budget-multiplier")
        changes["budget_multiplier"] = args.budget_multiplier
    if args.seed is not None:
        if args.seed < 0:
            raise ConfigError(f"--seed {args.seed} is invalid: must be >= 0")
        changes["seed"] = args.seed
    suite = dataclasses.replace(suite, **changes)
    coco_work(len(suite.algorithms), suite.dims, suite.functions, suite.instances)
    return suite


def run_suite(suite: CocoSuite, out: Path, *, workers=None, dask=None, resume=False, cocopp=True,
              progress=None, command: str = "", overwrite: bool = False) -> Path:
    """Run (what is missing of) a suite into ``out`` and write its report; returns REPORT.md.
    ``overwrite`` discards an earlier suite's records and report there, once everything has been
    checked and the directory's lock is held (:func:`metaswarm.experiments.store.prepare_out`).

    Before cocopp's post-processing (minutes for a full suite) a line on stderr says that it
    starts and how to skip it, unless ``progress`` is ``False``."""
    import importlib.util
    import sys

    from metaswarm.base.io import out_dir_lock, prepare_out_dir
    from metaswarm.experiments.store import prepare_out
    from metaswarm.experiments.runner import make_executor, run_tasks
    from metaswarm.experiments.store import Store
    from metaswarm.registry import get_registry

    from .report import write_coco_report
    from .suite import execute_coco_run, plan_suite

    registry = get_registry()
    for label, spec in suite.algorithms:
        try:
            spec.build(registry)
        except ConfigError as exc:
            raise ConfigError(f"algorithm '{label}': {exc}") from None
    registry.make_problem("bbob", function=1, instance=1, dim=2)  # a clear error without cocoex
    if dask is not None and not dask.strip():
        raise ConfigError("--dask: give a scheduler address (tcp://host:8786) or 'local'")
    tasks = plan_suite(suite)
    prepare_out_dir(out)
    with out_dir_lock(out):  # a second process on this --out is refused
        prepare_out(out, resume, overwrite)
        store = Store(out)
        summary = run_tasks(tasks, store, resume=resume, progress=progress, execute=execute_coco_run,
                            executor_factory=lambda: make_executor(workers, dask))
        invocation = {"command": command, "executed": summary.executed, "reused": summary.reused,
                      "executor": summary.executor, "run_seconds": round(summary.seconds, 2)}
        if cocopp and progress is not False and importlib.util.find_spec("cocopp") is not None:
            print(f"running cocopp's post-processing into {out / 'cocopp'} (it can take minutes; "
                  f"--no-cocopp skips it, and the report tells how to run it later)", file=sys.stderr, flush=True)
        report = write_coco_report(suite, tasks, store, out, invocation=invocation, cocopp=cocopp)
    print(f"{suite.title}: {len(tasks)} runs ({summary.executed} executed"
          + (f", {summary.reused} reused" if summary.reused else "") + f") in {summary.seconds:.1f} s"
          + (f" on {summary.executor}" if summary.executor else ""))
    print(f"report: {report}")
    return report


def _run(args: argparse.Namespace) -> int:
    from metaswarm.base.errors import UsageError
    from metaswarm.experiments.command import records_kept
    from metaswarm.experiments.store import check_resume_or_overwrite, slug
    from metaswarm.tools.cliargs import InterruptSummary, on_interrupt

    suite = suite_from_args(args)
    if args.workers is not None:
        from metaswarm.tools.sizing import worker_work

        worker_work(args.workers, "--workers", "the coco suite")
    out = args.out if args.out is not None else Path("results") / ("coco-" + "-".join(slug(l) for l in suite.labels))
    parts = ["metaswarm", "coco", *args.algorithms]
    for flag in ("suite", "dims", "functions", "instances", "budget_multiplier", "seed", "out", "workers", "dask"):
        value = getattr(args, flag)
        if value is not None:
            parts += [f"--{flag.replace('_', '-')}", f"{value:g}" if isinstance(value, float) else str(value)]
    for item in args.algorithm_set or ():
        parts += ["--set", item]
    parts += [f for f, on in (("--resume", args.resume), ("--no-cocopp", args.no_cocopp)) if on]
    check_resume_or_overwrite(args.resume, args.overwrite, UsageError)
    resume_line = shlex.join(parts + ([] if args.resume else ["--resume"]))

    def summarize() -> InterruptSummary:
        kept = records_kept(out)
        return InterruptSummary(suite.title, kept, resume_line if kept else None, "no run had finished: nothing to resume")

    with on_interrupt(summarize):
        run_suite(suite, out, workers=args.workers, dask=args.dask, resume=args.resume, cocopp=not args.no_cocopp,
                  progress=False if args.quiet else None, command=shlex.join(parts), overwrite=args.overwrite)
    return 0


coco_command = Command(
    "coco", "run COCO's bbob suite: runtime ECDFs, COCO's data format, cocopp",
    _configure, _run,
    "Run algorithms on COCO's bbob suite (functions x instances x dimensions, one run per instance,\n"
    "budget B x d FEs, stop at f_opt + 1e-8) through the experiment runner: local processes or Dask,\n"
    "one record per run, --resume after an interruption. Writes REPORT.md with runtime ECDFs per\n"
    "dimension and function group, COCO's data folders (coco/<algorithm>/, read by cocopp) and, when\n"
    "cocopp is installed, its output (cocopp/index.html).\n"
    "Examples:\n"
    "  metaswarm coco cmaes --dims 2,5 --budget-multiplier 1e3 --out results/coco-cmaes\n"
    "  metaswarm coco cmaes jade pso --dims 2,5,10 --instances 1-5 --workers 2\n"
    "  metaswarm coco --suite bbob-paper --out results/bbob-paper",
)
