"""The default algorithm of ``minimize`` under constraints: JADE against IPOP-CMA-ES, both run
the way ``minimize`` runs its default (convergence test, default budget, SLSQP polish).

    python benchmarks/bench_minimize_constrained.py [--seeds 8]

Prints, per problem and algorithm, the median and largest distance of the result to the known
constrained optimum, the median evaluations (``nfev``) and how many runs ended in convergence
(``success``). The problems: the scipy example ``min x² + y²`` s.t. ``x + y ≥ 1``; g06 of the
CEC 2006 set (two nonlinear constraints, both active at the optimum); a 10-D sphere with the
half-space ``Σx ≥ 10``.
"""

from __future__ import annotations

import argparse
import importlib
import time

import numpy as np

import metaswarm as ms

PROBLEMS = {
    "scipy disk": (lambda x: x[0] ** 2 + x[1] ** 2,
                   [{"type": "ineq", "fun": lambda x: x[0] + x[1] - 1}], [(-5, 5)] * 2, np.array([0.5, 0.5])),
    "g06": (lambda x: (x[0] - 10) ** 3 + (x[1] - 20) ** 3,
            [{"type": "ineq", "fun": lambda x: (x[0] - 5) ** 2 + (x[1] - 5) ** 2 - 100},
             {"type": "ineq", "fun": lambda x: 82.81 - (x[0] - 6) ** 2 - (x[1] - 5) ** 2}],
            [(13, 100), (0, 100)], np.array([14.09500000000000064, 0.8429607892154795668])),
    "sphere-10 half-space": (lambda x: float(np.sum(x ** 2)), [{"type": "ineq", "fun": lambda x: np.sum(x) - 10}],
                             [(-5, 5)] * 10, np.ones(10)),
}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=8, help="runs per problem and algorithm (default 8)")
    args = parser.parse_args(argv)
    module = importlib.import_module("metaswarm.minimize")
    chosen = module.default_algorithm
    print(f"{'problem':22s} {'algorithm':9s} {'median error':>12s} {'max error':>10s} {'median nfev':>11s} "
          f"{'converged':>9s} {'seconds':>7s}")
    try:
        for algorithm in ("jade", "cmaes"):
            module.default_algorithm = lambda d, constrained=False, a=algorithm: a
            for name, (f, constraints, bounds, x_star) in PROBLEMS.items():
                t0, errors, nfev, converged = time.perf_counter(), [], [], 0
                for seed in range(args.seeds):
                    r = ms.minimize(f, bounds, constraints=constraints, seed=seed)
                    errors.append(float(np.linalg.norm(np.asarray(r.x) - x_star)))
                    nfev.append(r.nfev)
                    converged += bool(r.success)
                print(f"{name:22s} {algorithm:9s} {np.median(errors):12.2e} {max(errors):10.2e} "
                      f"{int(np.median(nfev)):11,d} {converged:>4d}/{args.seeds:<4d} {time.perf_counter() - t0:7.1f}")
    finally:
        module.default_algorithm = chosen


if __name__ == "__main__":
    main()
