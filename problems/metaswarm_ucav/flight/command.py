"""``metaswarm fly``: fly a UCAV problem's plan in a (possibly different) true world, replanning on the way.

    metaswarm fly --problem ucav-case1 --algorithm pppio --replan-every 10 --budget 5000
                  [--truth FILE] [--seed S] [--out DIR [--overwrite]] [--open-loop] [--uavs N]
                  [--encoding cartesian|spherical] [--set K=V ...] [--flight-set K=V ...]

``--set`` (or ``--algorithm-set``) sets an algorithm hyperparameter, ``--flight-set`` a flight
parameter (:class:`~.params.FlightParams`). Without ``--seed`` a seed is drawn and printed.
Prints the measured quantities; with ``--out`` writes the files of :mod:`.output` (refusing to
replace an earlier flight's without ``--overwrite``). ``--uavs N`` flies a team (:mod:`.team`).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from metaswarm.registry.entries import Command
from metaswarm.base.errors import ConfigError

from ..cli import positive_step


def _configure(p: argparse.ArgumentParser) -> None:
    from metaswarm.tools.cliargs import nonnegative_int, positive_int

    p.add_argument("--problem", required=True, metavar="NAME",
                   help="a UCAV problem: ucav-case1, ucav-case2, ucav-case3, or ucav with --problem-set scenario=FILE")
    p.add_argument("--problem-set", action="append", metavar="K=V", help="problem parameter (repeatable)")
    p.add_argument("--algorithm", required=True, metavar="NAME", help="any registered algorithm (metaswarm list)")
    p.add_argument("--set", "--algorithm-set", action="append", metavar="K=V", dest="algorithm_set",
                   help="algorithm hyperparameter, e.g. population_size=30 (repeatable)")
    loop = p.add_mutually_exclusive_group()
    loop.add_argument("--replan-every", type=positive_step, metavar="T", help="time between periodic replans (default 10)")
    loop.add_argument("--open-loop", action="store_true", help="plan once at take-off and fly it to the end")
    p.add_argument("--budget", type=positive_int, metavar="N", help="function evaluations per plan (default 5000)")
    p.add_argument("--budget-ms", type=positive_step, metavar="MS", help="milliseconds per plan (machine-dependent)")
    p.add_argument("--truth", metavar="FILE",
                   help="how the zones really move (TOML/JSON) or a bundled truth name; default: the scenario's [truth]")
    p.add_argument("--constraint-handling", metavar="NAME",
                   help="constraint method of every plan's search: feasibility, epsilon, stochastic_ranking or penalty "
                        "(default: the paper's penalty, per constraint); replans are adopted by --flight-set adopt_method")
    p.add_argument("--encoding", choices=("cartesian", "spherical"), metavar="NAME",
                   help="decision vector of every plan: cartesian (offsets and altitudes on the planes of Section 2.3, "
                        "default) or spherical ((magnitude, elevation, azimuth) per segment, the SPSO benchmark's)")
    p.add_argument("--flight-set", action="append", metavar="K=V", dest="flight_set",
                   help="another flight parameter, e.g. initial_budget=30000 or check_every=0.5 (docs/flight.md)")
    p.add_argument("--uavs", type=positive_int, metavar="N", help="fly N UCAVs in the same world, deconflicted by priority")
    p.add_argument("--separation", type=positive_step, metavar="D", help="minimum distance between two UCAVs (default 2)")
    p.add_argument("--seed", type=nonnegative_int, metavar="S", help="seed of the flight (default: drawn, and printed)")
    p.add_argument("--out", type=Path, metavar="DIR", help="write flight.json, trajectory.csv, plan-history.png, flight.gif")
    p.add_argument("--overwrite", action="store_true", help="replace the files of an earlier flight in --out")
    p.add_argument("--frames", type=positive_int, default=60, metavar="N", help="frames of flight.gif/mp4 (default 60)")
    p.add_argument("--no-video", action="store_true", help="skip flight.mp4 even if an MP4 encoder is installed")
    p.add_argument("--json", action="store_true", help="print the measured quantities as one JSON object")


def size_flight(problem, optimizer, params, frames: int) -> None:
    """The work of a flight sized from its options before it starts (:mod:`metaswarm.tools.sizing`):
    every time step (``--replan-every``, ``check_every``, ``measure_step``, ``separation_step``)
    against the longest flight :func:`.simulate.fly` allows (:func:`.simulate.max_flight_time`); the
    frames and the UCAVs as counts; and each plan's convergence history under its budget."""
    from metaswarm.base.limits import population_size_of
    from metaswarm.tools.sizing import count_work, history_work, interval_work

    from .simulate import max_flight_time

    horizon = max_flight_time(problem.scenario)
    steps = [("--replan-every", params.replan_every), ("--flight-set check_every", params.check_every),
             ("--flight-set measure_step", params.measure_step),
             ("--flight-set separation_step", params.separation_step)]
    for option, step in steps:
        if step is not None:
            interval_work(step, option, span=horizon, what="the flight")
    count_work(frames, "--frames", "the flight's animation")
    count_work(params.uavs, "--uavs", "the flight")
    population = population_size_of(optimizer)
    for option, budget in (("--budget", params.budget), ("--flight-set initial_budget", params.initial_budget)):
        if budget is not None:
            history_work(None, budget, population, options=("", option), what="a plan")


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
    for key, value in (("replan_every", args.replan_every), ("budget", args.budget), ("budget_ms", args.budget_ms),
                       ("uavs", args.uavs), ("separation", args.separation),
                       ("constraint_handling", args.constraint_handling), ("encoding", args.encoding)):
        if value is not None:
            values[key] = value
    if args.open_loop:
        values["replan_every"] = None
    try:
        params = FlightParams(**values)
    except ValidationError as exc:
        raise ConfigError(format_validation_error("fly", exc)) from None
    size_flight(problem, algorithm.build(registry), params, args.frames)
    if args.out is not None:
        from metaswarm.tools.cliargs import check_out_dir

        check_out_dir(args.out, ("flight.json",), overwrite=args.overwrite)
    seed = args.seed if args.seed is not None else int(np.random.SeedSequence().generate_state(1)[0] >> 1)
    truth = resolve_truth(args.truth, problem.scenario)
    if params.uavs > 1:
        return _run_team(args, problem, truth, algorithm, params, seed, registry)
    flight = fly(problem.scenario, truth, algorithm, params, seed, registry)
    metrics = flight_metrics(flight)
    if args.json:
        print(json.dumps({**metrics, "seed": seed}))
    else:
        print(_headline(args, problem, flight.truth.name, algorithm, params, seed))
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


