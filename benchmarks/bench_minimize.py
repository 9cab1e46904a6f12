"""``metaswarm.minimize``'s defaults against scipy's, side by side: median final error and median
evaluations per function and dimension.

    python benchmarks/bench_minimize.py [--dims 2,5,10,20] [--seeds 10] [--seeds-at-20 3]
                                        [--functions sphere,ellipsoid,...] [--jobs 2] [--out FILE.md]

Three methods, each called with its defaults and nothing else but the bounds (and a start point
where the method needs one), on the same functions of one point ``f(x) -> float``:

- ``metaswarm``: ``minimize(f, bounds, seed=s)``: the default algorithm, budget, convergence test
  and polish;
- ``scipy DE``: ``scipy.optimize.differential_evolution(f, bounds, rng=s)`` (polish included);
- ``scipy Powell``: ``scipy.optimize.minimize(f, x0, method="Powell", bounds=bounds)`` from a start
  point ``x0`` drawn uniformly in the box with seed ``s``.

The functions have their minimum ``0`` away from the centre of the box (every coordinate
shifted; Rosenbrock's minimum is at ``(1, …, 1)`` already), so no method profits from starting
at the centre. The error is ``f(x) − 0`` of the returned point; the evaluations are those each
method reports (``nfev``). Each row is one function and dimension; seeds ``0 … seeds−1``
(``--seeds-at-20`` of them at d = 20, where scipy's DE spends up to 300,000 evaluations a run).
The table is Markdown, as in ``docs/your-function.md``; the CPU seconds of the whole run are
printed after it.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
import warnings
from concurrent.futures import ProcessPoolExecutor

import numpy as np

#: Each function's box (the same half-width in every coordinate) and whether it is unimodal.
FUNCTIONS = {
    "sphere": (5.0, True),
    "ellipsoid": (5.0, True),
    "rosenbrock": (5.0, True),
    "rastrigin": (5.12, False),
    "ackley": (32.768, False),
    "griewank": (600.0, False),
}


def shift(d: int, half_width: float) -> np.ndarray:
    """Where the minimum is: a fifth of the half-width off the centre, signs alternating."""
    return 0.2 * half_width * np.where(np.arange(d) % 2 == 0, 1.0, -0.5)


def make_function(name: str, d: int):
    half, _ = FUNCTIONS[name]
    s = shift(d, half)
    weights = 10.0 ** (6 * np.arange(d) / max(1, d - 1))
    idx = np.sqrt(np.arange(1, d + 1))

    def sphere(x):
        z = x - s
        return float(z @ z)

    def ellipsoid(x):
        z = x - s
        return float(weights @ (z * z))

    def rosenbrock(x):
        return float(np.sum(100.0 * (x[1:] - x[:-1] ** 2) ** 2 + (1.0 - x[:-1]) ** 2))

    def rastrigin(x):
        z = x - s
        return float(10.0 * d + np.sum(z * z - 10.0 * np.cos(2 * np.pi * z)))

    def ackley(x):
        z = x - s
        value = (-20.0 * np.exp(-0.2 * np.sqrt(np.mean(z * z))) - np.exp(np.mean(np.cos(2 * np.pi * z)))
                 + 20.0 + np.e)
        return float(max(value, 0.0))

    def griewank(x):
        z = x - s
        return float(1.0 + np.sum(z * z) / 4000.0 - np.prod(np.cos(z / idx)))

    return locals()[name], [(-half, half)] * d


def one_run(job: tuple[str, str, int, int]) -> tuple[str, str, int, int, float, int]:
    method, name, d, seed = job
    f, bounds = make_function(name, d)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if method == "metaswarm":
            import metaswarm as ms

            r = ms.minimize(f, bounds, seed=seed)
            fun, nfev = r.fun, r.nfev
        elif method == "scipy DE":
            from scipy.optimize import differential_evolution

            r = differential_evolution(f, bounds, rng=seed)
            fun, nfev = r.fun, r.nfev
        else:
            from scipy.optimize import minimize

            lo, hi = np.array(bounds).T
            x0 = np.random.default_rng(seed).uniform(lo, hi)
            r = minimize(f, x0, method="Powell", bounds=bounds)
            fun, nfev = r.fun, r.nfev
    return method, name, d, seed, float(fun), int(nfev)


METHODS = ("metaswarm", "scipy DE", "scipy Powell")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dims", default="2,5,10,20")
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--seeds-at-20", type=int, default=3)
    ap.add_argument("--functions", default=",".join(FUNCTIONS))
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--out", default=None, help="also write the table to this file")
    args = ap.parse_args(argv)
    dims = [int(v) for v in args.dims.split(",")]
    names = args.functions.split(",")
    jobs = [(m, n, d, s) for d in dims for n in names for s in range(args.seeds_at_20 if d >= 20 else args.seeds)
            for m in METHODS]
    t0 = time.process_time()
    w0 = time.perf_counter()
    if args.jobs > 1:
        with ProcessPoolExecutor(args.jobs) as pool:
            rows = list(pool.map(one_run, jobs))
    else:
        rows = [one_run(j) for j in jobs]
    by = {}
    for method, name, d, seed, fun, nfev in rows:
        by.setdefault((name, d, method), []).append((fun, nfev))
    lines = ["| function | d | seeds | metaswarm error | metaswarm FEs | scipy DE error | scipy DE FEs | "
             "Powell error | Powell FEs | target met |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|:---:|"]
    for name in names:
        for d in dims:
            cells, medians = [], {}
            for m in METHODS:
                runs = by[(name, d, m)]
                err = statistics.median(r[0] for r in runs)
                fes = statistics.median(r[1] for r in runs)
                medians[m] = (err, fes)
                cells += [f"{err:.2g}", f"{fes:,.0f}"]
            ours, de = medians["metaswarm"], medians["scipy DE"]
            if FUNCTIONS[name][1]:
                met = ours[0] <= max(1e-8, de[0]) and ours[1] <= de[1]
            else:
                met = ours[0] <= de[0]
            lines.append(f"| {name} | {d} | {len(by[(name, d, 'metaswarm')])} | " + " | ".join(cells)
                         + f" | {'yes' if met else 'no'} |")
    table = "\n".join(lines)
    print(table)
    cpu = time.process_time() - t0
    print(f"\nwall {time.perf_counter() - w0:.0f} s, CPU of this process {cpu:.0f} s (jobs={args.jobs})",
          file=sys.stderr)
    if args.out:
        with open(args.out, "w") as fh:
            fh.write(table + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
