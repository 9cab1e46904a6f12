"""``metaswarm run``: one algorithm on one problem, from options or a run file."""

from __future__ import annotations

import argparse
import json
import sys
import textwrap
from pathlib import Path

from pydantic import ValidationError

from metaswarm.registry.entries import Command
from metaswarm.tools.cliargs import (
    InterruptSummary, UsageError, add_allow_module_option, add_out_options, add_quiet_option, add_seed_option, add_set_option,
    allowed_modules_of, assignments,
    check_out_dir, command_line, on_interrupt, positive_int, resolve_seed, seed_note,
)
from metaswarm.tools.progress import end_run, iteration_log, run_progress
from metaswarm.tools.sizing import run_work
from metaswarm.base.errors import ConfigError, format_validation_error


PROG = "metaswarm"

def _configure_run(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", type=Path, metavar="FILE", help="run file (TOML or JSON): problem, algorithm (named or composed), termination, seed; the options below override it")
    add_allow_module_option(p)
    p.add_argument("--problem", metavar="NAME", help="registered problem (see 'metaswarm list'), or your function as module:function (with --problem-set bounds=...)")
    p.add_argument("--algorithm", metavar="NAME", help="registered algorithm (see 'metaswarm list')")
    p.add_argument("--problem-set", action="append", metavar="K=V", help="problem parameter, e.g. dim=10 (repeatable)")
    add_set_option(p)
    budget = p.add_mutually_exclusive_group()
    budget.add_argument("--iterations", type=positive_int, metavar="N", help="stop after N iterations")
    budget.add_argument("--evaluations", type=positive_int, metavar="N", help="stop after N function evaluations (never exceeded)")
    p.add_argument("--target", type=float, metavar="F", help="also stop once the best cost is <= F")
    add_seed_option(p)
    p.add_argument("--constraint-handling", metavar="NAME",
                   help="how a constrained problem's rows compare: feasibility (default), epsilon, stochastic_ranking, "
                        "penalty, or a plugin's (see 'metaswarm list')")
    add_out_options(p, writes="result.json, convergence.png and problem-specific files")
    p.add_argument("--json", action="store_true", help="print the result as one JSON object")
    p.add_argument("--eval-workers", type=positive_int, metavar="N",
                   help="evaluate each batch on N local processes (same result as serial; for expensive problems)")
    p.add_argument("--eval-dask", metavar="ADDRESS|local",
                   help="evaluate each batch on Dask: a scheduler address, or 'local' for a LocalCluster of "
                        "--eval-workers processes")
    p.add_argument("--checkpoint", type=Path, metavar="FILE",
                   help="save the run to FILE every --checkpoint-every iterations; if FILE exists, resume from it")
    p.add_argument("--checkpoint-every", type=positive_int, default=10, metavar="K",
                   help="iterations between two checkpoints (default: 10)")
    add_quiet_option(p, verbose="log every iteration on stderr")


def run_spec_from_args(args: argparse.Namespace):
    """The :class:`~metaswarm.tools.config.RunSpec` a ``run`` command line describes (all validation here)."""
    from metaswarm.tools.config import RunSpec, algorithm_spec, load_run_spec

    allowed = allowed_modules_of(args)
    if args.config is not None:
        base = load_run_spec(args.config, allowed_modules=allowed).model_dump(mode="python")
        algorithm = base["algorithm"]
        problem = base["problem"]
        term = base["termination"]
        seed = base["seed"]
        handling, handling_params = base.get("constraint_handling"), base.get("constraint_params") or {}
    else:
        algorithm = problem = None
        term, seed = {}, None
        handling, handling_params = None, {}
    if getattr(args, "constraint_handling", None) is not None:
        handling, handling_params = args.constraint_handling, {}
    if args.problem is not None:
        problem = {"name": args.problem, "params": {}}
    if args.algorithm is not None:
        algorithm = {"name": args.algorithm, "params": {}}
    if problem is None:
        raise UsageError("run: give --problem NAME (or --config FILE)")
    if algorithm is None:
        raise UsageError("run: give --algorithm NAME (or --config FILE)")
    problem["params"] = {**problem.get("params", {}), **assignments(args.problem_set)}
    overrides = assignments(args.algorithm_set)
    if "phases" in algorithm:
        algorithm.update(overrides)
    else:
        algorithm["params"] = {**algorithm.get("params", {}), **overrides}
    if args.iterations is not None or args.evaluations is not None:
        term = {k: v for k, v in term.items() if k not in ("iterations", "evaluations")}
        term["iterations"], term["evaluations"] = args.iterations, args.evaluations
    if args.target is not None:
        term["target"] = args.target
    if args.seed is not None:
        seed = args.seed
    seed, args.seed_drawn = resolve_seed(seed)
    try:
        return RunSpec(problem=problem, algorithm=algorithm_spec(algorithm), termination=term, seed=seed,
                       constraint_handling=handling, constraint_params=handling_params)
    except ValidationError as exc:
        raise ConfigError(format_validation_error("run", exc, RunSpec)) from None


def _run_run(args: argparse.Namespace) -> int:
    from metaswarm.base.plotting import plot_convergence
    from metaswarm.registry import get_registry

    registry = get_registry()
    spec = run_spec_from_args(args)
    spec.constraint_method(registry)  # an unknown method stops the run before any work
    problem = spec.problem.build(registry)
    optimizer = spec.algorithm.build(registry)
    termination = spec.termination.build()
    run_work(optimizer, problem, args.eval_workers, termination)  # sized before any work (metaswarm.tools.sizing)
    if args.out is not None:
        check_out_dir(args.out, ["result.json"], args.overwrite)

    bar, callback = run_progress(optimizer, problem, termination, "off" if args.quiet or args.verbose else "auto")
    reached: dict = {}

    def remember(state, ctx):  # the best so far, for the message after Ctrl-C
        reached.update(iteration=state.iteration, evaluations=state.evaluations, best_cost=state.best_cost)

    callbacks = [iteration_log() if args.verbose else callback, remember]
    resume = None
    if args.checkpoint is not None and args.checkpoint.is_dir():
        raise UsageError(f"--checkpoint {args.checkpoint}: is a directory; give a file name")
    if args.checkpoint is not None and args.checkpoint.exists():
        from metaswarm.core.checkpoint import Checkpoint

        resume = Checkpoint.load(args.checkpoint)
        if not args.quiet:
            print(f"resuming from {args.checkpoint} (iteration {resume.iteration}, {resume.evaluations} evaluations)",
                  file=sys.stderr)
    from contextlib import nullcontext

    from metaswarm.core.parallel import dask_client

    summarize = lambda: _interrupt_summary(args, spec.seed, reached)  # noqa: E731
    try:
        with on_interrupt(summarize), \
                dask_client(args.eval_dask, args.eval_workers) if args.eval_dask else nullcontext() as client:
            result = spec.execute(registry, callbacks, problem=problem, optimizer=optimizer,
                                  workers=client if client is not None else args.eval_workers,
                                  checkpoint=args.checkpoint, checkpoint_every=args.checkpoint_every, resume=resume)
    except BaseException:
        bar.close()
        raise
    end_run(bar, result)
    payload = result.to_dict()
    payload.update(success=result.success, message=result.message)
    metrics = registry.solution_metrics(problem, result.best_x)
    if metrics:
        payload["solution"] = metrics

    if args.out is not None:
        from metaswarm.base.io import write_text_atomic

        earlier = _files_of_earlier_run(args.out) if args.overwrite else []
        write_text_atomic(args.out / "result.json", json.dumps(payload, indent=2))  # kept if a figure fails
        written = [plot_convergence({result.algorithm: [result]}, args.out / "convergence.png",
                                    title=f"{result.algorithm} on {problem.name}")]
        written += registry.solution_report(problem, {result.algorithm: result.best_x}, args.out)
        files = [args.out / "result.json", *written]
        payload["files"] = [str(p) for p in files]
        payload["out_files"] = [Path(p).relative_to(args.out).as_posix() for p in files]
        write_text_atomic(args.out / "result.json", json.dumps(payload, indent=2))  # again, with what it wrote
        for stale in earlier:  # what the run this one overwrites wrote and this one did not
            if stale.relative_to(args.out).as_posix() not in payload["out_files"]:
                stale.unlink(missing_ok=True)

    if args.json:
        print(json.dumps(payload))
    else:
        params = ", ".join(f"{k}={v}" for k, v in spec.problem.params.items())
        print(f"{result.algorithm} on {problem.name}{f' ({params})' if params else ''}, "
              f"{seed_note(result.seed, args.seed_drawn)}")
        print(f"  best cost   {result.best_cost:.10g}")
        shown = ", ".join(f"{v:.6g}" for v in result.best_x[:8]) + (", …" if result.best_x.size > 8 else "")
        print(f"  best x      [{shown}]")
        print(f"  spent       {result.evaluations} evaluations, {result.iterations} iterations in {result.elapsed_s:.3f} s")
        print(f"  stopped by  {result.stop_reason}")
        if result.invalid_evaluations:
            print(f"  invalid     {result.invalid_evaluations} NaN/inf costs (treated as worst)")
        # numbers and flags on one wrapped block; texts (a plugin's explanations) stay in --json and --out
        scalars = [f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v}"
                   for k, v in (metrics or {}).items() if isinstance(v, (int, float, bool))]
        if scalars:
            text = textwrap.fill(", ".join(scalars), width=100, initial_indent="  solution    ", subsequent_indent=" " * 14)
            print(text)
        if args.out is not None:
            print(f"  wrote       {', '.join(payload['files'])}")
    return 0


