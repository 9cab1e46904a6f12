"""CMA-ES against pycma: per-generation overhead side by side, and runtimes on bbob.

    python benchmarks/bench_cmaes.py overhead [--rounds 7] [--dim 10] [--generations 1000]
    python benchmarks/bench_cmaes.py runtimes [--dim 10] [--instances 5] [--budget-multiplier 1e4] [--functions 1-24]

``overhead``: both run ``--generations`` generations of their default ``λ`` on a vectorised
sphere (so the function costs next to nothing), with restarts off; interleaved rounds (pycma
first in even rounds), median µs per generation of each and the median of the per-round ratios
metaswarm / pycma. pycma is driven by ``ask``/``tell`` with the generation as one batch.

``runtimes``: median FEs to reach ``f_opt + 1e-8`` per bbob function, both IPOP-restarted
from the same start distribution (``metaswarm_cmaes.reference.pycma_runtime``), ``--instances``
instances each, one run per instance; the Markdown table of ``docs/cmaes.md`` with the
two-sided rank-sum p-value per function (unsuccessful runs rank last).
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


def runtimes(args) -> None:
    from metaswarm.experiments.stats import rank_sum
    from metaswarm_cmaes.reference import pycma_runtime
    from metaswarm_coco.bbob import FUNCTION_NAMES
    from metaswarm_coco.suite import parse_indices

    registry = get_registry()
    d = args.dim
    budget = int(args.budget_multiplier * d)
    print("| f | function | metaswarm cmaes: median FEs (solved) | pycma: median FEs (solved) | ratio | rank-sum p |")
    print("|---|---|---|---|---|---|")
    for f in parse_indices(args.functions, "--functions", high=24):
        ours, ref = [], []
        for i in range(1, args.instances + 1):
            p = registry.make_problem("bbob", function=f, instance=i, dim=d)
            target = p.optimum_cost + 1e-8
            r = registry.make_algorithm("cmaes").run(p, termination(evaluations=budget, target=target), seed=1000 + i)
            ours.append(r.evaluations if r.best_cost <= target else math.inf)
            fe, ok = pycma_runtime(p, target, budget, seed=1000 + i)
            ref.append(fe if ok else math.inf)
        mo, mr = float(np.median(ours)), float(np.median(ref))
        ratio = mo / mr if math.isfinite(mo) and math.isfinite(mr) else math.nan
        p_value = rank_sum([v if math.isfinite(v) else 1e18 for v in ours], [v if math.isfinite(v) else 1e18 for v in ref])
        solved = lambda v: sum(math.isfinite(x) for x in v)  # noqa: E731
        fmt = lambda m: f"{m:.0f}" if math.isfinite(m) else "–"  # noqa: E731
        print(f"| {f} | {FUNCTION_NAMES[f]} | {fmt(mo)} ({solved(ours)}/{len(ours)}) | {fmt(mr)} ({solved(ref)}/{len(ref)}) "
              f"| {ratio:.2f} | {p_value:.2f} |" if math.isfinite(ratio) else
              f"| {f} | {FUNCTION_NAMES[f]} | {fmt(mo)} ({solved(ours)}/{len(ours)}) | {fmt(mr)} ({solved(ref)}/{len(ref)}) "
              f"| – | {p_value:.2f} |", flush=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="what", required=True)
    o = sub.add_parser("overhead")
    o.add_argument("--rounds", type=int, default=7)
    o.add_argument("--dim", type=int, default=10)
    o.add_argument("--generations", type=int, default=1000)
    r = sub.add_parser("runtimes")
    r.add_argument("--dim", type=int, default=10)
    r.add_argument("--instances", type=int, default=5)
    r.add_argument("--budget-multiplier", type=float, default=1e4)
    r.add_argument("--functions", default="1-24")
    args = ap.parse_args(argv)
    (overhead if args.what == "overhead" else runtimes)(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
