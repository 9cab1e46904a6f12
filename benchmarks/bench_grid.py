"""The UCAV cost on a gridded terrain against the cost on Eq. (1), at the same population.

    python benchmarks/bench_grid.py              # 7 rounds
    python benchmarks/bench_grid.py --rounds 21  # steadier medians
    python benchmarks/bench_grid.py --quick      # 3 rounds

Three costs, populations of 150 paths each:

- ``ucav-case1``: Eq. (1) (``SineTerrain``, its ``under_length``);
- ``ucav-spso-terrain``: the SPSO elevation model, 879 × 1045 nodes, bilinear (``GridTerrain``,
  exact ``L_under`` by cell crossings and roots, the compiled walk of ``terrain.grid_walk``);
- the same problem with ``L_under`` by the vectorised numpy formulation
  (``ElevationGrid.reference_under_length``, ``terrain.grid_kernel``): the same lengths bit for
  bit, the way they were computed before the compiled walk.

For each, a *random* population (uniform in the bounds) and a *converged* one (1% normal offsets
around the best path of a short PSO run), as in ``bench_ucav.py``. Every round times one
``evaluate`` of each of the six populations, interleaved; the table shows medians (CPU time of
the process) as paths per second and the ratios grid / Eq. (1) and vectorised / compiled of the
time per call. Runs on one core (BLAS threads pinned to 1).
"""

from __future__ import annotations

import argparse
import copy
import os
import statistics
import time

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

import metaswarm as ms  # noqa: E402
from metaswarm_ucav.terrain import GridTerrain  # noqa: E402

#: Iterations of the PSO run whose best path the converged population surrounds.
CONVERGE_ITERATIONS = 100


class VectorisedGridTerrain(GridTerrain):
    """:class:`GridTerrain` with ``L_under`` by the vectorised formulation (``reference_under_length``)."""

    def under_length(self, starts, ends, step, *, exclude_start=None, exclude_end=None,
                     tolerance: float = 1e-9, with_error: bool = True, vectors=None):
        under = self.grid.reference_under_length(starts, ends, tolerance)
        return under, (np.zeros(under.shape[0]) if with_error else None)


def problems():
    """The three costs of the module docstring, by name."""
    registry = ms.get_registry()
    vectorised = registry.make_problem("ucav-spso-terrain")
    vectorised.cost = copy.copy(vectorised.cost)              # problems of one scenario share its cost model
    vectorised.cost.terrain = VectorisedGridTerrain(vectorised.cost.terrain.grid)
    return {"Eq. 1": registry.make_problem("ucav-case1"), "grid": registry.make_problem("ucav-spso-terrain"),
            "vectorised": vectorised}


def populations(problem, size: int, seed: int = 7):
    rng = np.random.default_rng(seed)
    lo, hi = problem.lower, problem.upper
    good = ms.minimize(problem, "pso", iterations=CONVERGE_ITERATIONS, seed=seed, population_size=60).best_x
    random = lo + rng.random((size, problem.dimension)) * (hi - lo)
    converged = np.clip(good + rng.normal(0.0, 0.01, (size, problem.dimension)) * (hi - lo), lo, hi)
    return {"random": random, "converged": converged}


def measure(size: int, rounds: int) -> list[dict]:
    """Median CPU time per ``evaluate`` of each cost and population (interleaved rounds), one row
    per population: ``population``, ``eq1_ms``, ``grid_ms``, ``vectorised_ms``, ``grid_paths_per_s``,
    ``grid_over_eq1``, ``vectorised_over_grid``."""
    costs = problems()
    pops = {name: populations(p, size) for name, p in costs.items() if name != "vectorised"}
    pops["vectorised"] = pops["grid"]
    keys = [(name, kind) for name in costs for kind in ("random", "converged")]
    for name, kind in keys:                                   # warm caches outside the measurement
        costs[name].evaluate(pops[name][kind])
    times = {k: [] for k in keys}
    for r in range(rounds):
        order = keys[r % len(keys):] + keys[: r % len(keys)]
        for name, kind in order:
            p, X = costs[name], pops[name][kind]
            c0 = time.process_time()
            p.evaluate(X)
            times[(name, kind)].append(time.process_time() - c0)
    rows = []
    for kind in ("random", "converged"):
        t_eq, t_grid, t_vec = (statistics.median(times[(name, kind)]) for name in ("Eq. 1", "grid", "vectorised"))
        rows.append({"population": kind, "eq1_ms": 1e3 * t_eq, "grid_ms": 1e3 * t_grid, "vectorised_ms": 1e3 * t_vec,
                     "grid_paths_per_s": size / t_grid, "grid_over_eq1": t_grid / t_eq,
                     "vectorised_over_grid": t_vec / t_grid})
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="3 rounds")
    ap.add_argument("--rounds", type=int, default=7, metavar="N", help="interleaved rounds (default 7)")
    ap.add_argument("--size", type=int, default=150, metavar="N", help="paths per population (default 150)")
    args = ap.parse_args(argv)
    if args.rounds < 1 or args.size < 1:
        ap.error("--rounds and --size must be at least 1")
    rounds = 3 if args.quick else args.rounds
    rows = measure(args.size, rounds)
    print(f"population {args.size}, {rounds} rounds, median CPU time per evaluate call")
    print(f"{'population':<11} {'Eq. 1 (ms)':>11} {'grid (ms)':>10} {'grid paths/s':>13} {'grid / Eq. 1':>13} "
          f"{'vectorised (ms)':>16} {'vectorised / grid':>18}")
    for row in rows:
        print(f"{row['population']:<11} {row['eq1_ms']:>11.2f} {row['grid_ms']:>10.2f} {row['grid_paths_per_s']:>13,.0f} "
              f"{row['grid_over_eq1']:>13.2f} {row['vectorised_ms']:>16.2f} {row['vectorised_over_grid']:>18.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
