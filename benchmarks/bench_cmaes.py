"""CMA-ES against pycma: per-generation overhead side by side, and runtimes on bbob.

    python benchmarks/bench_cmaes.py overhead [--rounds 7] [--dim 10] [--generations 1000]
    python benchmarks/bench_cmaes.py runtimes [--dim 2,5,10] [--instances 5] [--budget-multiplier 1e4] [--functions 1-24]
                                              [--pycma-bounds transform|penalty] [--unbounded] [--set NAME=VALUE]
    python benchmarks/bench_cmaes.py first-runs [--function 15] [--dim 2] [--runs 200] [--population-size 6]
                                                [--set NAME=VALUE]

``overhead``: both run ``--generations`` generations of their default ``λ`` on a vectorised
sphere (so the function costs next to nothing), with restarts off; interleaved rounds (pycma
first in even rounds), median µs per generation of each and the median of the per-round ratios
metaswarm / pycma. pycma is driven by ``ask``/``tell`` with the generation as one batch.

``runtimes``: per bbob function and dimension, the expected running time (ERT: all FEs spent
over the runs that reached ``f_opt + 1e-8``) and the number of solved runs, ``--instances``
instances, one run each, stopped at the target or the budget ``budget-multiplier × d``; both
IPOP-restarted from the same start distribution, pycma in the same box
(``metaswarm_cmaes.reference.pycma_runtime``; ``--unbounded`` adds pycma without bounds). The
Markdown tables of ``docs/cmaes.md``, with the ERT ratio metaswarm / pycma in the box and the
two-sided rank-sum p-value over the runtimes (unsolved runs rank last), and the CPU seconds
each dimension took.

``first-runs``: the first local run only (one ``λ``, no restart), ``--runs`` times on the bbob
function (instances 1–15 in turn), for both in the same box: how many reach ``f_opt + 1e-8``,
the median and mean length in generations, and the criteria that ended the others (pycma's
``es.stop()``, several where several hold). It tells the restart timing (how long a local run
lasts) from the success of one run.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
import warnings

import numpy as np

from metaswarm import FunctionProblem, MaxIterations, get_registry, termination


def sphere(X):
    return np.einsum("ij,ij->i", X, X)


def overhead(args) -> None:
    import cma

    d, gens = args.dim, args.generations
    problem = FunctionProblem(sphere, lower=[-5.0] * d, upper=[5.0] * d)
    opt = get_registry().make_algorithm("cmaes", restarts="none")
    ours, ref, ratios = [], [], []

    def run_ours(seed):
        t0 = time.perf_counter()
        opt.run(problem, MaxIterations(gens), seed=seed)
        return (time.perf_counter() - t0) / gens * 1e6

    def run_ref(seed):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            es = cma.CMAEvolutionStrategy(np.full(d, 1.0), 2.0, {"verbose": -9, "seed": seed + 1,
                                                                  "tolfun": 0, "tolx": 0, "tolfunhist": 0,
                                                                  "tolflatfitness": 10**9, "tolstagnation": 10**9})
            t0 = time.perf_counter()
            for _ in range(gens):
                X = es.ask()
                es.tell(X, sphere(np.asarray(X)).tolist())
            return (time.perf_counter() - t0) / gens * 1e6

    for r in range(args.rounds):
        if r % 2 == 0:
            b, a = run_ref(r), run_ours(r)
        else:
            a, b = run_ours(r), run_ref(r)
        ours.append(a)
        ref.append(b)
        ratios.append(a / b)
    lam = 4 + int(3 * math.log(d))
    print(f"CMA-ES per generation, d = {d}, lambda = {lam}, {gens} generations, {args.rounds} rounds (median):")
    print(f"  metaswarm cmaes  {statistics.median(ours):8.1f} us")
    print(f"  pycma {cma.__version__:<9}  {statistics.median(ref):8.1f} us")
    print(f"  ratio metaswarm / pycma: {statistics.median(ratios):.2f}")


def ert(runtimes: list[float], evaluations: list[int]) -> float:
    """Expected running time: all FEs spent, solved runs or not, over the number solved (inf if none)."""
    solved = sum(math.isfinite(v) for v in runtimes)
    return sum(evaluations) / solved if solved else math.inf


def runtimes(args) -> None:
    from metaswarm.experiments.stats import rank_sum
    from metaswarm_cmaes.reference import pycma_runtime
    from metaswarm_coco.bbob import FUNCTION_NAMES
    from metaswarm_coco.suite import parse_indices

    registry = get_registry()
    fmt = lambda m: f"{m:.0f}" if math.isfinite(m) else "–"  # noqa: E731
    columns = ["metaswarm cmaes", f"pycma, bounds ({args.pycma_bounds})"] + (["pycma unbounded"] if args.unbounded else [])
    for d in [int(v) for v in str(args.dim).split(",")]:
        budget = int(args.budget_multiplier * d)
        t0 = time.process_time()
        print(f"\nd = {d}: {args.instances} instances, budget {budget} FEs; ERT to f_opt + 1e-8 (solved runs)\n")
        print("| f | function | " + " | ".join(columns) + " | ERT ratio | rank-sum p |")
        print("|---|---|" + "---|" * len(columns) + "---|---|")
        for f in parse_indices(args.functions, "--functions", high=24):
            runs = {c: ([], []) for c in columns}  # runtimes (inf: unsolved), FEs spent
            for i in range(1, args.instances + 1):
                p = registry.make_problem("bbob", function=f, instance=i, dim=d)
                target = p.optimum_cost + 1e-8
                seed = 1000 * d + i
                r = registry.make_algorithm("cmaes", **args.set).run(p, termination(evaluations=budget, target=target),
                                                                     seed=seed)
                ok = r.best_cost <= target
                runs[columns[0]][0].append(r.evaluations if ok else math.inf)
                runs[columns[0]][1].append(r.evaluations)
                for c, bounds in zip(columns[1:], (args.pycma_bounds, None)):
                    fe, ok = pycma_runtime(p, target, budget, seed=seed, bounds=bounds)
                    runs[c][0].append(fe if ok else math.inf)
                    runs[c][1].append(fe)
            erts = [ert(*runs[c]) for c in columns]
            ratio = erts[0] / erts[1] if math.isfinite(erts[0]) and math.isfinite(erts[1]) else math.nan
            ours, ref = runs[columns[0]][0], runs[columns[1]][0]
            p_value = rank_sum([v if math.isfinite(v) else 1e18 for v in ours], [v if math.isfinite(v) else 1e18 for v in ref])
            cells = [f"{fmt(e)} ({sum(math.isfinite(v) for v in runs[c][0])}/{args.instances})" for c, e in zip(columns, erts)]
            print(f"| {f} | {FUNCTION_NAMES[f]} | " + " | ".join(cells)
                  + f" | {f'{ratio:.2f}' if math.isfinite(ratio) else '–'} | {p_value:.2f} |", flush=True)
        print(f"\n(d = {d}: {time.process_time() - t0:.0f} CPU-s)", flush=True)


def first_runs(args) -> None:
    import collections

    import cma

    registry = get_registry()
    d, lam = args.dim, args.population_size
    outcomes = {"metaswarm cmaes": [], f"pycma {cma.__version__}": []}
    for k in range(args.runs):
        p = registry.make_problem("bbob", function=args.function, instance=1 + k % 15, dim=d)
        target = p.optimum_cost + 1e-8
        opt = registry.make_algorithm("cmaes", **{**args.set, "population_size": lam})
        opt.start(p, MaxIterations(10**6), seed=50_000 + k)
        best, generations = math.inf, 0
        while best > target and opt.state.cma_restarts == 0:
            costs = p.evaluate(opt.ask())
            best, generations = min(best, float(costs.min())), generations + 1
            opt.tell(costs)
        outcomes["metaswarm cmaes"].append((generations, best <= target, "target" if best <= target else opt.state.cma_stop))
        rng = np.random.default_rng(70_000 + k)
        lower, upper = np.asarray(p.lower), np.asarray(p.upper)
        x0 = lower + 0.1 * (upper - lower) + rng.random(d) * 0.8 * (upper - lower)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            es = cma.CMAEvolutionStrategy(x0, float(0.2 * (upper - lower).mean()),
                                          {"popsize": lam, "verbose": -9, "seed": k + 1, "ftarget": target,
                                           "bounds": [lower.tolist(), upper.tolist()]})
            best = math.inf
            while not es.stop():
                X = es.ask()
                costs = p.evaluate(np.asarray(X))
                best = min(best, float(costs.min()))
                if best <= target:
                    break
                es.tell(X, costs.tolist())
        solved = best <= target
        outcomes[f"pycma {cma.__version__}"].append((es.countiter + solved, solved,
                                                     "target" if solved else ",".join(es.stop())))
    print(f"first local runs on bbob f{args.function}, d = {d}, lambda = {lam}, {args.runs} runs:")
    for name, runs in outcomes.items():
        lengths = [g for g, _, _ in runs]
        ends = ", ".join(f"{why} {n}" for why, n in collections.Counter(w for _, _, w in runs).most_common())
        print(f"  {name:<16} solved {sum(ok for _, ok, _ in runs)}/{args.runs}, generations median "
              f"{statistics.median(lengths):.0f} mean {statistics.mean(lengths):.1f}; ended by {ends}")


def _setting(text: str) -> tuple[str, object]:
    name, sep, value = text.partition("=")
    if not sep:
        raise argparse.ArgumentTypeError(f"{text!r}: give NAME=VALUE")
    for kind in (int, float):
        try:
            return name, kind(value)
        except ValueError:
            pass
    return name, value


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="what", required=True)
    o = sub.add_parser("overhead")
    o.add_argument("--rounds", type=int, default=7)
    o.add_argument("--dim", type=int, default=10)
    o.add_argument("--generations", type=int, default=1000)
    r = sub.add_parser("runtimes")
    r.add_argument("--dim", default="10", help="one dimension or several, comma-separated (2,5,10)")
    r.add_argument("--instances", type=int, default=5)
    r.add_argument("--budget-multiplier", type=float, default=1e4)
    r.add_argument("--functions", default="1-24")
    r.add_argument("--pycma-bounds", choices=("transform", "penalty"), default="transform",
                   help="pycma's boundary handler in the box (BoundTransform or BoundPenalty)")
    r.add_argument("--unbounded", action="store_true", help="also pycma without bounds")
    r.add_argument("--set", type=_setting, action="append", default=[], metavar="NAME=VALUE",
                   help="a parameter of cmaes (e.g. boundary=penalty)")
    f = sub.add_parser("first-runs")
    f.add_argument("--function", type=int, default=15, choices=range(1, 25), metavar="1..24")
    f.add_argument("--dim", type=int, default=2)
    f.add_argument("--runs", type=int, default=200)
    f.add_argument("--population-size", type=int, default=6)
    f.add_argument("--set", type=_setting, action="append", default=[], metavar="NAME=VALUE",
                   help="a parameter of cmaes (e.g. max_std=1e6)")
    args = ap.parse_args(argv)
    if args.what in ("runtimes", "first-runs"):
        args.set = dict(args.set)
    {"overhead": overhead, "runtimes": runtimes, "first-runs": first_runs}[args.what](args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