def _files_of_earlier_run(out: Path) -> list[Path]:
    """The files an earlier ``run --out`` wrote there, as its ``result.json`` lists them
    (``out_files``, relative to ``out``): plain files inside ``out`` only, never through a link;
    none if there is no such list or it cannot be read."""
    from metaswarm.base.errors import MetaswarmError
    from metaswarm.base.io import read_mapping

    try:
        listed = read_mapping(out / "result.json").get("out_files", [])
    except MetaswarmError:  # none, unreadable, too large or not a table: nothing is removed
        return []
    if not isinstance(listed, list):
        return []
    root = out.resolve()
    files = []
    for name in listed:
        if not isinstance(name, str) or name == "result.json":
            continue
        rel = Path(name)
        if rel.is_absolute() or ".." in rel.parts:
            continue
        path = out / rel
        try:
            direct = path.resolve() == root.joinpath(*rel.parts)  # no link on the way
        except (OSError, ValueError):
            continue
        if direct and path.is_file():
            files.append(path)
    return files


def _interrupt_summary(args: argparse.Namespace, seed: int, reached: dict) -> InterruptSummary:
    """What a Ctrl-C during ``run`` leaves: the best so far, the checkpoint, the command that resumes."""
    import sys as _sys

    text = f"seed {seed}"
    if reached:
        text = (f"iteration {reached['iteration']}, {reached['evaluations']} evaluations, "
                f"best cost so far {reached['best_cost']:.10g} ({text})")
    argv = list(getattr(args, "argv", None) or _sys.argv[1:])
    if args.seed_drawn and "--seed" not in argv:
        argv += ["--seed", str(seed)]  # the drawn seed, so that the same run is continued
    if args.checkpoint is not None and args.checkpoint.is_file():
        from metaswarm.core.checkpoint import Checkpoint

        try:
            saved = Checkpoint.load(args.checkpoint)
            kept = [f"checkpoint {args.checkpoint} (iteration {saved.iteration}, {saved.evaluations} evaluations)"]
        except Exception:  # noqa: BLE001 - a checkpoint cut short by the interruption itself
            kept = [f"checkpoint {args.checkpoint} (unreadable: the run starts again without it)"]
        return InterruptSummary(text, kept, command_line(argv))
    return InterruptSummary(text, [], None, "nothing to resume from: add --checkpoint FILE to be able to continue a run")


run_command = Command("run", "run one algorithm on one problem", _configure_run, _run_run,
            "Run one algorithm on one problem. Examples:\n"
            "  metaswarm run --problem sphere --problem-set dim=10 --algorithm random_search --evaluations 2000 --seed 1 --json\n"
            "  metaswarm run --config examples/pp-pso.toml --out out/\n"
            "  metaswarm run --problem ucav-case1 --algorithm pppio --checkpoint case1.ckpt --eval-workers 2")
