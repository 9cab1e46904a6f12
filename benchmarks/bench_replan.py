"""Replanning latency: time per replan at the default budget (5,000 FEs) and how it scales with the budget.

    python benchmarks/bench_replan.py                     # PPPIO, PSO, DE; 5 rounds
    python benchmarks/bench_replan.py --quick             # DE only, 3 rounds, fewer budgets
    python benchmarks/bench_replan.py --algorithms pppio --budgets 2500 5000 10000
    python benchmarks/bench_replan.py --algorithms de --budgets 5000 --certify both   # the arcs' check, side by side

The replans are real ones: a closed-loop flight of ``ucav-case1`` in the bundled truth
``case1-turn-popup`` (DE, Np = 30, seed 0) is flown once, and the problem of each of its
replans is rebuilt (:func:`metaswarm_ucav.flight.simulate.plan_problem`: the zones as the planner
saw them, from the position and heading where it replanned). Each round then solves every one of
these problems once per algorithm and budget, in rotating order (so load on a shared machine
falls on every budget alike), warm-started from the plan the flight had before (as in a flight).

Per algorithm and budget: the median and 95th percentile over all replans and rounds of the
CPU time of one replan (process time; the wall time, shown too, includes what other load on the
machine takes), the time per 1,000 FEs, and the ratio to the default budget. Runs on one core
(BLAS threads pinned to 1). ``--certify both`` solves every replan also without the check of the
fillet arcs in the planner's cost (``certify_flown = false``) in the same rounds, and prints the
ratio of the CPU medians (with / without).
"""

from __future__ import annotations

import argparse
import os
import time

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

from metaswarm.tools.config import TerminationSpec, algorithm_spec  # noqa: E402
from metaswarm.registry import get_registry  # noqa: E402
from metaswarm_ucav import bundled_scenario  # noqa: E402
from metaswarm_ucav.flight import FlightParams, fly  # noqa: E402
from metaswarm_ucav.flight.replan import warm_started  # noqa: E402
from metaswarm_ucav.flight.run_kind import bundled_truth  # noqa: E402
from metaswarm_ucav.flight.simulate import plan_problem, plan_seed  # noqa: E402

DEFAULT_BUDGET = FlightParams().budget


def replan_cases(params: FlightParams, certify_flown: bool = True):
    """The problems (and warm-start rows) of the replans of one closed-loop flight."""
    sc = bundled_scenario("case1")
    flight = fly(sc, bundled_truth("case1-turn-popup"), algorithm_spec({"name": "de", "population_size": 30}),
                 params, seed=0)
    cases = []
    for prev, plan in zip(flight.plans, flight.plans[1:]):
        problem = plan_problem(sc, plan.zones, plan.start, plan.heading, plan.flown,
                               params.model_copy(update={"certify_flown": certify_flown}))
        d = sc.ucav.speed * (plan.time - prev.time)
        ahead = np.concatenate([plan.start[None], prev.smoothed.points[prev.smoothed.distance > d]])
        cases.append((problem, problem.encode_route(ahead)))
    return cases


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--algorithms", nargs="+", default=["pppio", "pso", "de"])
    ap.add_argument("--budgets", nargs="+", type=int, default=[1000, 2500, 5000, 10000, 20000])
    ap.add_argument("--population", type=int, default=30)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--certify", choices=("on", "off", "both"), default="on",
                    help="the planner's check of the fillet arcs (certify_flown); both: side by side")
    args = ap.parse_args()
    if args.quick:
        args.rounds, args.algorithms, args.budgets = 3, ["de"], [1000, 5000, 20000]
    if DEFAULT_BUDGET not in args.budgets:
        args.budgets = sorted(args.budgets + [DEFAULT_BUDGET])
    params = FlightParams(budget=2000, initial_budget=10000)
    flags = {"on": [True], "off": [False], "both": [True, False]}[args.certify]
    case_sets = {flag: replan_cases(params, flag) for flag in flags}
    cases = case_sets[flags[0]]
    registry = get_registry()
    warm = FlightParams()
    print(f"{len(cases)} replans of a closed-loop flight of ucav-case1 (truth case1-turn-popup), "
          f"Np = {args.population}, {args.rounds} rounds\n")
    configs = [(a, b, f) for a in args.algorithms for b in args.budgets for f in flags]
    cpu = {c: [] for c in configs}
    wall = {c: [] for c in configs}
    for r in range(args.rounds):
        order = configs[r % len(configs):] + configs[: r % len(configs)]
        for alg, budget, flag in order:
            spec = algorithm_spec({"name": alg, "population_size": args.population})
            term = TerminationSpec(evaluations=budget).build()
            for k, (problem, row) in enumerate(case_sets[flag]):
                opt = warm_started(spec.build(registry), row, share=warm.warm_share, jitter=warm.warm_jitter)
                c0, w0 = time.process_time(), time.perf_counter()
                opt.run(problem, term, plan_seed(r, k))
                cpu[(alg, budget, flag)].append(1000 * (time.process_time() - c0))
                wall[(alg, budget, flag)].append(1000 * (time.perf_counter() - w0))
    head = f"{'algorithm':<9} {'arcs':>4} {'budget':>7} {'CPU median':>11} {'CPU p95':>9} {'wall median':>12} {'wall p95':>9} " \
           f"{'ms/1000 FE':>11} {'vs default':>10}"
    print(head)
    print("-" * len(head))
    for alg in args.algorithms:
        for flag in flags:
            base = float(np.median(cpu[(alg, DEFAULT_BUDGET, flag)]))
            for budget in args.budgets:
                c, w = np.asarray(cpu[(alg, budget, flag)]), np.asarray(wall[(alg, budget, flag)])
                med = float(np.median(c))
                print(f"{alg:<9} {'on' if flag else 'off':>4} {budget:>7,} {med:>9.1f}ms {np.percentile(c, 95):>7.1f}ms {np.median(w):>10.1f}ms "
                      f"{np.percentile(w, 95):>7.1f}ms {1000 * med / budget:>11.2f} {med / base:>9.2f}×")
        if len(flags) == 2:
            for budget in args.budgets:
                on, off = (float(np.median(cpu[(alg, budget, f)])) for f in (True, False))
                print(f"{alg:<9} {budget:>7,}: CPU with the arcs' check / without = {on / off:.2f}")
        print()


if __name__ == "__main__":
    main()