def _headline(args, problem, truth_name: str, algorithm, params, seed: int) -> str:
    """``ucav-case1, truth T: de, 3 UCAVs, closed loop, seed 5`` (the team size only for a team; the
    encoding and the zone margin only when they are not the defaults)."""
    team = f"{params.uavs} UCAVs, " if params.uavs > 1 else ""
    options = ("" if params.encoding == "cartesian" else f", {params.encoding} vector") + \
        ("" if params.zone_margin == 0 else f", zone margin {params.zone_margin:g}")
    return (f"{problem.name}, truth {truth_name}: {algorithm.label}, {team}"
            f"{'closed loop' if params.closed_loop else 'open loop'}{options}, seed {seed}"
            + ("" if args.seed is not None else " (drawn)"))


def _run_team(args, problem, truth, algorithm, params, seed, registry) -> int:
    from .output import write_team
    from .team import fly_team, team_metrics

    team = fly_team(problem.scenario, truth, algorithm, params, seed, registry)
    metrics = team_metrics(team)
    if args.json:
        print(json.dumps({**metrics, "seed": seed}))
    else:
        print(_headline(args, problem, team.flights[0].truth.name, algorithm, params, seed))
        for k, m in enumerate(metrics["uavs"]):
            print(f"  UCAV {k + 1}: time_inside {m['time_inside']:.4g}, under_length {m['under_length']:.4g}, "
                  f"flight_time {m['flight_time']:.4g}, plans {m['plans']}, rejected {m['rejected']}, "
                  f"feasible {m['feasible']}")
        for pair in metrics["pairs"]:
            i, j = pair["uavs"]
            print(f"  UCAVs {i} and {j}: closest {pair['min_separation']:.4g} at t = {pair['at_time']:.4g}")
        print(f"  min_separation {metrics['min_separation']:.4g} (required {params.separation:g}): "
              f"{'kept' if metrics['separation_kept'] else 'NOT kept'}")
    if args.out is not None:
        for path in write_team(team, args.out, frames=args.frames, video=not args.no_video, metrics=metrics):
            print(f"wrote {path}", file=sys.stderr if args.json else sys.stdout)
    return 0


FLY = Command(
    "fly", "fly a UCAV plan in a changing world, replanning on the way", _configure, _run,
    "Fly the smoothed plan of a UCAV problem while the danger zones move as a 'truth' says, and replan\n"
    "from the current position and heading every T time units (and when a zone pops up or a conflict\n"
    "shows). Examples:\n"
    "  metaswarm fly --problem ucav-case1 --algorithm pppio --replan-every 10 --budget 5000 --truth case1-turn-popup\n"
    "  metaswarm fly --problem ucav-case2 --algorithm de --open-loop --truth my-truth.toml --out flight/\n"
    "  metaswarm fly --problem ucav-case1 --algorithm de --uavs 3 --separation 2 --truth case1-turn-popup\n"
    "See docs/flight.md.",
)
