"""Throughput of the UCAV cost: the vectorised batch evaluation against a per-path loop, and the
certified collision check (U12) against the plain sampling it replaced.

    python benchmarks/bench_ucav.py            # 9 rounds, batches of 150, peak memory at 100,000 paths
    python benchmarks/bench_ucav.py --quick    # 5 rounds, smaller memory run

Populations of 150 paths on ``ucav-case1`` at the default ``sample_step`` (0.5):

- *random*: decision vectors uniform in the bounds;
- *converged*: small offsets (1% of the box, normal) around a good path found by a short PSO run.

Each round times (CPU time of the process, which other load on the machine does not inflate as
much as wall time; both are shown), interleaved in rotating order, three ways to evaluate the same population:
``batch`` (``UcavProblem.total``: ``evaluate`` and the penalty of Eq. 2, one call), ``row by row`` (the same vectorised code, one
path per call) and ``reference`` (``metaswarm_ucav.reference.path_cost``, a straightforward
per-path implementation with loops over segments and zones, in the same process). The table
shows medians over the rounds: paths per second and the ratio of each to ``batch``; every round
also checks that the three agree.

``sampled`` is the cost model as it was before the certified clearance (plain sampling at the
same step; ``ucav_sampled_baseline.py``, kept for this comparison), timed in the same rounds:
the certified ``batch`` should cost at most 1.1× as much on both populations. Two more figures
compare them: the per-path throughput at Np = 10 (PIO's landmark phase; at least 2× the
sampled one) and the fixed cost of one ``evaluate`` call (the intercept of CPU time against the
number of paths, fitted on batches of 1 to 150 converged paths; at most 100 µs).

Growth with the number of waypoints: ``D = 10, 20, 40, 80`` on ``ucav-case1``, a random and a
converged population of 150 at each (converged: 1% normal offsets around a smooth path at 60%
of the altitude range, the same shape at every ``D``), timed in interleaved rounds. For each ``D``
the table shows the CPU time per path relative to ``D = 10``, the collision samples per path
(``Σ max(1, ceil(L/step)) + 1``) relative to ``D = 10``, and their quotient: the cost per sample
relative to ``D = 10``. Target (issue 23): at most 1.2 at ``D = 80`` on the random population,
i.e. the cost per path within 1.2× of (samples at 80 / samples at 10) × the cost at 10. On the
converged population the samples hardly grow with ``D`` while the segments do, so its quotient
shows the per-segment work (zone intersections, connections, segment set-up); it has no target.
``--waypoints-only`` runs this part alone.

``--against TREE`` measures side by side with another checkout of the project (e.g. ``git
worktree add --detach /tmp/base main``): one worker process per tree kept running, each case
timed in one tree and then in the other, in alternating order, ``--rounds`` times (default 21):
the batches of 1 to 150 paths of the fixed-cost fit (``CostModel.total``) and the random and
converged populations of :data:`THROUGHPUT_SIZES` paths (``UcavProblem.total``). It reports the
fixed cost per call of each tree (the intercept of its median times against the batch size),
the time per call at each batch size and the paths/s, each with the median and the
interquartile range of the per-round ratios (a shared machine's slow drifts touch both trees
alike; two checkouts of the same code read 0.94–1.08× per case), and whether both trees give
the same costs bit for bit (a digest of every cost array).

The memory figure is the peak of traced allocations (``tracemalloc``) and the peak resident set
of a fresh subprocess that evaluates 100,000 random paths in one ``evaluate`` call.
Runs on one core: numpy's elementwise kernels are single-threaded; BLAS threads are pinned to 1.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

import metaswarm as ms  # noqa: E402
from metaswarm_ucav.reference import path_cost  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import side_by_side as side_by_side_timing  # noqa: E402
from ucav_sampled_baseline import CostModel as SampledCostModel  # noqa: E402

TARGET_RATIO = 30.0
TARGET_RATE = 30_000.0
TARGET_MEMORY_MB = 1024.0
TARGET_VS_SAMPLED = 1.1
TARGET_SMALL_SPEEDUP = 2.0
TARGET_FIXED_US = 100.0
FIT_SIZES = (1, 2, 5, 10, 20, 50, 100, 150)
THROUGHPUT_SIZES = (10, 150, 1000, 10_000)
TARGET_PER_SAMPLE_GROWTH = 1.2
WAYPOINT_COUNTS = (10, 20, 40, 80)

MEMORY_SCRIPT = r"""
import resource, sys, tracemalloc
import numpy as np
from metaswarm import get_registry
n = int(sys.argv[1])
p = get_registry().make_problem("ucav-case1")
X = p.lower + np.random.default_rng(0).random((n, p.dimension)) * (p.upper - p.lower)
p.total(X[:10])                                       # imports and caches outside the measurement
base_rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
tracemalloc.start()
f = p.total(X)
_, peak = tracemalloc.get_traced_memory()
tracemalloc.stop()
rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
assert f.shape == (n,) and np.isfinite(f).all()
print(peak / 2**20, rss / 1024, base_rss / 1024)
"""


def populations(problem, size: int, seed: int = 7):
    """``random`` and ``converged`` populations of ``size`` decision vectors."""
    rng = np.random.default_rng(seed)
    lo, hi = problem.lower, problem.upper
    good = ms.minimize(problem, "pso", iterations=150, seed=seed, population_size=60).best_x
    random = lo + rng.random((size, problem.dimension)) * (hi - lo)
    converged = np.clip(good + rng.normal(0.0, 0.01, (size, problem.dimension)) * (hi - lo), lo, hi)
    return {"random": random, "converged": converged}, good


def time_once(fn) -> tuple[float, float]:
    """``(CPU seconds of this process, wall seconds)`` of one call."""
    c0, w0 = time.process_time(), time.perf_counter()
    fn()
    return time.process_time() - c0, time.perf_counter() - w0


def run(rounds: int, size: int, memory_paths: int) -> int:
    problem = ms.get_registry().make_problem("ucav-case1")
    scenario, step = problem.scenario, problem.sample_step
    pops, good = populations(problem, size)
    good_terms = problem.terms(good).row()
    print(f"ucav-case1, sample_step {step}, populations of {size}; converged around a path of cost "
          f"{good_terms['total']:.4f} ({'feasible' if good_terms['feasible'] else 'infeasible'})")

    sampled = SampledCostModel(scenario)
    ways = {
        "batch": lambda X: problem.total(X),
        "sampled": lambda X: sampled.total(problem.polylines(X), step),
        "row by row": lambda X: np.array([problem.total(X[i : i + 1])[0] for i in range(X.shape[0])]),
        "reference": lambda X: np.array([path_cost(scenario, w, step)["total"] for w in problem.polylines(X)]),
    }
    times = {(p, w): [] for p in pops for w in ways}
    walls = {(p, w): [] for p in pops for w in ways}
    ratios = {(p, w): [] for p in pops for w in ways}
    names = list(ways)
    for r in range(rounds):
        for pop, X in pops.items():
            results, elapsed = {}, {}
            order = names[r % len(names):] + names[: r % len(names)]
            for w in order:
                out = []
                elapsed[w] = time_once(lambda: out.append(ways[w](X)))
                results[w] = out[0]
            for w in names:
                same = np.isclose(results[w], results["batch"], rtol=1e-9, atol=1e-9)
                if w in ("sampled", "reference"):      # plain sampling may miss a dip the certified check finds
                    same |= (results["batch"] > scenario.penalty) & (results[w] <= results["batch"] + 1e-9)
                if not same.all():
                    raise SystemExit(f"round {r}: '{w}' disagrees with 'batch' on the {pop} population")
                times[pop, w].append(elapsed[w][0])
                walls[pop, w].append(elapsed[w][1])
                ratios[pop, w].append(elapsed[w][0] / elapsed["batch"][0])

    print(f"\nmedian of {rounds} interleaved rounds; CPU time of this process (wall clock in brackets)\n")
    header = f"{'population':<11} {'evaluation':<11} {'paths/s':>10} {'(wall)':>10} {'ms/batch':>9} {'time / batch':>13}"
    print(header)
    print("-" * len(header))
    for pop in pops:
        for w in names:
            t = statistics.median(times[pop, w])
            wall = statistics.median(walls[pop, w])
            ratio = statistics.median(ratios[pop, w])
            print(f"{pop:<11} {w:<11} {size / t:>10,.0f} {f'({size / wall:,.0f})':>10} {1e3 * t:>9.2f} {ratio:>12.1f}×")
    print()

    failures = []
    for pop in pops:
        ratio = 1 / statistics.median(ratios[pop, "sampled"])
        ok = ratio <= TARGET_VS_SAMPLED
        failures += [] if ok else [f"{pop}: certified {ratio:.2f}× the sampled cost"]
        print(f"target: certified batch <= {TARGET_VS_SAMPLED}× the sampled one ({pop}): {ratio:.2f}×  "
              f"{'ok' if ok else 'MISSED'}")
    small, fixed = small_batches(problem, sampled, pops["converged"], rounds)
    ok = small >= TARGET_SMALL_SPEEDUP
    failures += [] if ok else [f"Np = 10: {small:.2f}× the sampled throughput"]
    print(f"target: throughput at Np = 10 >= {TARGET_SMALL_SPEEDUP:.0f}× the sampled one: {small:.2f}×  "
          f"{'ok' if ok else 'MISSED'}")
    ok = fixed["batch"] <= TARGET_FIXED_US
    failures += [] if ok else [f"fixed cost {fixed['batch']:.0f} µs per call"]
    print(f"target: fixed cost per evaluate call <= {TARGET_FIXED_US:.0f} µs: {fixed['batch']:.0f} µs "
          f"(sampled: {fixed['sampled']:.0f} µs)  {'ok' if ok else 'MISSED'}")
    rate = size / statistics.median(times["converged", "batch"])
    for pop in pops:
        ratio = statistics.median(ratios[pop, "reference"])
        ok = ratio >= TARGET_RATIO
        failures += [] if ok else [f"{pop}: batch only {ratio:.1f}× the reference"]
        print(f"target: batch >= {TARGET_RATIO:.0f}× the per-path reference ({pop}): {ratio:.1f}×  {'ok' if ok else 'MISSED'}")
    ok = rate >= TARGET_RATE
    failures += [] if ok else [f"converged batch {rate:,.0f} paths/s"]
    print(f"target: >= {TARGET_RATE:,.0f} paths/s, converged population of {size}: {rate:,.0f}  {'ok' if ok else 'MISSED'}")

    if memory_paths:
        proc = subprocess.run([sys.executable, "-c", MEMORY_SCRIPT, str(memory_paths)], capture_output=True,
                              text=True, env={**os.environ}, timeout=600)
        if proc.returncode != 0:
            raise SystemExit(f"memory run failed:\n{proc.stderr}")
        traced, rss, base = map(float, proc.stdout.split())
        ok = traced < TARGET_MEMORY_MB and rss < TARGET_MEMORY_MB
        failures += [] if ok else [f"memory {traced:.0f} MB traced, {rss:.0f} MB resident"]
        print(f"target: {memory_paths:,} random paths in one evaluate call under {TARGET_MEMORY_MB:.0f} MB: "
              f"peak traced {traced:.0f} MB, peak resident {rss:.0f} MB (process before: {base:.0f} MB)  "
              f"{'ok' if ok else 'MISSED'}")
    return 1 if failures else 0


def small_batches(problem, sampled, converged, rounds: int):
    """Per-path throughput ratio (certified / sampled) at Np = 10, and the fixed cost per call
    (µs) of each: the intercept of a least-squares line of CPU time against batch size."""
    step = problem.sample_step
    ways = {"batch": lambda W: problem.cost.total(W, step), "sampled": lambda W: sampled.total(W, step)}
    batches = {n: problem.polylines(converged[:n]) for n in FIT_SIZES}
    per = {(w, n): [] for w in ways for n in FIT_SIZES}
    for r in range(rounds):
        for n, W in batches.items():
            reps = max(3, 600 // n)
            for w in (list(ways) if r % 2 == 0 else list(ways)[::-1]):
                t = time_once(lambda: [ways[w](W) for _ in range(reps)])[0] / reps
                per[w, n].append(t)
    med = {key: statistics.median(v) for key, v in per.items()}
    sizes = np.array(FIT_SIZES, dtype=float)
    fixed = {w: 1e6 * float(np.polyfit(sizes, [med[w, n] for n in FIT_SIZES], 1)[1]) for w in ways}
    print(f"\nsmall batches (converged), median CPU µs per call over {rounds} rounds; fixed cost = intercept\n")
    print(f"{'paths':>6} {'certified':>10} {'sampled':>10} {'ratio':>7}")
    for n in FIT_SIZES:
        print(f"{n:>6} {1e6 * med['batch', n]:>10.0f} {1e6 * med['sampled', n]:>10.0f} "
              f"{med['batch', n] / med['sampled', n]:>6.2f}×")
    print(f"{'fixed':>6} {fixed['batch']:>10.0f} {fixed['sampled']:>10.0f}\n")
    return med["sampled", 10] / med["batch", 10], fixed


def _throughput_cases(problem) -> dict[tuple[str, int], np.ndarray]:
    """The random and converged populations of ``ucav-case1`` at each size of
    :data:`THROUGHPUT_SIZES` (the first ``n`` rows of populations drawn for the largest size)."""
    pops, _ = populations(problem, max(THROUGHPUT_SIZES))
    return {(label, n): pops[label][:n] for label in pops for n in THROUGHPUT_SIZES}


def _reps(n: int) -> int:
    """Calls per timing of a batch of ``n`` paths: some 1,500 paths, at least two calls."""
    return max(2, 1500 // n)


def side_by_side_cases(problem) -> dict[str, tuple]:
    """What :func:`side_by_side` times, by name: ``fit <population> <n>``, ``CostModel.total`` of
    the first ``n`` decoded paths (:data:`FIT_SIZES`, of populations drawn for 150: the batches of
    the fixed-cost fit), and ``<population> <n>``, ``UcavProblem.total`` of the cases of
    :func:`_throughput_cases`; each as ``(call, calls per timing)``."""
    cases: dict[str, tuple] = {}
    step = problem.sample_step
    pops, _ = populations(problem, max(FIT_SIZES))
    for label in ("converged", "random"):
        for n in FIT_SIZES:
            W = problem.polylines(pops[label][:n])
            cases[f"fit {label} {n}"] = ((lambda W=W: problem.cost.total(W, step)), max(2, 100 // n))
    for (label, n), X in _throughput_cases(problem).items():
        cases[f"{label} {n}"] = ((lambda X=X: problem.total(X)), _reps(n))
    return cases


def serve_cases() -> int:
    """The worker of :func:`side_by_side` (:func:`side_by_side.serve` over
    :func:`side_by_side_cases` of ``ucav-case1``)."""
    return side_by_side_timing.serve(side_by_side_cases(ms.get_registry().make_problem("ucav-case1")))


def side_by_side(other: Path, rounds: int) -> tuple[list[str], bool]:
    """This tree's package against that of ``other`` (another checkout), interleaved
    (:func:`side_by_side.interleaved`): the fixed cost per call (per tree, the intercept of the median times
    against :data:`FIT_SIZES`; their ratio, and the interquartile range of the ratios of each
    round's intercepts), the time per call at each of those sizes and the paths/s of
    ``UcavProblem.total`` at :data:`THROUGHPUT_SIZES`, each with the median and interquartile
    range of the per-round ratios this / other (a shared machine's slow drifts touch both trees
    alike). Returns the report's lines and whether every cost is the same in both trees."""
    times, same = side_by_side_timing.interleaved(Path(__file__), other, rounds)
    sizes = np.array(FIT_SIZES, dtype=float)
    lines = [f"this tree: {Path(__file__).resolve().parent.parent}, other: {other}; one worker process per tree, "
             f"{rounds} rounds, each case timed in both trees in turn; this / other: the median of the per-round "
             "ratios and their interquartile range (CPU time)", "",
             f"{'fixed cost per call':<22} {'this µs':>8} {'other µs':>9}   this / other"]
    for label in ("converged", "random"):
        def intercept(tree, pick):
            return 1e6 * float(np.polyfit(sizes, [pick(times[tree][f"fit {label} {n}"]) for n in FIT_SIZES], 1)[1])

        this_us, other_us = intercept("this", statistics.median), intercept("other", statistics.median)
        per_round = [intercept("this", lambda v, r=r: v[r]) / intercept("other", lambda v, r=r: v[r])
                     for r in range(rounds)]
        q1, _, q3 = statistics.quantiles(sorted(per_round), n=4)
        lines.append(f"{label:<22} {this_us:>8.1f} {other_us:>9.1f}   {this_us / other_us:>5.2f}×  "
                     f"{q1:.2f}–{q3:.2f}× per round")
    lines += ["", "CPU µs per call (CostModel.total), this, and this / other", "",
              f"{'population':<11} " + " ".join(f"{n:>11}" for n in FIT_SIZES)]
    for label in ("converged", "random"):
        cells = []
        for n in FIT_SIZES:
            mine, theirs = times["this"][f"fit {label} {n}"], times["other"][f"fit {label} {n}"]
            ratios = [a / b for a, b in zip(mine, theirs)]
            cells.append(f"{1e6 * statistics.median(mine):>5.0f} {statistics.median(ratios):>4.2f}×")
        lines.append(f"{label:<11} " + " ".join(f"{c:>11}" for c in cells))
    lines += ["", "paths/s of UcavProblem.total", "",
              f"{'population':<11} {'paths':>6} {'this':>10} {'other':>10}   this / other"]
    for label in ("random", "converged"):
        for n in THROUGHPUT_SIZES:
            mine, theirs = times["this"][f"{label} {n}"], times["other"][f"{label} {n}"]
            lines.append(f"{label:<11} {n:>6} {n / statistics.median(mine):>10,.0f} {n / statistics.median(theirs):>10,.0f}"
                         f"   {side_by_side_timing.spread([b / a for a, b in zip(mine, theirs)])}")
    lines += ["", "the same costs in both trees" if same else "THE TREES GIVE DIFFERENT COSTS"]
    return lines, same


def growth_populations(problem, size: int, seed: int = 7) -> dict[str, np.ndarray]:
    """``random`` and ``converged`` populations of ``size`` for a problem of any ``D``: converged
    is 1% normal offsets around a smooth path (lateral ``0.25·max·sin(πs)``, altitude at 60% of
    the range), so that its shape, and its length, hardly depend on ``D``."""
    rng = np.random.default_rng(seed)
    lo, hi, D = problem.lower, problem.upper, problem.waypoint_count
    s = (np.arange(D) + 1) / (D + 1)
    centre = np.concatenate([0.25 * hi[:D] * np.sin(np.pi * s), lo[D:] + 0.6 * (hi[D:] - lo[D:])])
    random = lo + rng.random((size, problem.dimension)) * (hi - lo)
    converged = np.clip(centre + rng.normal(0.0, 0.01, (size, problem.dimension)) * (hi - lo), lo, hi)
    return {"random": random, "converged": converged}


def samples_per_path(problem, X: np.ndarray) -> float:
    """Mean number of collision samples per path: ``Σ_segments max(1, ceil(L/step)) + 1``."""
    W = problem.polylines(X)
    D = W[:, 1:] - W[:, :-1]
    L = np.sqrt(np.einsum("nmc,nmc->nm", D, D))
    return float((np.maximum(1.0, np.ceil(L / problem.sample_step)).sum(axis=1) + 1).mean())


def waypoint_growth(rounds: int, size: int) -> tuple[bool, list[dict]]:
    """CPU time per path and samples per path at ``D`` in :data:`WAYPOINT_COUNTS`, relative to the
    first; prints the table and returns whether the random population meets the target."""
    registry = ms.get_registry()
    problems = {D: registry.make_problem("ucav-case1", waypoints=D) for D in WAYPOINT_COUNTS}
    pops = {D: growth_populations(problems[D], size) for D in WAYPOINT_COUNTS}
    kinds = ("random", "converged")
    reps = 3
    for D, problem in problems.items():                   # first calls, outside the measurement
        for kind in kinds:
            problem.total(pops[D][kind])
    per = {(kind, D): [] for kind in kinds for D in WAYPOINT_COUNTS}
    for r in range(rounds):
        order = WAYPOINT_COUNTS if r % 2 == 0 else WAYPOINT_COUNTS[::-1]
        for D in order:
            for kind in kinds:
                X, problem = pops[D][kind], problems[D]
                per[kind, D].append(time_once(lambda: [problem.total(X) for _ in range(reps)])[0] / (reps * size))
    base = WAYPOINT_COUNTS[0]
    print(f"\ngrowth with the waypoints D (ucav-case1, populations of {size}), median CPU time over {rounds} "
          f"interleaved rounds, relative to D = {base}\n")
    header = f"{'population':<11} {'D':>4} {'µs/path':>9} {'samples/path':>13} {'time ×':>8} {'samples ×':>10} {'per sample ×':>13}"
    print(header)
    print("-" * len(header))
    rows, ok = [], True
    for kind in kinds:
        t0 = statistics.median(per[kind, base])
        s0 = samples_per_path(problems[base], pops[base][kind])
        for D in WAYPOINT_COUNTS:
            t = statistics.median(per[kind, D])
            samples = samples_per_path(problems[D], pops[D][kind])
            growth = (t / t0) / (samples / s0)
            rows.append({"population": kind, "D": D, "us_per_path": 1e6 * t, "samples_per_path": samples,
                         "time_ratio": t / t0, "samples_ratio": samples / s0, "per_sample_ratio": growth})
            print(f"{kind:<11} {D:>4} {1e6 * t:>9.1f} {samples:>13.0f} {t / t0:>7.2f}× {samples / s0:>9.2f}× "
                  f"{growth:>12.2f}×")
        if kind == "random":
            last = rows[-1]["per_sample_ratio"]
            ok = last <= TARGET_PER_SAMPLE_GROWTH
    print(f"\ntarget: cost per path at D = {WAYPOINT_COUNTS[-1]} within {TARGET_PER_SAMPLE_GROWTH}× of (samples ratio) × "
          f"the cost at D = {base} (random): {rows[len(WAYPOINT_COUNTS) - 1]['per_sample_ratio']:.2f}×  "
          f"{'ok' if ok else 'MISSED'}")
    return ok, rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="5 rounds and a 20,000-path memory run")
    parser.add_argument("--rounds", type=int, help="rounds (default 9, quick 5; at least 5)")
    parser.add_argument("--size", type=int, default=150, help="population size (default 150)")
    parser.add_argument("--memory-paths", type=int, help="paths in the memory run (default 100,000; 0: skip)")
    parser.add_argument("--waypoints-only", action="store_true",
                        help="only the growth with the number of waypoints (D = 10, 20, 40, 80)")
    parser.add_argument("--json", type=Path, default=None, help="also write the waypoint-growth figures to this file")
    parser.add_argument("--against", type=Path, default=None, metavar="TREE",
                        help="the fixed cost per call and the paths/s side by side with another checkout TREE "
                             "(one worker process per tree, every case timed in both in turn; --rounds rounds, "
                             "default 21)")
    parser.add_argument("--serve-cases", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    for name in ("rounds", "size"):
        value = getattr(args, name)
        if value is not None and value < 1:
            parser.error(f"--{name} must be at least 1, got {value}")
    if args.memory_paths is not None and args.memory_paths < 0:
        parser.error(f"--memory-paths must be 0 (skip) or more, got {args.memory_paths}")
    if args.serve_cases:
        return serve_cases()
    if args.against is not None:
        return side_by_side_timing.against(parser, args.against, args.rounds, side_by_side)
    rounds = max(5, args.rounds or (5 if args.quick else 9))
    memory = args.memory_paths if args.memory_paths is not None else (20_000 if args.quick else 100_000)
    code = 0 if args.waypoints_only else run(rounds, args.size, memory)
    ok, rows = waypoint_growth(rounds, args.size)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2))
    return code or (0 if ok else 1)


if __name__ == "__main__":
    sys.exit(main())
