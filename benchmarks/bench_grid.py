"""The UCAV cost on a gridded terrain against the cost on Eq. (1), at the same population.

    python benchmarks/bench_grid.py              # 7 rounds
    python benchmarks/bench_grid.py --rounds 21  # steadier medians
    python benchmarks/bench_grid.py --quick      # 3 rounds
    python benchmarks/bench_grid.py --against /tmp/base   # side by side with another checkout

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

``--against TREE`` measures side by side with another checkout of the project (e.g. ``git
worktree add --detach /tmp/base main``): one worker process per tree, each of the four costs
(Eq. 1 and the grid, random and converged) timed in one tree and then in the other, in
alternating order, ``--rounds`` times (default 21, at least 4). It reports per population the
median times of both trees, each tree's grid / Eq. 1 (the median of its per-round ratios) and
the grid's this / other (median and interquartile range of the per-round ratios), and whether
both trees give the same costs bit for bit. Each tree's ratio is the steadier figure: two
workers of one tree can run some 30 % apart, both costs alike.
"""

from __future__ import annotations

import argparse
import copy
import os
import statistics
import sys
import time
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

import metaswarm as ms  # noqa: E402
from metaswarm_ucav.terrain import GridTerrain  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import side_by_side as side_by_side_timing  # noqa: E402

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


def side_by_side_cases(size: int = 150) -> dict[str, tuple]:
    """What :func:`side_by_side` times, by name ``<cost> <population>``: one ``evaluate`` of
    Eq. (1) and of the grid on the populations of :func:`measure`, each as ``(call, calls per
    timing)``."""
    costs = problems()
    cases = {}
    for name, label in (("Eq. 1", "eq1"), ("grid", "grid")):
        problem = costs[name]
        for kind, X in populations(problem, size).items():
            cases[f"{label} {kind}"] = ((lambda p=problem, X=X: p.evaluate(X).costs), 3)
    return cases


def serve_cases() -> int:
    """The worker of :func:`side_by_side`: :func:`side_by_side.serve` over
    :func:`side_by_side_cases`."""
    return side_by_side_timing.serve(side_by_side_cases())


def side_by_side(other: Path, rounds: int) -> tuple[list[str], bool]:
    """This tree's costs against those of ``other`` (another checkout), interleaved
    (:func:`side_by_side.interleaved`): per population the median ms per call of Eq. (1) and of
    the grid in both trees, each tree's grid / Eq. 1 and the grid's this / other (medians of the
    per-round ratios; for the latter also their interquartile range). Returns the report's lines
    and whether both trees give the same costs."""
    times, same = side_by_side_timing.interleaved(Path(__file__), other, rounds)
    lines = [f"this tree: {Path(__file__).resolve().parent.parent}, other: {other}; one worker process per tree, "
             f"{rounds} rounds, each cost timed in both trees in turn (CPU time per evaluate of 150 paths)", "",
             f"{'population':<11} {'Eq. 1 ms':>9} {'other':>7} {'grid ms':>8} {'other':>7} {'grid / Eq. 1':>13} "
             f"{'other':>7}   grid this / other"]
    for kind in ("random", "converged"):
        row = {}
        for tree in ("this", "other"):
            eq1, grid = times[tree][f"eq1 {kind}"], times[tree][f"grid {kind}"]
            row[tree] = (statistics.median(eq1), statistics.median(grid),
                         statistics.median([g / e for g, e in zip(grid, eq1)]))
        grid_ratio = [a / b for a, b in zip(times["this"][f"grid {kind}"], times["other"][f"grid {kind}"])]
        lines.append(f"{kind:<11} {1e3 * row['this'][0]:>9.2f} {1e3 * row['other'][0]:>7.2f} "
                     f"{1e3 * row['this'][1]:>8.2f} {1e3 * row['other'][1]:>7.2f} {row['this'][2]:>13.2f} "
                     f"{row['other'][2]:>7.2f}   {side_by_side_timing.spread(grid_ratio)}")
    lines += ["", "the same costs in both trees" if same else "THE TREES GIVE DIFFERENT COSTS"]
    return lines, same


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="3 rounds")
    ap.add_argument("--rounds", type=int, default=None, metavar="N",
                    help="interleaved rounds (default 7; 21 with --against)")
    ap.add_argument("--size", type=int, default=150, metavar="N", help="paths per population (default 150)")
    ap.add_argument("--against", type=Path, default=None, metavar="TREE",
                    help="side by side with another checkout TREE (one worker process per tree, every cost timed "
                         "in both in turn; --rounds rounds, default 21, at least 4; populations of 150)")
    ap.add_argument("--serve-cases", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.rounds is not None and args.rounds < 1 or args.size < 1:
        ap.error("--rounds and --size must be at least 1")
    if args.serve_cases:
        return serve_cases()
    if args.against is not None:
        return side_by_side_timing.against(ap, args.against, args.rounds, side_by_side)
    rounds = 3 if args.quick else (args.rounds or 7)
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
