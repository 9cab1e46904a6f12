"""``metaswarm fly``: fly a UCAV problem's plan in a (possibly different) true world, replanning on the way.

    metaswarm fly --problem ucav-case1 --algorithm pppio --replan-every 10 --budget 5000
                  [--truth FILE] [--seed S] [--out DIR] [--open-loop] [--set K=V ...]

Prints the measured quantities; with ``--out`` writes the files of :mod:`.output`.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from metaswarm.registry.entries import Command
from metaswarm.base.errors import ConfigError

from ..cli import positive_step


def _configure(p: argparse.ArgumentParser) -> None:
    from metaswarm.tools.cliargs import nonnegative_int, positive_int

    p.add_argument("--problem", required=True, metavar="NAME",
                   help="a UCAV problem: ucav-case1, ucav-case2, ucav-case3, or ucav with --problem-set scenario=FILE")
    p.add_argument("--problem-set", action="append", metavar="K=V", help="problem parameter (repeatable)")
    p.add_argument("--algorithm", required=True, metavar="NAME", help="any registered algorithm (metaswarm list)")
    p.add_argument("--algorithm-set", action="append", metavar="K=V", help="hyperparameter, e.g. population_size=30")
    loop = p.add_mutually_exclusive_group()
    loop.add_argument("--replan-every", type=positive_step, metavar="T", help="time between periodic replans (default 10)")
    loop.add_argument("--open-loop", action="store_true", help="plan once at take-off and fly it to the end")
    p.add_argument("--budget", type=positive_int, metavar="N", help="function evaluations per plan (default 5000)")
    p.add_argument("--budget-ms", type=positive_step, metavar="MS", help="milliseconds per plan (machine-dependent)")
    p.add_argument("--truth", metavar="FILE",
                   help="how the zones really move (TOML/JSON) or a bundled truth name; default: the scenario's [truth]")
    p.add_argument("--set", action="append", metavar="K=V", dest="flight_set",
                   help="another flight parameter, e.g. initial_budget=30000 or check_every=0.5 (docs/flight.md)")
    p.add_argument("--seed", type=nonnegative_int, default=0, metavar="S", help="seed of the flight (default 0)")
    p.add_argument("--out", type=Path, metavar="DIR", help="write flight.json, trajectory.csv, plan-history.png, flight.gif")
    p.add_argument("--frames", type=positive_int, default=60, metavar="N", help="frames of flight.gif/mp4 (default 60)")
    p.add_argument("--no-video", action="store_true", help="skip flight.mp4 even if an MP4 encoder is installed")
    p.add_argument("--json", action="store_true", help="print the measured quantities as one JSON object")


def _run(args: argparse.Namespace) -> int:
    from pydantic import ValidationError

    from metaswarm.tools.cliargs import assignments
    from metaswarm.tools.config import algorithm_spec
    from metaswarm.base.errors import format_validation_error
    from metaswarm.registry import get_registry

    from ..problem import UcavProblem
    from .measure import METRIC_KEYS, flight_metrics
    from .output import write_flight
    from .params import FlightParams
    from .run_kind import resolve_truth
    from .simulate import fly

    registry = get_registry()
    problem = registry.make_problem(args.problem, **assignments(args.problem_set))
    if not isinstance(problem, UcavProblem):
        raise ConfigError(f"fly: problem '{args.problem}' is not a UCAV problem (use ucav-case1, ucav-case2, ucav-case3 or ucav)")
    algorithm = algorithm_spec({"name": args.algorithm, "params": assignments(args.algorithm_set)})
    values = assignments(args.flight_set)
    for key, value in (("replan_every", args.replan_every), ("budget", args.budget), ("budget_ms", args.budget_ms)):
        if value is not None:
            values[key] = value
    if args.open_loop:
        values["replan_every"] = None
    try:
        params = FlightParams(**values)
    except ValidationError as exc:
        raise ConfigError(format_validation_error("fly", exc)) from None
    if args.out is not None:
        from metaswarm.tools.cliargs import check_out_dir

        check_out_dir(args.out, ("flight.json",), overwrite=True)
    truth = resolve_truth(args.truth, problem.scenario)
    flight = fly(problem.scenario, truth, algorithm, params, args.seed, registry)
    metrics = flight_metrics(flight)
    if args.json:
        print(json.dumps(metrics))
    else:
        print(f"{problem.name}, truth {flight.truth.name}: {algorithm.label}, "
              f"{'closed loop' if params.closed_loop else 'open loop'}, seed {args.seed}")
        for k, p in enumerate(flight.attempts):
            print(f"  plan {k + 1:>2} at t = {p.time:6.1f} ({p.reason}): predicted cost {p.predicted_cost:.4f}, "
                  f"{p.evaluations} FEs, {p.wall_ms:.0f} ms; {p.decision}")
        for key in METRIC_KEYS:
            v = metrics[key]
            print(f"  {key:<17}{v:>14.6g}" if isinstance(v, float) else f"  {key:<17}{v!s:>14}")
    if args.out is not None:
        for path in write_flight(flight, args.out, frames=args.frames, video=not args.no_video):
            print(f"wrote {path}", file=sys.stderr if args.json else sys.stdout)
    return 0


FLY = Command(
    "fly", "fly a UCAV plan in a changing world, replanning on the way", _configure, _run,
    "Fly the smoothed plan of a UCAV problem while the danger zones move as a 'truth' says, and replan\n"
    "from the current position and heading every T time units (and when a zone pops up or a conflict\n"
    "shows). Examples:\n"
    "  metaswarm fly --problem ucav-case1 --algorithm pppio --replan-every 10 --budget 5000 --truth case1-turn-popup\n"
    "  metaswarm fly --problem ucav-case2 --algorithm de --open-loop --truth my-truth.toml --out flight/\n"
    "See docs/flight.md.",
)
