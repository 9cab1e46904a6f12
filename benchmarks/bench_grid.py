"""The UCAV cost on a gridded terrain against the cost on Eq. (1), at the same population.

    python benchmarks/bench_grid.py            # 7 rounds
    python benchmarks/bench_grid.py --quick    # 3 rounds

Two problems, populations of 150 paths each:

- ``ucav-case1``: Eq. (1) (``SineTerrain``, its ``under_length``);
- ``ucav-spso-terrain``: the SPSO elevation model, 879 × 1045 nodes, bilinear (``GridTerrain``,
  exact ``L_under`` by cell crossings and roots).

For each, a *random* population (uniform in the bounds) and a *converged* one (1% normal offsets
around the best path of a short PSO run), as in ``bench_ucav.py``. Every round times one
``evaluate`` of each of the four populations, interleaved; the table shows medians (CPU time of
the process) as paths per second and the ratio grid / Eq. (1) of the time per call.
Runs on one core (BLAS threads pinned to 1).
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

import metaswarm as ms  # noqa: E402


def populations(problem, size: int, seed: int = 7):
    rng = np.random.default_rng(seed)
    lo, hi = problem.lower, problem.upper
    good = ms.minimize(problem, "pso", iterations=100, seed=seed, population_size=60).best_x
    random = lo + rng.random((size, problem.dimension)) * (hi - lo)
    converged = np.clip(good + rng.normal(0.0, 0.01, (size, problem.dimension)) * (hi - lo), lo, hi)
    return {"random": random, "converged": converged}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--size", type=int, default=150)
    args = ap.parse_args(argv)
    rounds = 3 if args.quick else 7
    registry = ms.get_registry()
    problems = {"Eq. 1": registry.make_problem("ucav-case1"), "grid": registry.make_problem("ucav-spso-terrain")}
    pops = {name: populations(p, args.size) for name, p in problems.items()}
    keys = [(name, kind) for name in problems for kind in ("random", "converged")]
    for name, kind in keys:                                   # warm caches outside the measurement
        problems[name].evaluate(pops[name][kind])
    times = {k: [] for k in keys}
    for r in range(rounds):
        order = keys[r % len(keys):] + keys[: r % len(keys)]
        for name, kind in order:
            p, X = problems[name], pops[name][kind]
            c0 = time.process_time()
            p.evaluate(X)
            times[(name, kind)].append(time.process_time() - c0)
    print(f"population {args.size}, {rounds} rounds, median CPU time per evaluate call")
    print(f"{'population':<11} {'Eq. 1 (ms)':>11} {'grid (ms)':>10} {'grid paths/s':>13} {'grid / Eq. 1':>13}")
    for kind in ("random", "converged"):
        t_eq = statistics.median(times[("Eq. 1", kind)])
        t_grid = statistics.median(times[("grid", kind)])
        print(f"{kind:<11} {1e3 * t_eq:>11.2f} {1e3 * t_grid:>10.2f} {args.size / t_grid:>13,.0f} {t_grid / t_eq:>13.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
